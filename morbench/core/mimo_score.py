"""Scores of a reduced model against a p x m plant (MIMO; SISO is the case p = m = 1).

* :func:`hinf_error_mimo` -- ``||G - Gr||_inf = sup_w sigma_max(G(jw) - Gr(jw))``, computed
  exactly by SLICOT AB13DD (the level-set method of Bruinsma and Steinbuch 1990, through
  ``slycot.ab13dd``), not on a grid; :func:`hinf_peak` also gives the peak frequency;
* :func:`h2_error` -- ``||G - Gr||_2 = sqrt(trace(C P C^T))``, ``P`` the controllability
  Gramian of the error system, from its SB03OD Cholesky factor (:mod:`morbench.core.balanced`);
* :func:`ser_f_mimo` -- band SER over all channels: Shen's eq. 3.2 (:func:`morbench.score.ser_f`,
  the same ``logspace(w1, w2, 100)`` nodes) with the modulus replaced by the Frobenius norm of
  the p x m error, ``20 log10(||G||_F / ||G - Gr||_F)`` summed over the nodes;
  :func:`ser_f_channels` -- the same per channel, a p x m array (each entry is exactly
  :func:`morbench.score.ser_f` of that output-input pair);
* :func:`hankel_singular_values_mimo`, :func:`hankel_bounds` -- ``sigma_{r+1}`` (no stable
  order-r model does better in H-inf, Glover 1984) and ``2 sum_{k>r} sigma_k`` (what balanced
  truncation is guaranteed to meet, Enns 1984, Glover 1984).

Everything is dense: the plants this module is for (the SLICOT collection's standard plants,
at most 348 states; error systems up to 368) fit in memory, and AB13DD, SB03OD and the
frequency response (SLICOT TB05AD through python-control) are O(n^3): measured on one thread,
AB13DD takes about 2 s on beam's 368-state error systems and 11 s at n = 696, the Gramian
factors 4 s at n = 696.  A sparse plant is densified by
:func:`as_dense_ss` under the memory limit of :mod:`morbench.plants`; a descriptor plant with a
singular ``E`` (mna1, mna5) is refused, since none of these formulas holds for its polynomial
part.  An unstable model has an infinite H-inf and H2 error.
"""

from __future__ import annotations

import math
from typing import Any

import control as ct
import numpy as np
import slycot

from morbench.core.balanced import gramian_factors
from morbench.core.bands import Band
from morbench.core.errors import MorbenchError
from morbench.core.score import frequency_grid, ser_db

__all__ = ["as_dense_ss", "check_mimo_plant", "h2_error", "is_mimo", "hankel_bounds",
           "hankel_singular_values_mimo", "hinf_error_mimo", "hinf_peak", "mimo_response",
           "ser_f_channels", "ser_f_mimo"]


def as_dense_ss(sys: Any) -> ct.StateSpace:
    """A dense continuous-time ``control.StateSpace`` of ``sys`` (a python-control system, or
    anything with ``statespace()`` / ``to_statespace()``, e.g. a matrix case's plant)."""
    if isinstance(sys, ct.LTI):
        s = sys if isinstance(sys, ct.StateSpace) else ct.ss(sys)
    elif hasattr(sys, "statespace"):
        s = sys.statespace()
    elif hasattr(sys, "to_statespace"):
        s = sys.to_statespace(why="a MIMO score")
    else:
        raise MorbenchError(f"cannot score a {type(sys).__name__}: give a python-control "
                            "system or a matrix case's plant")
    if s.dt not in (0, None):
        raise MorbenchError("the system must be continuous-time (dt=0)")
    return s


def is_mimo(sys: Any) -> bool:
    """True for a python-control system with more than one input or output."""
    return isinstance(sys, ct.LTI) and (sys.ninputs > 1 or sys.noutputs > 1)


def check_mimo_plant(sys: Any) -> ct.StateSpace:
    """The dense form of a p x m plant a MIMO method can take: continuous time, finite
    matrices, stable; else one :class:`MorbenchError` naming the problem."""
    s = as_dense_ss(sys)
    if not all(np.all(np.isfinite(np.asarray(m, dtype=float))) for m in (s.A, s.B, s.C, s.D)):
        raise MorbenchError("the plant has NaN or inf in its state-space matrices")
    if not _stable(s):
        raise MorbenchError("the plant is unstable (poles with Re >= 0); this method needs a "
                            "stable plant")
    return s


def _stable(s: ct.StateSpace) -> bool:
    return s.nstates == 0 or bool(np.all(np.linalg.eigvals(s.A).real < 0))


def _error_system(plant: Any, model: Any) -> ct.StateSpace:
    g, gr = as_dense_ss(plant), as_dense_ss(model)
    if (g.noutputs, g.ninputs) != (gr.noutputs, gr.ninputs):
        raise MorbenchError(f"the model is {gr.noutputs} x {gr.ninputs}, the plant "
                            f"{g.noutputs} x {g.ninputs}; they must have the same ports")
    return g - gr


