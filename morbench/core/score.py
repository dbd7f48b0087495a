"""Scores of a reduced model against its plant (Shen 1993, §3.3).

All functions are pure: they take python-control systems and return numbers.

* :func:`ser_f` — frequency-domain signal-to-error ratio over a band, eq. 3.2;
* :func:`ser_t` — time-domain signal-to-error ratio of step or impulse responses, eq. 3.1;
* :func:`hinf_error` — ``||G - Gr||_inf`` (for a sparse or response-only plant:
  :func:`sampled_hinf_error`, a refined sampled peak);
* :func:`hankel_bound` — the Hankel singular value sigma_{r+1} of the plant, a lower bound on the
  H-inf error of *any* stable order-r model (Glover 1984); for a sparse plant from low-rank
  Gramian factors (:mod:`morbench.core.lowrank`), never densified;
* :func:`dc_gain_error`, :func:`morbench.core.systems.is_stable`.

A model identical to its plant has zero error and an SER of ``+inf`` (returned as
``math.inf``; JSON output writes it as ``null``, CSV as ``inf``).
"""

from __future__ import annotations

import math
import warnings
from typing import Literal

import control as ct
import numpy as np

from morbench.core.balanced import hankel_singular_values
from morbench.core.bands import Band, parse_band
from morbench.core.errors import MorbenchError
from morbench.core.plants import SparsePlant, is_large
from morbench.core.systems import as_ss, check_plant, is_stable, poles

__all__ = [
    "check_model",
    "dc_gain_error",
    "frequency_grid",
    "frequency_response",
    "hankel_bound",
    "hinf_error",
    "hinf_grid",
    "sampled_hinf_error",
    "score_model",
    "ser_db",
    "ser_f",
    "ser_t",
    "time_grid",
    "time_response",
]

Spacing = Literal["log", "linear"]
Response = Literal["step", "impulse"]


def ser_db(reference: np.ndarray, error: np.ndarray) -> float:
    """``20 log10(||reference||_2 / ||error||_2)``.

    ``inf`` when the error is exactly zero, ``-inf`` when it overflows, ``nan`` if undefined.
    """
    with np.errstate(all="ignore"):
        num = float(np.linalg.norm(reference))
        den = float(np.linalg.norm(error))
    if math.isnan(num):
        return math.nan
    if math.isnan(den):  # the model's response overflowed to inf - inf
        return -math.inf
    if math.isinf(den):  # e.g. an unstable model's response overflowed
        return -math.inf
    if den == 0.0:
        return math.inf
    if num == 0.0:
        return -math.inf
    return 20.0 * math.log10(num / den)


def frequency_grid(
    band: Band | tuple[float, float] | str, n_points: int = 100, spacing: Spacing = "log"
) -> np.ndarray:
    """The frequency nodes of eq. 3.2: MATLAB's ``logspace(log10 w1, log10 w2, n)`` by default."""
    b = parse_band(band)
    if n_points < 2:
        raise MorbenchError(f"need at least 2 frequency points, got {n_points}")
    if spacing == "log":
        return np.logspace(math.log10(b.w1), math.log10(b.w2), int(n_points))
    if spacing == "linear":
        return np.linspace(b.w1, b.w2, int(n_points))
    raise MorbenchError(f"spacing must be 'log' or 'linear', got '{spacing}'")


def frequency_response(sys: ct.LTI, w: np.ndarray) -> np.ndarray:
    """Complex frequency response H(jw) of a SISO system at the frequencies ``w`` (rad/s)."""
    return np.asarray(sys(1j * np.asarray(w, dtype=float)), dtype=complex).reshape(-1)


