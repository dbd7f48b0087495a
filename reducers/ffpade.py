"""FF-Padé: time-moment (Padé) matching at s = 0 coupled with a mid-band frequency fit.

X. Hu's FF-Padé method (IEEE TAC AC-32:243-246, 1987) as Shen (1993, §3.1 and Examples 3-5)
describes it: "frequency-fitting coupled with Padé approximation" — the low-frequency end is
kept by Padé / time-moment matching about s = 0 and the remaining coefficients are fitted to
the frequency response over a mid-frequency range.  The paper itself is not in our sources, so
this is a reconstruction; every choice is stated here and in ``docs/thesis-peers.md``.

Model (Hu's normalization, ascending powers, denominator constant 1)::

    Hr(s) = (b0 + b1 s + ... + bm s^m) / (1 + a1 s + ... + ar s^r),   m = r - 1 by default

* **Moment matching** (``moments = k``, default 2): with the plant's Taylor series
  ``G(s) = c0 + c1 s + c2 s^2 + ...`` the first ``k`` coefficients of ``Hr`` equal ``c0..c_{k-1}``,
  i.e. ``N(s) - D(s) G(s) = O(s^k)``: ``k`` linear equality constraints on ``(b, a)``.  ``k = 1``
  is DC-gain matching.  The default ``k = 2`` is evidence, not a guess: each printed FF-Padé
  model (eq. 3.15, 3.19, 3.23) reproduces exactly ``c0`` and ``c1`` of its plant and no more.
* **Frequency fit**: the remaining ``m + r + 1 - k`` coefficients minimise the linearized
  (Levy 1959) error ``sum |N(jw) - D(jw) G(jw)|^2 / |D_prev(jw)|^2`` over the band's nodes,
  iterated in the manner of Sanathanan and Koerner (1963): ``D_prev`` is the previous
  iteration's denominator (1 in the first, i.e. plain Levy), so at a fixed point the criterion
  is the output error ``sum |G - N/D|^2`` that eq. 3.2 scores.  The nodes are the scoring
  nodes, ``morbench.score.frequency_grid(band, n_points)`` (100 log-spaced points).
  ``iterations=0`` gives Levy's one-shot fit.
* **Band**: the band passed in (the harness passes the case's default band, the thesis'
  [w0, wB]); ``band=`` as an option overrides it.
* **No stability enforcement**: the method does not guarantee a stable model (Shen notes H4's
  printed one is unstable).  The model is returned as computed and ``model.info["stable"]``
  says whether it is; tables must show it.

The returned transfer function carries ``info`` (a dict): moments matched, band, iterations
run, whether the SK iteration converged, the final relative change, stability, poles.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import control as ct
import numpy as np
import scipy.linalg

from morbench.core.bands import Band, resolve_band
from morbench.core.errors import MorbenchError
from morbench.core.plants import as_dense
from morbench.core.plugins import Option, ReducerBase
from morbench.core.rational import lsq_eq, sk_fit
from morbench.core.score import frequency_grid, frequency_response
from morbench.core.systems import check_order, check_plant, coefficients

__all__ = ["FFPade", "lsq_eq", "taylor_coefficients"]


def taylor_coefficients(sys: ct.LTI, k: int) -> np.ndarray:
    """First ``k`` Taylor coefficients ``c0..c_{k-1}`` of ``sys`` about s = 0 (time moments).

    ``G(s) = sum c_i s^i``; ``c_i = (-1)^i m_i / i!`` with ``m_i`` the i-th time moment of the
    impulse response.  Computed by long division of the ascending polynomials; a sparse plant
    (:meth:`morbench.plants.SparsePlant.taylor_coefficients`) by sparse solves, never dense.
    """
    if hasattr(sys, "taylor_coefficients"):
        return np.asarray(sys.taylor_coefficients(k), dtype=float)
    if isinstance(sys, ct.StateSpace) and sys.nstates:
        return _state_space_moments(sys, k)
    num, den = coefficients(sys)
    n = np.asarray(num, dtype=float)[::-1]
    d = np.asarray(den, dtype=float)[::-1]
    if d[0] == 0.0:
        raise MorbenchError(
            "the plant has a pole at s = 0, so it has no Taylor series (time moments) there; "
            "moment matching needs a plant without integrators"
        )
    c = np.zeros(k)
    for i in range(k):
        acc = n[i] if i < n.size else 0.0
        for j in range(1, min(i, d.size - 1) + 1):
            acc -= d[j] * c[i - j]
        c[i] = acc / d[0]
    return c


def _state_space_moments(sys: ct.StateSpace, k: int) -> np.ndarray:
    """``c_0 = D - C A^-1 B``, ``c_i = -C A^-(i+1) B`` by one LU of A.

    Not through the transfer function: the characteristic polynomial of a plant of a few
    hundred states overflows or loses every digit (heat, n = 200, and beam, n = 348, give NaN
    coefficients, and the least-squares fit then fails), while the solves keep the accuracy
    of A's condition number.
    """
    a = np.asarray(sys.A, dtype=float)
    try:
        lu = scipy.linalg.lu_factor(a, check_finite=True)
    except (ValueError, np.linalg.LinAlgError) as e:  # pragma: no cover - non-finite A
        raise MorbenchError(f"the plant's A cannot be factored: {e}") from None
    if np.any(np.diag(lu[0]) == 0.0):
        raise MorbenchError(
            "the plant has a pole at s = 0, so it has no Taylor series (time moments) there; "
            "moment matching needs a plant without integrators"
        )
    v = scipy.linalg.lu_solve(lu, np.asarray(sys.B, dtype=float))
    c_out = np.asarray(sys.C, dtype=float)
    out = np.empty(int(k))
    for i in range(int(k)):
        out[i] = -float((c_out @ v).item()) + (float(np.asarray(sys.D).item()) if i == 0 else 0.0)
        v = scipy.linalg.lu_solve(lu, v)
    return out


def ffpade_fit(
    plant: ct.LTI,
    order: int,
    band: Band,
    *,
    moments: int = 2,
    num_degree: int | None = None,
    iterations: int = 50,
    n_points: int = 100,
    tol: float = 1e-10,
) -> tuple[ct.TransferFunction, dict[str, Any]]:
    """The FF-Padé computation (see the module docstring); returns the model and diagnostics."""
    r = order
    m = r - 1 if num_degree is None else int(num_degree)
    if not 0 <= m <= r:
        raise MorbenchError(f"num_degree must be between 0 and the order {r}, got {m}")
    n_unknown = m + 1 + r
    if not 1 <= moments <= n_unknown:
        raise MorbenchError(
            f"moments must be between 1 (DC gain) and {n_unknown} (pure Padé) for order {r} "
            f"with a degree-{m} numerator, got {moments}"
        )
    if iterations < 0:
        raise MorbenchError(f"iterations must be >= 0, got {iterations}")
    # frequency scaling s = ws * z for conditioning; unknowns in z: bz_i = b_i ws^i, az_j = ...
    ws = math.sqrt(band.w1 * band.w2)
    c = taylor_coefficients(plant, moments) * ws ** np.arange(moments)
    w = frequency_grid(band, n_points)
    g = frequency_response(plant, w)
    # moment constraints: b_i - sum_{j=1..min(i,r)} a_j c_{i-j} = c_i
    cmat = np.zeros((moments, n_unknown))
    for i in range(moments):
        if i <= m:
            cmat[i, i] = 1.0
        for j in range(1, min(i, r) + 1):
            cmat[i, m + j] = -c[i - j]
    num_desc, den_desc, fit = sk_fit(w, g, r, m, ws=ws, constraints=(cmat, c),
                                     iterations=iterations, tol=tol)
    model = ct.tf(num_desc, den_desc)
    b = np.asarray(fit["ascending_num"])
    a = np.asarray(fit["ascending_den"])
    change = fit["last_relative_change"]
    done = fit["iterations"]
    p = np.roots(den_desc)
    info = {
        "method": "ffpade",
        "moments_matched": moments,
        "num_degree": m,
        "band": (band.w1, band.w2),
        "n_points": n_points,
        "iterations": done,
        "converged": bool(change < tol) or iterations == 0,
        "last_relative_change": change,
        "stable": bool(np.all(p.real < 0)),
        "poles": p.tolist(),
        "ascending_num": b.tolist(),
        "ascending_den": a.tolist(),
    }
    return model, info


class FFPade(ReducerBase):
    """Hu's FF-Padé: Padé (time-moment) matching at s = 0 plus a Levy/SK mid-band fit.

    Options: ``moments`` (k, default 2 as in the printed models), ``num_degree`` (default r-1),
    ``iterations`` (Sanathanan-Koerner iterations after the Levy fit, default 50; 0 = Levy only),
    ``n_points`` (band nodes, default 100); ``band`` defaults to the case's default band.
    The model may be unstable; ``model.info["stable"]`` says so.
    """

    name = "ffpade"
    option_spec = {
        "moments": Option("int", lo=1, hi=50, help="time moments matched at s = 0"),
        "num_degree": Option("int", lo=0, nullable=True, help="numerator degree (default r-1)"),
        "iterations": Option("int", lo=0, hi=10_000, help="SK iterations"),
        "n_points": Option("int", lo=2, hi=100_000, help="frequency samples in the band"),
    }
    unstable_reason = (
        "time-moment (Pade) matching does not preserve stability "
        "(Shen: H4's printed FF-Pade model is unstable)"
    )
    description = "FF-Padé (Hu 1987): time-moment matching at s=0 + SK-iterated mid-band LS fit"
    needs = "plant"
    uses_band = True

    def reduce(
        self,
        plant: ct.LTI,
        order: int,
        band: Band | None = None,
        settings: Mapping[str, Any] | None = None,
    ) -> ct.TransferFunction:
        if not hasattr(plant, "taylor_coefficients"):  # sparse plants: moments by sparse LU
            plant = as_dense(plant, self.name)  # else densified within the limit
        s = settings or {}
        moments = s.get("moments", 2)
        num_degree = s.get("num_degree")
        iterations = s.get("iterations", 50)
        n_points = s.get("n_points", 100)
        check_plant(plant, need_stable=False)
        order = check_order(plant, order)
        b = resolve_band(band, None, "ffpade")
        model, info = ffpade_fit(
            plant,
            order,
            b,
            moments=int(moments),
            num_degree=num_degree,
            iterations=int(iterations),
            n_points=int(n_points),
        )
        model.info = info
        return model
