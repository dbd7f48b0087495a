"""Linearized rational least-squares fits of frequency-response samples (Levy; Sanathanan-Koerner).

Shared by the frequency-fitting reducers (``ffpade``'s mid-band fit, ``mffm``'s second step).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from morbench.core.errors import MorbenchError

__all__ = ["lsq_eq", "sk_fit"]


def lsq_eq(
    m: np.ndarray, y: np.ndarray, c: np.ndarray | None = None, g: np.ndarray | None = None
) -> np.ndarray:
    """``argmin ||m x - y||_2`` subject to ``c x = g`` (null-space method, column-scaled)."""
    m = np.asarray(m, dtype=float)
    y = np.asarray(y, dtype=float)
    scale = np.linalg.norm(m, axis=0)
    scale[scale == 0.0] = 1.0
    ms = m / scale
    if c is None or len(c) == 0:
        xs = np.linalg.lstsq(ms, y, rcond=None)[0]
        return xs / scale
    cs = np.atleast_2d(np.asarray(c, dtype=float)) / scale
    g = np.atleast_1d(np.asarray(g, dtype=float))
    xp = np.linalg.lstsq(cs, g, rcond=None)[0]
    _, sv, vt = np.linalg.svd(cs)
    rank = int(np.sum(sv > sv.max() * 1e-12)) if sv.size else 0
    z = vt[rank:].T
    if z.shape[1] == 0:
        return xp / scale
    zc = np.linalg.lstsq(ms @ z, y - ms @ xp, rcond=None)[0]
    return (xp + z @ zc) / scale


def _sk_iterations(
    a_lin: np.ndarray,
    g: np.ndarray,
    z: np.ndarray,
    m: int,
    base: np.ndarray,
    constraints: tuple[np.ndarray, np.ndarray] | None,
    iterations: int,
    tol: float,
) -> tuple[np.ndarray, float, int]:
    """Levy's linearized solve, then Sanathanan-Koerner re-weightings by ``1 / |D(z_k)|``.

    Returns
    -------
    x : the scaled unknowns ``[b_z, a_z]`` of the last solve.
    change : the last relative change of ``x`` (inf after a single solve).
    done : the index of the last iteration.
    """
    cmat, cvec = constraints if constraints is not None else (None, None)
    weight = base.copy()
    x = None
    change = math.inf
    done = 0
    for it in range(iterations + 1):
        aw = a_lin * weight[:, None]
        yw = g * weight
        x_new = lsq_eq(
            np.vstack([aw.real, aw.imag]), np.concatenate([yw.real, yw.imag]), cmat, cvec
        )
        if x is not None:
            change = float(np.linalg.norm(x_new - x) / max(np.linalg.norm(x_new), 1e-300))
        x = x_new
        done = it
        if change < tol:
            break
        den_z = np.polyval(np.concatenate([x[m + 1 :][::-1], [1.0]]), z)
        if np.any(den_z == 0):
            break
        weight = base / np.abs(den_z)
    assert x is not None
    return x, change, done


def sk_fit(
    w: np.ndarray,
    g: np.ndarray,
    order: int,
    num_degree: int,
    *,
    ws: float | None = None,
    sample_weight: np.ndarray | None = None,
    constraints: tuple[np.ndarray, np.ndarray] | None = None,
    iterations: int = 50,
    tol: float = 1e-10,
) -> tuple[np.ndarray, np.ndarray, dict[str, Any]]:
    """Fit ``(b0 + ... + bm s^m) / (1 + a1 s + ... + ar s^r)`` to samples ``g`` at ``j w``.

    Levy's linearized error ``sum v_k |N(jw_k) - D(jw_k) g_k|^2`` first, then Sanathanan-Koerner
    iterations dividing by the previous ``|D(jw_k)|`` so that a fixed point minimizes the output
    error ``sum v_k |g_k - N/D|^2`` (``v_k`` = ``sample_weight``).  Frequencies are scaled by
    ``ws`` (default the geometric mean of the nodes) for conditioning.

    Parameters
    ----------
    constraints : (C, c), optional
        Linear equalities ``C x = c`` on the scaled unknowns ``x = [b_z, a_z]``
        (``b_z,i = b_i ws^i``, ``a_z,j = a_j ws^j``), e.g. time-moment matching.

    Returns
    -------
    num, den : descending coefficients (den monic)
    info : iterations, converged, last relative change, ascending coefficients
    """
    w = np.asarray(w, dtype=float)
    g = np.asarray(g, dtype=complex)
    r, m = int(order), int(num_degree)
    if not 0 <= m <= r:
        raise MorbenchError(f"num_degree must be between 0 and the order {r}, got {m}")
    if iterations < 0:
        raise MorbenchError(f"iterations must be >= 0, got {iterations}")
    ws = float(ws) if ws is not None else float(np.exp(np.mean(np.log(w))))
    z = 1j * w / ws
    cols = [z**i for i in range(m + 1)] + [-(z**j) * g for j in range(1, r + 1)]
    a_lin = np.stack(cols, axis=1)
    base = np.ones_like(w) if sample_weight is None else np.sqrt(np.asarray(sample_weight))
    x, change, done = _sk_iterations(a_lin, g, z, m, base, constraints, iterations, tol)
    b = x[: m + 1] / ws ** np.arange(m + 1)
    a = np.concatenate([[1.0], x[m + 1 :] / ws ** np.arange(1, r + 1)])
    num, den = b[::-1], a[::-1]
    if den[0] == 0.0:
        raise MorbenchError(
            "the rational fit lost an order (zero leading denominator coefficient); "
            "try another band or a lower order"
        )
    info = {
        "iterations": done,
        "converged": bool(change < tol) or iterations == 0,
        "last_relative_change": change,
        "ascending_num": b.tolist(),
        "ascending_den": a.tolist(),
        "ws": ws,
    }
    return num / den[0], den / den[0], info