def ser_f(
    plant: ct.LTI,
    model: ct.LTI,
    band: Band | tuple[float, float] | str,
    *,
    n_points: int = 100,
    spacing: Spacing = "log",
) -> float:
    """Frequency-domain signal-to-error ratio in dB (Shen eq. 3.2).

    .. math:: SER_f = 20 \\log_{10} \\frac{\\|H_o(j\\omega)\\|_2}
              {\\|H_o(j\\omega)-H_r(j\\omega)\\|_2}, \\quad \\omega \\in [\\omega_1, \\omega_2]

    As in the thesis (footnote to eq. 3.2), the norms are discrete 2-norms over ``n_points``
    nodes ``logspace(w1, w2, 100)``; ``spacing="linear"`` gives a uniform grid instead.

    Parameters
    ----------
    plant, model : control.LTI
        Original and reduced systems (SISO, continuous time).
    band : Band, (w1, w2) or "W1:W2"
        Frequency range in rad/s.
    n_points : int
        Number of frequency nodes (default 100).
    spacing : {"log", "linear"}
    """
    w = frequency_grid(band, n_points, spacing)
    h0 = frequency_response(plant, w)
    hr = frequency_response(model, w)
    return ser_db(h0, h0 - hr)


def time_grid(horizon: float, n_points: int = 2001) -> np.ndarray:
    """Uniform time grid on [0, T_s]."""
    if not (math.isfinite(horizon) and horizon > 0):
        raise MorbenchError(f"the time horizon must be a positive number of seconds, got {horizon}")
    if n_points < 2:
        raise MorbenchError(f"need at least 2 time points, got {n_points}")
    return np.linspace(0.0, float(horizon), int(n_points))


def time_response(sys: ct.LTI, kind: Response, t: np.ndarray) -> np.ndarray:
    """Exact sampled step or impulse response of ``sys`` at the times ``t``.

    python-control discretizes exactly (matrix exponential) on the uniform grid.  For an impulse
    response the Dirac part ``D delta(t)`` of a non-strictly-proper model is left out: its L2 norm
    is infinite, and the thesis (Fig. 3.20) compares the regular parts.
    """
    if kind not in ("step", "impulse"):
        raise MorbenchError(f"response must be 'step' or 'impulse', got '{kind}'")
    s = as_ss(sys)
    # an unstable model's response may overflow: that is a score (-inf dB), not a warning
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        if kind == "step":
            return np.asarray(ct.step_response(s, T=t).outputs, dtype=float).reshape(-1)
        s0 = ct.ss(s.A, s.B, s.C, np.zeros_like(s.D))
        if s0.nstates == 0:
            return np.zeros_like(t)
        return np.asarray(ct.impulse_response(s0, T=t).outputs, dtype=float).reshape(-1)


def ser_t(
    plant: ct.LTI,
    model: ct.LTI,
    horizon: float,
    *,
    response: Response = "step",
    n_points: int = 2001,
) -> float:
    """Time-domain signal-to-error ratio in dB (Shen eq. 3.1).

    .. math:: SER_t = 20 \\log_{10} \\frac{\\|h_o(t)\\|_2}{\\|h_o(t)-h_r(t)\\|_2},
              \\quad t \\in [0, T_s]

    The L2 norms are taken on a uniform grid of ``n_points`` samples of [0, T_s] (the grid
    spacing cancels in the ratio).  An unstable model still gets a finite score over [0, T_s].
    """
    t = time_grid(horizon, n_points)
    h0 = time_response(plant, response, t)
    hr = time_response(model, response, t)
    return ser_db(h0, h0 - hr)


def hinf_error(plant: ct.LTI, model: ct.LTI) -> float:
    """``||G - Gr||_inf``; ``inf`` when the model is unstable (its error is not in H-inf).

    Computed by python-control's ``linfnorm`` (SLICOT AB13DD, a level-set method), not by
    sampling a grid.  A sparse or frequency-response plant (:mod:`morbench.plants`) is not
    densified: :func:`sampled_hinf_error` (a lower bound of the norm).
    """
    if not is_stable(model):
        return math.inf
    if is_large(plant):
        return sampled_hinf_error(plant, model)
    err = as_ss(plant) - as_ss(model)
    if err.nstates == 0:
        return float(np.abs(err.D).max())
    gpeak, _ = ct.linfnorm(err)
    return float(gpeak)


