"""AAA rational approximation on the band's frequency samples, reduced to order r.

SciPy's :class:`scipy.interpolate.AAA` (Nakatsukasa, Sete and Trefethen 2018; SciPy >= 1.15)
fits a barycentric rational function to samples; it knows nothing of realness, stability or a
target order, so the plugin wraps it as follows (every step is deterministic):

1. **Samples.** ``H(j w_k)`` at the nodes of :func:`morbench.score.frequency_grid` (the 100
   log-spaced nodes of eq. 3.2 by default; ``n_points`` and ``spacing`` for a denser or linear
   grid), plus the conjugate samples ``H(-j w_k) = conj H(j w_k)``, so the approximant is
   nearly real.
2. **Candidate poles.** AAA is run with ``max_terms = m`` for ``m = r+1, r+2, ...`` up to the
   converged run (``rtol`` reached, at most ``max_terms``).  A run with ``m`` support points has
   ``m - 1`` poles.  Each run's poles are made *real-symmetric*: a pole in the upper half plane
   whose conjugate is also a pole (to 1e-6 relative) becomes an exact conjugate pair (average);
   an unpaired non-real pole gives two candidates, the pair ``(p, conj p)`` and the real pole
   ``Re p``; poles within 1e-9 relative of the real axis are made real.
3. **Stability** (option ``unstable``): ``"flip"`` (default) reflects a pole with ``Re p > 0``
   into the left half plane (``p -> -conj p``, same magnitude response of its factor);
   ``"drop"`` discards it.  Poles with ``|Re p| < 1e-9 |p|`` (on the axis) are always dropped.
4. **Order r.** Candidate groups (a real pole counts 1, a pair 2) are ranked by the in-band
   2-norm of their term in a least-squares fit with all of the run's poles; from the (at most
   ``max_candidates``) most dominant groups every combination of total order exactly ``r`` is
   refitted, and the one with the least in-band residual over all runs is kept.
5. **Refit.** For fixed poles the residues (real parameters: one per real pole, two per pair)
   and the feedthrough ``D`` (option ``feedthrough``, default True) are the linear least-squares
   solution on the band samples — unweighted on the log grid, i.e. exactly the SER_f of eq. 3.2
   is maximized for those poles.
6. The model is returned in real modal form (1x1 blocks for real poles, 2x2 rotation blocks
   for pairs): real coefficients, all poles in the open left half plane, order ``r``.

With noise-free samples the converged AAA run recovers the plant's poles, so step 4 also
contains modal truncation refitted in the band; the earlier runs add poles that are not plant
poles.  Band-aware (``uses_band = True``).
"""

from __future__ import annotations

import itertools
import math
import warnings
from collections.abc import Mapping
from typing import Any

import control as ct
import numpy as np

from morbench.core.bands import Band, resolve_band
from morbench.core.errors import MorbenchError, MorbenchWarning
from morbench.core.plugins import Option, ReducerBase
from morbench.core.score import frequency_grid, frequency_response
from morbench.core.systems import check_plant, system_order

__all__ = ["AAAReducer", "aaa_reduce", "candidate_pole_sets", "fit_residues"]

_UNSTABLE = ("flip", "drop")


class _Reflected(tuple):
    """A pole group AAA put in the right half-plane, reflected into the left (``unstable="flip"``);
    equal to the plain tuple, marked so that a model keeping it can say so."""


def _symmetrize(poles: np.ndarray, unstable: str) -> list[tuple[complex, ...]]:
    """Real-symmetric, stable candidate groups from one AAA run's poles."""
    groups: list[tuple[complex, ...]] = []
    poles = np.asarray(poles, dtype=complex)
    poles = poles[np.isfinite(poles)]
    used = np.zeros(poles.size, dtype=bool)
    for i, p in enumerate(poles):
        if used[i]:
            continue
        used[i] = True
        mag = max(abs(p), np.finfo(float).tiny)
        if abs(p.imag) <= 1e-9 * mag:
            cands: list[tuple[complex, ...]] = [(complex(p.real),)]
        else:
            # look for the conjugate partner
            d = np.abs(poles - np.conj(p))
            d[used] = np.inf
            j = int(np.argmin(d)) if d.size else -1
            if j >= 0 and d[j] <= 1e-6 * mag:
                used[j] = True
                q = 0.5 * (p + np.conj(poles[j]))
                q = complex(q.real, abs(q.imag))
                cands = [(q, q.conjugate())]
            else:
                q = complex(p.real, abs(p.imag))
                cands = [(q, q.conjugate()), (complex(p.real),)]
        for g in cands:
            re = g[0].real
            if abs(re) < 1e-9 * max(abs(g[0]), np.finfo(float).tiny):
                continue
            if re > 0:
                if unstable == "drop":
                    continue
                g = _Reflected(complex(-z.real, z.imag) for z in g)
            groups.append(g)
    return groups