def hinf_peak(sys: Any, tol: float = 1e-10) -> tuple[float, float]:
    """``(||G||_inf, w_peak)`` of a stable system by SLICOT AB13DD (``tol``: its relative
    accuracy); ``(inf, nan)`` when unstable."""
    s = as_dense_ss(sys)
    d = np.asarray(s.D, dtype=float)
    if s.nstates == 0:
        return float(np.linalg.svd(d, compute_uv=False)[0]), 0.0
    if not _stable(s):
        return math.inf, math.nan
    n, m, p = s.nstates, s.ninputs, s.noutputs
    a, b, c = (np.array(x, dtype=float, order="F") for x in (s.A, s.B, s.C))
    gpeak, fpeak = slycot.ab13dd("C", "I", "S", "D" if np.any(d) else "Z", n, m, p, a,
                                 np.eye(n, order="F"), b, c, np.array(d, order="F"), tol)
    return float(gpeak), float(fpeak)


def hinf_error_mimo(plant: Any, model: Any) -> float:
    """``||G - Gr||_inf`` (SLICOT AB13DD, exact up to 1e-10 relative); ``inf`` when the
    model is unstable."""
    return hinf_peak(_error_system(plant, model))[0]


def h2_error(plant: Any, model: Any) -> float:
    """``||G - Gr||_2 = ||C Lc||_F`` with ``P = Lc Lc^T`` the controllability Gramian of the
    error system (SB03OD); ``inf`` when the model is unstable or the error has a feedthrough
    (``D != Dr``: not in H2)."""
    e = _error_system(plant, model)
    if not _stable(e):
        return math.inf
    if np.any(np.asarray(e.D) != 0):
        return math.inf
    if e.nstates == 0:
        return 0.0
    a, b, c = (np.asarray(x, dtype=float) for x in (e.A, e.B, e.C))
    lc, _ = gramian_factors(a, b, c)
    return float(np.linalg.norm(c @ lc))


def mimo_response(sys: Any, w: np.ndarray) -> np.ndarray:
    """``G(j w)`` as an array ``(len(w), p, m)`` (``w`` in rad/s)."""
    if hasattr(sys, "frequency_response") and not isinstance(sys, ct.LTI):
        return np.asarray(sys.frequency_response(w))
    s = as_dense_ss(sys)
    h = np.asarray(s(1j * np.asarray(w, dtype=float), squeeze=False), dtype=complex)
    return np.moveaxis(h.reshape(s.noutputs, s.ninputs, -1), -1, 0)


def _band_responses(plant: Any, model: Any, band: Band | tuple[float, float] | str,
                    n_points: int, spacing: str) -> tuple[np.ndarray, np.ndarray]:
    w = frequency_grid(band, n_points, spacing)  # type: ignore[arg-type]
    h0, hr = mimo_response(plant, w), mimo_response(model, w)
    if h0.shape != hr.shape:
        raise MorbenchError(f"the model is {hr.shape[1]} x {hr.shape[2]}, the plant "
                            f"{h0.shape[1]} x {h0.shape[2]}; they must have the same ports")
    return h0, hr


def ser_f_mimo(plant: Any, model: Any, band: Band | tuple[float, float] | str, *,
               n_points: int = 100, spacing: str = "log") -> float:
    """Band SER over all channels, dB: eq. 3.2 with the Frobenius norm,
    ``20 log10( sqrt(sum_k ||G(jw_k)||_F^2) / sqrt(sum_k ||G(jw_k) - Gr(jw_k)||_F^2) )`` on
    the nodes of :func:`morbench.score.frequency_grid`."""
    h0, hr = _band_responses(plant, model, band, n_points, spacing)
    return ser_db(h0.reshape(-1), (h0 - hr).reshape(-1))


def ser_f_channels(plant: Any, model: Any, band: Band | tuple[float, float] | str, *,
                   n_points: int = 100, spacing: str = "log") -> np.ndarray:
    """Band SER of every output-input pair, dB, a ``(p, m)`` array: entry ``(i, j)`` is
    :func:`morbench.score.ser_f` of ``G_ij`` against ``Gr_ij`` (eq. 3.2)."""
    h0, hr = _band_responses(plant, model, band, n_points, spacing)
    p, m = h0.shape[1:]
    return np.array([[ser_db(h0[:, i, j], h0[:, i, j] - hr[:, i, j]) for j in range(m)]
                     for i in range(p)])


def hankel_singular_values_mimo(sys: Any) -> np.ndarray:
    """The Hankel singular values of a stable p x m system, largest first: ``svd(Lo^T Lc)``
    with the SB03OD Cholesky factors of the Gramians (the square-root method of
    :mod:`morbench.core.balanced`)."""
    s = as_dense_ss(sys)
    if s.nstates == 0:
        return np.zeros(0)
    if not _stable(s):
        raise MorbenchError("the Hankel singular values need a stable system; this one has "
                            "poles in the closed right half-plane")
    a, b, c = (np.asarray(x, dtype=float) for x in (s.A, s.B, s.C))
    lc, lo = gramian_factors(a, b, c)
    return np.linalg.svd(lo.T @ lc, compute_uv=False)


def hankel_bounds(hsv: np.ndarray, order: int) -> tuple[float, float]:
    """``(sigma_{r+1}, 2 sum_{k>r} sigma_k)`` for reduction order ``r``: every stable order-r
    model has an H-inf error at least the first; balanced truncation's is at most the second.
    """
    h = np.asarray(hsv, dtype=float)
    if not 0 <= order < h.size:
        raise MorbenchError(f"order must be in 0..{h.size - 1}, got {order}")
    return float(h[order]), float(2 * h[order:].sum())