def hinf_grid(model: ct.LTI, band: Band | tuple[float, float] | None = None,
              per_decade: int = 50) -> np.ndarray:
    """Log-spaced frequencies for a sampled H-inf error: [1e-4, 1e4] rad/s widened to two
    decades beyond the model's poles and the band, ``per_decade`` points a decade."""
    p = np.abs(poles(model))
    p = p[p > 0]
    lo, hi = 1e-4, 1e4
    if p.size:
        lo, hi = min(lo, float(p.min()) / 100), max(hi, float(p.max()) * 100)
    if band is not None:
        b = parse_band(band)
        lo, hi = min(lo, b.w1 / 100), max(hi, b.w2 * 100 if math.isfinite(b.w2) else hi)
    n = int(math.ceil(per_decade * math.log10(hi / lo))) + 1
    return np.geomspace(lo, hi, n)


def sampled_hinf_error(
    plant: ct.LTI, model: ct.LTI, w: np.ndarray | None = None, h0: np.ndarray | None = None,
    *, refine: int = 3,
) -> float:
    """``max_w |G(jw) - Gr(jw)|`` over ``w`` (default :func:`hinf_grid`), each of the
    ``refine`` largest local peaks then maximized between its grid neighbours (bounded scalar
    search in log w, SciPy ``minimize_scalar``).  A lower bound of the H-inf norm, for plants
    known by their frequency response or too large to densify.  ``h0``: ``G(jw)`` if known.
    ``inf`` when the model is unstable."""
    from scipy.optimize import minimize_scalar

    if not is_stable(model):
        return math.inf
    w = hinf_grid(model) if w is None else np.asarray(w, dtype=float)
    g = frequency_response(plant, w) if h0 is None else np.asarray(h0, dtype=complex)
    e = np.abs(g - frequency_response(model, w))
    best = float(e.max())
    inner = np.flatnonzero((e[1:-1] >= e[:-2]) & (e[1:-1] >= e[2:])) + 1
    for i in inner[np.argsort(e[inner])[::-1][:refine]]:
        def neg(lw: float) -> float:
            x = 10.0**lw
            return -abs(complex(plant(1j * x)) - complex(model(1j * x)))

        r = minimize_scalar(neg, bounds=(math.log10(w[i - 1]), math.log10(w[i + 1])),
                            method="bounded", options={"xatol": 1e-6, "maxiter": 40})
        best = max(best, -float(r.fun))
    return best


def hankel_bound(plant: ct.LTI, order: int) -> float:
    """sigma_{r+1}: the (r+1)-th Hankel singular value of the plant.

    No stable model of order ``order`` has an H-inf error below it (Glover 1984), so
    ``hinf_error / hankel_bound >= 1`` measures how far a model is from the best possible.
    A :class:`SparsePlant`'s sigmas come from low-rank Gramian factors
    (:func:`morbench.core.lowrank.lowrank_hsv`, cached on the plant).
    """
    check_plant(plant)
    if isinstance(plant, SparsePlant):
        from morbench.core.lowrank import lowrank_hsv

        hsv = getattr(plant, "_lowrank_hsv", None)
        if hsv is None or hsv.size <= order:  # low-rank Gramians by quadrature, once
            hsv = lowrank_hsv(plant, rtol=1e-5, count=order + 1)
            object.__setattr__(plant, "_lowrank_hsv", hsv)
    elif is_large(plant):
        raise MorbenchError("the Hankel bound needs a state-space plant; a frequency-response "
                            "plant has none")
    else:
        hsv = hankel_singular_values(plant)  # square-root method: never NaN (not control.hsvd)
    if not 0 <= order < hsv.size:
        raise MorbenchError(f"order must be in 0..{hsv.size - 1} for this plant, got {order}")
    return float(hsv[order])


def dc_gain_error(plant: ct.LTI, model: ct.LTI) -> float:
    """Relative DC-gain error ``|Gr(0) - G(0)| / |G(0)|`` (absolute when G(0) = 0)."""
    g0 = complex(plant(0j))
    gr = complex(model(0j))
    if not (np.isfinite(g0) and np.isfinite(gr)):
        return math.inf
    diff = abs(gr - g0)
    return diff / abs(g0) if g0 != 0 else diff