def _basis(s: np.ndarray, groups: list[tuple[complex, ...]], feedthrough: bool) -> np.ndarray:
    """Real-parameter basis: columns ``phi`` with ``H(s) ~ sum theta_i phi_i(s)``."""
    cols = []
    for g in groups:
        if len(g) == 1:
            cols.append(1.0 / (s - g[0].real))
        else:
            p = g[0]
            # c/(s-p) + conj(c)/(s-conj p) with c = alpha + j beta
            cols.append(1.0 / (s - p) + 1.0 / (s - np.conj(p)))
            cols.append(1j / (s - p) - 1j / (s - np.conj(p)))
    if feedthrough:
        cols.append(np.ones_like(s))
    return np.column_stack(cols) if cols else np.zeros((s.size, 0), dtype=complex)


def fit_residues(
    w: np.ndarray, h: np.ndarray, groups: list[tuple[complex, ...]], feedthrough: bool = True
) -> tuple[np.ndarray, float]:
    """Least-squares real residues (and D) for fixed poles on samples ``h = H(j w)``.

    Returns the parameters and the residual 2-norm (over the positive-frequency samples).
    """
    s = 1j * np.asarray(w, dtype=float)
    phi = _basis(s, groups, feedthrough)
    m = np.vstack([phi.real, phi.imag])
    rhs = np.concatenate([h.real, h.imag])
    scale = np.linalg.norm(m, axis=0)
    scale[scale == 0] = 1.0
    theta, *_ = np.linalg.lstsq(m / scale, rhs, rcond=None)
    theta = theta / scale
    return theta, float(np.linalg.norm(m @ theta - rhs))


def _realize(
    groups: list[tuple[complex, ...]], theta: np.ndarray, feedthrough: bool
) -> ct.StateSpace:
    """Real modal state-space form of ``sum`` of the fitted terms (+ D)."""
    n = sum(len(g) for g in groups)
    a = np.zeros((n, n))
    b = np.zeros((n, 1))
    c = np.zeros((1, n))
    k = t = 0
    for g in groups:
        if len(g) == 1:
            a[k, k] = g[0].real
            b[k, 0] = 1.0
            c[0, k] = theta[t]
            k, t = k + 1, t + 1
        else:
            sg, om = g[0].real, g[0].imag
            # z = x1 + j x2, dz/dt = p z + u; y = 2 Re(c z) = 2 alpha x1 - 2 beta x2
            a[k : k + 2, k : k + 2] = [[sg, -om], [om, sg]]
            b[k, 0] = 1.0
            c[0, k], c[0, k + 1] = 2 * theta[t], -2 * theta[t + 1]
            k, t = k + 2, t + 2
    d = np.array([[theta[t] if feedthrough else 0.0]])
    return ct.ss(a, b, c, d)


def candidate_pole_sets(
    z: np.ndarray,
    y: np.ndarray,
    order: int,
    *,
    max_terms: int,
    rtol: float | None,
    unstable: str,
) -> list[list[tuple[complex, ...]]]:
    """Symmetrized, stabilized poles of AAA runs with ``order+1 .. max_terms`` support points."""
    sets = []
    scale = float(np.abs(y).max())
    tol = rtol if rtol is not None else np.finfo(float).eps ** 0.75
    for m in range(order + 1, max_terms + 1):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            approx = ct_aaa(z, y, m, rtol)
        sets.append(_symmetrize(approx.poles(), unstable))
        if approx.errors.size and approx.errors[-1] <= tol * scale:
            break
        if len(approx.support_points) < m:  # converged or cleaned up: more terms add nothing
            break
    return sets


def ct_aaa(z: np.ndarray, y: np.ndarray, m: int, rtol: float | None) -> Any:
    """``scipy.interpolate.AAA`` with ``max_terms = m`` (imported late: SciPy >= 1.15)."""
    try:
        from scipy.interpolate import AAA
    except ImportError:  # pragma: no cover - scipy < 1.15
        raise MorbenchError(
            "reducer 'aaa' needs scipy >= 1.15 (scipy.interpolate.AAA): pip install -U scipy"
        ) from None
    kw = {} if rtol is None else {"rtol": rtol}
    try:
        return AAA(z, y, max_terms=m, **kw)
    except (ValueError, np.linalg.LinAlgError) as e:
        raise MorbenchError(f"scipy's AAA failed on the band samples: {e}") from None