def check_model(model: object, name: str = "model") -> None:
    """Refuse a model no score can be computed for, before any solver runs.

    Checks: a python-control SISO continuous-time system; finite coefficients (state-space
    matrices, or numerator and denominator); a denominator with a non-zero leading
    coefficient that stays finite when made monic (``[1e308] / [1e-308, 1]`` overflows to
    ``inf``); proper.  Without this check such a model reached SLICOT's TD04AD through
    ``control.ss`` and never returned, or became NaN scores.

    Raises
    ------
    MorbenchError
        Naming the problem and the fix.
    """
    if not isinstance(model, ct.LTI):
        raise MorbenchError(f"the {name} must be a python-control system (control.tf or "
                            f"control.ss), got {type(model).__name__}")
    if model.ninputs != 1 or model.noutputs != 1:
        raise MorbenchError(f"the {name} must be SISO, got {model.noutputs} outputs x "
                            f"{model.ninputs} inputs")
    if model.dt not in (0, None):
        raise MorbenchError(f"the {name} must be continuous-time (dt=0); convert it with "
                            "control.d2c")
    if isinstance(model, ct.StateSpace):
        if not all(np.all(np.isfinite(np.asarray(m, dtype=float)))
                   for m in (model.A, model.B, model.C, model.D)):
            raise MorbenchError(f"the {name}'s state-space matrices have NaN or inf entries; "
                                "give finite numbers")
        return
    num = np.atleast_1d(np.asarray(model.num[0][0], dtype=float))
    den = np.atleast_1d(np.asarray(model.den[0][0], dtype=float))
    if not (np.all(np.isfinite(num)) and np.all(np.isfinite(den))):
        raise MorbenchError(f"the {name} has NaN or inf coefficients; give finite numbers")
    den = np.trim_zeros(den, "f")
    if den.size == 0:
        raise MorbenchError(f"the {name}'s denominator is zero; give a non-zero polynomial")
    with np.errstate(all="ignore"):
        monic = np.concatenate([num / den[0], den / den[0]])
    if not np.all(np.isfinite(monic)):
        raise MorbenchError(
            f"the {name}'s coefficients overflow when its denominator is made monic (leading "
            f"coefficient {den[0]:.3g}, largest {np.max(np.abs(np.r_[num, den])):.3g}); "
            "rescale the model (time or gain units)")
    if np.trim_zeros(num, "f").size > den.size:
        raise MorbenchError(f"the {name} is improper (numerator degree above the "
                            "denominator's); no score is defined for it")


def score_model(
    plant: ct.LTI,
    model: ct.LTI,
    *,
    band: Band | tuple[float, float] | str,
    order: int,
    response: Response = "step",
    horizon: float = 1.0,
    n_points: int = 100,
    spacing: Spacing = "log",
) -> dict[str, float | bool]:
    """Every score of one model in one band, as a flat dict (one table row's numbers).

    A score that comes out NaN is an error (:class:`MorbenchError` naming it), not a number in
    a table; ``inf`` (an unstable model's H-inf error) is a value.  The model's numbers are
    checked first (:func:`check_model`).
    """
    check_model(model)
    out = {
        "ser_f_db": ser_f(plant, model, band, n_points=n_points, spacing=spacing),
        "ser_t_db": ser_t(plant, model, horizon, response=response),
        "hinf_error": hinf_error(plant, model),
        "hankel_bound": hankel_bound(plant, order),
        "dc_gain_error": dc_gain_error(plant, model),
        "stable": is_stable(model),
    }
    nan = [k for k, v in out.items() if isinstance(v, float) and math.isnan(v)]
    if nan:
        raise MorbenchError(
            f"the score(s) {', '.join(nan)} came out NaN for this model (non-finite "
            "coefficients or a response that over- or underflows); check the model's numbers"
        )
    inf = [k for k in ("ser_f_db", "ser_t_db", "hinf_error") if out["stable"]
           and math.isinf(out[k]) and not (k != "hinf_error" and out[k] > 0)]
    if inf:  # a stable model's error is finite: an infinite one is an overflow, not a score
        raise MorbenchError(
            f"the score(s) {', '.join(inf)} came out infinite for this stable model (its "
            "response over- or underflows: poles or gains far outside the plant's scale); "
            "rescale the model (time or gain units)"
        )
    return out