def aaa_reduce(
    plant: ct.LTI,
    order: int,
    band: Band,
    *,
    n_points: int = 100,
    spacing: str = "log",
    max_terms: int | None = None,
    rtol: float | None = None,
    unstable: str = "flip",
    feedthrough: bool = True,
    max_candidates: int = 12,
) -> ct.StateSpace:
    """AAA on the band samples, reduced to order ``order`` (see the module docstring)."""
    check_plant(plant, need_stable=False)
    n = system_order(plant)
    if not isinstance(order, int | np.integer) or not 1 <= order:
        raise MorbenchError(f"order must be a positive integer, got {order!r}")
    if order >= n:
        raise MorbenchError(
            f"order must be between 1 and {n - 1} for this {n}-state plant, got {order}"
        )
    if unstable not in _UNSTABLE:
        raise MorbenchError(f"unstable must be one of {', '.join(_UNSTABLE)}, got {unstable!r}")
    if not isinstance(max_candidates, int) or max_candidates < 1:
        raise MorbenchError(f"max_candidates must be a positive integer, got {max_candidates!r}")
    w = frequency_grid(band, n_points, spacing)  # validates n_points and spacing
    h = frequency_response(plant, w)
    if not np.all(np.isfinite(h)):
        raise MorbenchError("the plant's frequency response is not finite in the band")
    z = np.concatenate([1j * w, -1j * w])
    y = np.concatenate([h, np.conj(h)])
    cap = min(w.size, 100) if max_terms is None else int(max_terms)
    if cap < order + 1:
        raise MorbenchError(
            f"max_terms must be at least order + 1 = {order + 1} (an AAA run with m terms has "
            f"m - 1 poles), got {cap}"
        )
    best: tuple[float, list[tuple[complex, ...]], np.ndarray] | None = None
    for groups in candidate_pole_sets(z, y, order, max_terms=cap, rtol=rtol, unstable=unstable):
        if not groups:
            continue
        theta, _ = fit_residues(w, h, groups, feedthrough)
        # in-band size of each group's term in the all-poles fit
        s = 1j * w
        dom, t = [], 0
        for g in groups:
            k = len(g)
            term = _basis(s, [g], False) @ theta[t : t + k]
            dom.append(float(np.linalg.norm(term)))
            t += k
        ranked = [groups[i] for i in np.argsort(dom)[::-1][:max_candidates]]
        for k in range(1, order + 1):
            for combo in itertools.combinations(ranked, k):
                if sum(len(g) for g in combo) != order:
                    continue
                th, res = fit_residues(w, h, list(combo), feedthrough)
                if math.isfinite(res) and (best is None or res < best[0]):
                    best = (res, list(combo), th)
    if best is None:
        raise MorbenchError(
            f"AAA found no {order} stable real poles in the band; try unstable='flip', more "
            "samples (n_points) or a wider band"
        )
    reflected = [g for g in best[1] if isinstance(g, _Reflected)]
    if reflected:
        shown = ", ".join(f"{z:.4g}" for g in reflected for z in g)
        warnings.warn(
            f"aaa: the model keeps {sum(len(g) for g in reflected)} pole(s) that AAA placed in "
            f"the right half-plane, reflected into the left ({shown}); they may be spurious: "
            "compare with unstable='drop' or more samples (n_points)",
            MorbenchWarning, stacklevel=2,
        )
    return _realize(best[1], best[2], feedthrough)


class AAAReducer(ReducerBase):
    """AAA (SciPy) on the band's frequency samples, real and stable, refitted at order r.

    Options: ``n_points`` (100), ``spacing`` ("log"), ``max_terms`` (converged run, at most
    100), ``rtol`` (AAA's, eps**0.75), ``unstable`` ("flip" or "drop"), ``feedthrough`` (True),
    ``max_candidates`` (12).  See the module docstring for the method.
    """

    name = "aaa"
    option_spec = {
        "n_points": Option("int", lo=2, hi=100_000, help="frequency samples in the band"),
        "spacing": Option("str", choices=("log", "linear")),
        "max_terms": Option("int", lo=2, hi=1000, nullable=True),
        "rtol": Option("float", lo=0, lo_strict=True, nullable=True),
        "unstable": Option("str", choices=("flip", "drop")),
        "feedthrough": Option("bool"),
        "max_candidates": Option("int", lo=1, hi=1000),
    }
    description = "AAA rational fit of the band samples, stable real poles, LS refit at order r"
    needs = "plant"
    uses_band = True

    def reduce(
        self,
        plant: ct.LTI,
        order: int,
        band: Band | None = None,
        settings: Mapping[str, Any] | None = None,
    ) -> ct.StateSpace:
        b = resolve_band(band, None, self.name)
        return aaa_reduce(plant, order, b, **(settings or {}))
