"""compare: where a model fails against measured data.

Overall SER and fit % (MATLAB ``compare``'s NRMSE), SER per frequency band and per time window,
a noise floor and noise ceiling overall and per band (defined in :func:`noise_floor`),
``failing`` bands, residual whiteness (autocorrelation, Ljung-Box) and residual-input
cross-correlation with 99 % bounds (as MATLAB ``resid``).  The initial state is estimated by
least squares on the free response (see :mod:`morbench.diagnosis.simulate`).
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path
from typing import Any

import numpy as np
from scipy import signal, stats
from scipy.optimize import least_squares

from morbench.core.bands import parse_band
from morbench.core.errors import MorbenchError
from morbench.core.hold import INTERSAMPLE as HOLD_INTERSAMPLE
from morbench.core.hold import RULE, check_hold, judge_hold
from morbench.core.score import ser_db
from morbench.core.validate import check_signal_scale
from morbench.identification.initial_state import (
    OBSERVER_X0_METHOD,
    check_x0_method,
    observer_estimate,
)

from ._threads import single_threaded_blas
from .compare_result import CompareResult
from .data import Data, load_csv
from .distortion import levels, noise_residuals
from .model import Model, load_model, require_stable
from .oefit import lsq

__all__ = ["CompareResult", "check_output_varies", "compare", "excited_range", "noise_floor",
           "octave_bands", "parse_bands"]

Z99 = 2.5758293035489004  # two-sided 99 % normal quantile
CEILING_MIN_SAMPLES = 128  # fewer samples: no noise ceiling (16 FIR taps, 7 Welch averages)
CEILING_DEFINITION = (
    "noise ceiling = output power / noise power, the noise being the period-to-period variance "
    "(periodic input) or the residual of a cross-validated polynomial NFIR refit (otherwise): "
    "the SER any model can reach without fitting noise; best-linear (BLA) ceiling = output "
    "power / what the best of (a) a FIR model of u -> y with min(N/8, 800) taps and (b) the "
    "compared model plus such a FIR correction leaves unexplained: the SER any linear model "
    "can reach; nonlinear distortion = the BLA floor minus the noise"
)
NO_LEVELS = levels(0.0, None, None)
X0_METHOD = "least squares on the free response (all initial states free)"
INTERSAMPLE = HOLD_INTERSAMPLE
INTERSAMPLE_RULE = RULE  # the one rule for auto (morbench.core.hold)


def pick_hold(rss: dict[str, float], N: int, u: np.ndarray,
              declared: str | None = None) -> tuple[str, str]:
    """(hold, reason) by :data:`morbench.core.hold.RULE` (:func:`morbench.core.hold.judge_hold`)."""
    c = judge_hold(rss, N, u, declared)
    return c.hold, c.reason


def check_intersample(value: str | None) -> str:
    """``auto`` (also for None and the old ``data``), ``zoh`` or ``foh``
    (:func:`morbench.core.hold.check_hold`)."""
    if isinstance(value, str) and value.strip().lower() == "data":
        return "auto"
    return check_hold(value, what="--intersample")


def choose_hold(model: Model, u: np.ndarray, y: np.ndarray, dt: float,
                intersample: str = "auto",
                x0_method: str = "lstsq", *,
                declared: str | None = None) -> tuple[str, dict[str, Any], dict[str, Any]]:
    """The hold to use, the simulations by hold {hold: (yhat, x0)} and the JSON block.

    ``intersample`` ``zoh``/``foh`` is taken as given (the other hold is still simulated and its
    SER reported); ``auto`` picks by :data:`morbench.core.hold.RULE` (``declared``: the data's own
    hold, kept where the holds fit alike).
    """
    req = check_intersample(intersample)
    sims: dict[str, Any] = {}
    ser: dict[str, float] = {}
    rss: dict[str, float] = {}
    for h in (("zoh", "foh") if req == "auto" else (req,)):
        yhat, x0 = (_estimate_x0(model, u, y, dt, h) if x0_method == "lstsq" else
                    observer_estimate(model, u, y, dt, h))  # Appendix C (initial_state.py)
        sims[h] = (yhat, x0)
        ok = bool(np.all(np.isfinite(yhat)))
        ser[h] = safe_ser_db(y, y - yhat) if ok else -math.inf
        rss[h] = float(np.sum((y - yhat) ** 2)) if ok else math.inf
    alike = False
    if req == "auto":
        c = judge_hold(rss, y.shape[0], u, declared)
        chosen, why, alike = c.hold, c.reason, c.alike
    else:
        chosen, why = req, "as given (the data's intersample or --intersample)"
    block = {"requested": req, "chosen": chosen, "ser_db": ser,
             "basis": "model as given" if req == "auto" else "given",
             "reason": why, "alike": alike,
             "rule": INTERSAMPLE_RULE if req == "auto" else None}
    return chosen, sims, block


def _norm(x: np.ndarray) -> float:
    """The 2-norm without under/overflow for tiny or huge values (``np.linalg.norm`` squares)."""
    x = np.asarray(x, dtype=float)
    m = float(np.max(np.abs(x))) if x.size else 0.0
    if m == 0 or not math.isfinite(m):
        return m
    return m * float(np.linalg.norm(x / m))


def safe_ser_db(reference: np.ndarray, error: np.ndarray) -> float:
    """:func:`morbench.score.ser_db` computed from scaled norms (no underflow at 1e-200)."""
    num, den = _norm(reference), _norm(error)
    if num > 0 and den > 0 and math.isfinite(num) and math.isfinite(den):
        return 20.0 * (math.log10(num) - math.log10(den))
    return ser_db(reference, error)


def fit_percent(y: np.ndarray, yhat: np.ndarray) -> float:
    """MATLAB ``compare``'s fit: 100 (1 - ||y - yhat|| / ||y - mean(y)||)."""
    den = _norm(y - y.mean())
    if den == 0:
        return -math.inf
    return 100.0 * (1.0 - _norm(y - yhat) / den)


def welch_nperseg(N: int) -> int:
    return int(max(32, 2 ** int(math.floor(math.log2(max(N // 8, 32))))))


def excited_range(u: np.ndarray, dt: float, level_db: float = -20.0) -> tuple[float, float]:
    """Frequencies (rad/s) where the input spectrum is within ``level_db`` of its peak."""
    u = np.asarray(u, dtype=float)
    if u.ndim == 1:
        u = u[:, None]
    nper = welch_nperseg(u.shape[0])
    f, P = signal.welch(u, fs=1.0 / dt, nperseg=nper, axis=0, detrend="constant")
    P = P.sum(axis=1)
    w = 2 * math.pi * f
    ok = (P >= P[1:].max() * 10 ** (level_db / 10)) & (w > 0)
    if not ok.any():
        raise MorbenchError("the input has no power above DC; excite the system")
    df = w[1] - w[0]
    return float(max(w[ok].min() - df / 2, df / 2)), float(min(w[ok].max() + df / 2, w[-1]))


def octave_bands(w1: float, w2: float) -> list[tuple[float, float]]:
    edges = [w1]
    while edges[-1] * 2 < w2 * 1.0001:
        edges.append(edges[-1] * 2)
    if w2 / edges[-1] > 1.25 or len(edges) == 1:
        edges.append(w2)
    else:
        edges[-1] = w2
    return list(zip(edges[:-1], edges[1:], strict=True))


def parse_bands(text: str | None, u: np.ndarray, dt: float) -> list[tuple[float, float]]:
    """``"0.1:1,1:10"`` or None/"octaves" (octave bands over the excited range)."""
    nyq = math.pi / dt
    if text is None or text == "octaves":
        return octave_bands(*excited_range(u, dt))
    out = []
    n = int(np.asarray(u).shape[0])
    w_res = 2 * math.pi / (n * dt)  # the record's frequency resolution (rad/s)
    for part in text.split(","):
        if ":" not in part:
            raise MorbenchError(f"--bands '{part}': write each band as W1:W2 in rad/s, e.g. 0.1:1")
        b = parse_band(part.strip())
        if b.w1 >= nyq:
            raise MorbenchError(f"band {part} starts above the Nyquist frequency {nyq:.4g} rad/s")
        k1, k2 = math.ceil(b.w1 / w_res - 1e-9), min(b.w2, nyq) / w_res
        if k2 < k1:  # no DFT bin inside the band
            raise MorbenchError(
                f"band {part} holds no frequency of this record (resolution {w_res:.4g} rad/s "
                f"over {n * dt:g} s): widen it or measure longer"
            )
        out.append((b.w1, min(b.w2, nyq)))
    return out


def _estimate_x0(model: Model, u: np.ndarray, y: np.ndarray, dt: float, hold: str = "zoh"):
    """Forced + free response with x0 by least squares; returns yhat (N x p) and x0."""
    if model.siso and model.nonlinear_state:
        y1 = y[:, 0]
        x0g = np.array([y1[0], (y1[1] - y1[0]) / dt])
        ym = float(np.max(np.abs(y1)))

        def res(x):
            r = y1 - model.simulate_duffing(u[:, 0], dt, (x[0], x[1]), hold=hold, ymax=ym)
            return np.where(np.isfinite(r), r, 1e6)

        sol = least_squares(res, x0g, x_scale="jac", max_nfev=60)
        return model.simulate_duffing(u[:, 0], dt, tuple(sol.x), hold=hold,
                                      ymax=ym)[:, None], sol.x
    yf, Ob = model.simulate(u, dt, hold)
    if model.siso and model.output_mapped:  # Wiener: x0 on the inverse-mapped output
        x0 = lsq(Ob, model.invert_output(y[:, 0]) - yf[:, 0]) if Ob.shape[1] else np.zeros(0)
        return model.apply_output(yf[:, 0] + Ob @ x0)[:, None], x0
    if Ob.shape[1] == 0:
        return yf, np.zeros(0)
    x0 = lsq(Ob, (y - yf).reshape(-1, order="C") if y.shape[1] > 1 else y[:, 0] - yf[:, 0])
    free = (Ob @ x0).reshape(y.shape) if y.shape[1] > 1 else (Ob @ x0)[:, None]
    return yf + free, x0


def _acf(e: np.ndarray, K: int) -> np.ndarray:
    e = e - e.mean()
    N = e.size
    c0 = float(e @ e) / N
    return np.array([float(e[: N - k] @ e[k:]) / N / c0 for k in range(K + 1)])


def whiteness(e: np.ndarray, K: int = 25) -> dict[str, Any]:
    """Residual autocorrelation for lags 1..K, 99 % bound, Ljung-Box test."""
    N = e.size
    r = _acf(e, K)
    Q = float(N * (N + 2) * np.sum(r[1:] ** 2 / (N - np.arange(1, K + 1))))
    p = float(stats.chi2.sf(Q, K))
    bound = Z99 / math.sqrt(N)
    return {
        "lags": K,
        "autocorrelation": [float(v) for v in r[1:]],
        "bound_99": bound,
        "n_outside": int(np.sum(np.abs(r[1:]) > bound)),
        "ljung_box_q": Q,
        "p_value": p,
        "white": bool(p > 0.01),
    }


def independence(e: np.ndarray, u: np.ndarray, K: int = 25) -> dict[str, Any]:
    """Residual-input cross-correlation r_eu(tau), tau = -K..K, with MATLAB resid's 99 % bound."""
    N = e.size
    e0, u0 = e - e.mean(), u - u.mean()
    se, su = float(np.linalg.norm(e0)), float(np.linalg.norm(u0))
    lags = np.arange(-K, K + 1)
    if se == 0 or su == 0:
        r = np.zeros(lags.size)
    else:
        r = np.array([float(e0[max(0, t):N + min(0, t)] @ u0[max(0, -t):N - max(0, t)])
                      for t in lags]) / (se * su)
    # var r_eu(tau) ~ (1/N) sum_k r_ee(k) r_uu(k)  (Ljung, System Identification, eq. 16.68)
    M = min(K * 4, N // 4)
    ree = _acf(e, M)
    ruu = _acf(u, M) if su else np.zeros(M + 1)
    var = (ree[0] * ruu[0] + 2 * float(ree[1:] @ ruu[1:])) / N
    bound = Z99 * math.sqrt(max(var, 1.0 / N * 1e-6))
    return {
        "lags": [int(v) for v in lags],
        "cross_correlation": [float(v) for v in r],
        "bound_99": bound,
        "n_outside": int(np.sum(np.abs(r) > bound)),
        "max_abs": float(np.max(np.abs(r))),
        "independent": bool(np.all(np.abs(r) <= bound)),
    }


def fir_residual(y: np.ndarray, u: np.ndarray, taps: int | None = None) -> np.ndarray:
    """Residual of a long FIR model: the noise-floor estimate.

    A FIR model with ``taps`` coefficients per input (default N/8, at most 800), fitted by
    least squares on the record's rows (the input zero before it; normal equations from FFT
    correlations, :func:`~morbench.diagnosis.distortion.normal_equations`), is flexible enough
    to follow any stable linear system whose impulse response dies out within the taps; what it
    cannot explain is measurement noise (and nonlinear distortion, which counts as noise here).
    The first ``taps`` samples (the unknown initial state) are dropped and the rest scaled by
    ``n_kept / (n_kept - dof)``, ``dof`` the kept rows' share of the hat matrix's trace
    (:func:`~morbench.diagnosis.distortion.kept_dof`): the degrees of freedom the fit really
    took there, fewer than ``m taps`` when the input excites few frequencies (a multisine).
    """
    from .distortion import head_rows, kept_dof, normal_equations, ridge_solve

    N = y.size
    L = int(taps or min(800, max(8, N // 8)))
    m = u.shape[1]
    X = [u[:, i] - u[:, i].mean() for i in range(m)]
    z = y - y.mean()
    R, r, _ = normal_equations(z, X, [L] * m)
    h = ridge_solve(R, r)
    yhat = np.zeros(N)
    for i in range(m):
        yhat += signal.oaconvolve(X[i], h[i * L:(i + 1) * L])[:N]
    res = z - yhat
    drop = L if N - L >= 64 else 0
    dof = kept_dof(R, head_rows(X, [L] * m, drop)) if drop else float(m * L)
    return res[drop:] * math.sqrt((N - drop) / max(1.0, N - drop - dof))


def noise_floor(y: np.ndarray, e: np.ndarray, u: np.ndarray) -> dict[str, Any]:
    """The noise-floor residual of each output and how it was obtained.

    The noise floor is what no linear correction with a memory of ``L`` taps (default N/8, see
    :func:`fir_residual`) explains: the smaller (in power) of the residual of

    (a) an ``L``-tap FIR model of u -> y (a pure data estimate; it cannot follow a system whose
        impulse response outlasts ``L`` samples, so on short records it overestimates the
        noise), and
    (b) the compared model plus an ``L``-tap FIR fitted to its residual ``e`` (the model carries
        the long memory, the FIR only corrects what it misses).

    The noise ceiling is ``10 log10(output power / floor power)``: the SER a model could reach
    without fitting the noise.  Because (b) includes the model, a model cannot beat its own
    ceiling by more than the degrees-of-freedom correction.  When halving the taps raises the
    floor by more than 1 dB the FIR has not converged and the ceiling is only a lower bound
    (``lower_bound``).  Fewer than :data:`CEILING_MIN_SAMPLES` samples: no estimate (None).
    """
    N, p = y.shape
    if N < CEILING_MIN_SAMPLES:
        return {"residuals": None, "method": None, "lower_bound": False,
                "note": f"not estimable from {N} samples (need >= {CEILING_MIN_SAMPLES})"}
    L = min(800, max(8, N // 8))
    out, methods, targets, lower = [], [], [], False
    for j in range(p):
        best = None
        for name, z in (("FIR", y[:, j]), ("model + FIR correction", e[:, j])):
            v = fir_residual(z, u, L)
            pw = float(np.mean(v**2))
            if best is None or pw < best[0]:
                best = (pw, v, name, z)
        pw, v, name, z = best
        half = fir_residual(best[3], u, max(4, L // 2))
        if float(np.mean(half**2)) > 10 ** 0.1 * pw:
            lower = True
        out.append(v)
        methods.append(name)
        targets.append([y[:, j], e[:, j]] if name == "FIR" else [e[:, j], y[:, j]])
    return {"residuals": out, "method": methods[0] if len(set(methods)) == 1 else methods,
            "taps": L, "lower_bound": lower, "note": None, "targets": targets}


def model_filters(model: Model, dt: float) -> list[tuple[np.ndarray, np.ndarray]]:
    """The model's linear part, ZOH-discretized, as ``(b, a)`` for ``scipy.signal.lfilter``
    (SISO models; none otherwise): a fixed block of the nonlinear noise estimate."""
    if not model.siso:
        return []
    try:
        with warnings.catch_warnings():  # a tiny leading numerator term only: the filter is
            warnings.simplefilter("ignore", signal.BadCoefficients)  # a basis, not a result
            sysd = model.linear_system().sample(dt, method="zoh")
        b, a = (np.atleast_1d(np.squeeze(np.asarray(v, dtype=float)))
                for v in (sysd.num[0][0], sysd.den[0][0]))
    except Exception:  # noqa: BLE001 - a model that cannot be sampled just adds no block
        return []
    if not (np.all(np.isfinite(b)) and np.all(np.isfinite(a))) or a[0] == 0:
        return []
    if a.size > 1 and not np.all(np.abs(np.roots(a)) < 1.0):  # a high-order model's
        return []  # coefficient form rounds to an unstable recursion (inf, then NaN)
    return [(b, a)]


def levels_verdict(lv: dict[str, Any], noise: dict[str, Any], ser: float) -> str:
    """One sentence: what limits a linear model here, noise or nonlinear distortion."""
    if lv["bla_ceiling_db"] is None:
        return "noise and distortion not estimable: " + str(noise.get("note") or "")
    b, n, d = lv["bla_ceiling_db"], lv["noise_ceiling_db"], lv["distortion_over_noise_db"]
    how = f"noise by {noise['method']}: {noise['description']}"
    if noise["method"] == "linear":
        return (f"A linear model can reach {b:.1f} dB; noise and nonlinear distortion are not "
                f"told apart ({how}).")
    if lv["limited_by"] == "nonlinear distortion":
        return (f"Nonlinear distortion, not noise, limits any linear model: it can reach "
                f"{b:.1f} dB (best linear approximation), the noise would allow {n:.1f} dB "
                f"(distortion {d:.1f} dB above the noise; this model {ser:.1f} dB; {how}).")
    if noise["method"] == "nonlinear" and not any(noise.get("kept", [True])):
        return (f"No nonlinear distortion found: a linear model can reach {b:.1f} dB and no "
                f"polynomial correction generalizes beyond it (this model {ser:.1f} dB; {how}); "
                "a nonlinearity that basis cannot follow would count as noise here, so the "
                "noise ceiling is a lower bound.")
    return (f"Noise limits the model: a linear model can reach {b:.1f} dB, the noise allows "
            f"{n:.1f} dB (no significant nonlinear distortion, {d:.1f} dB; this model "
            f"{ser:.1f} dB; {how}).")


def band_table(y: np.ndarray, e: np.ndarray, u: np.ndarray, dt: float,
               bands: list[tuple[float, float]],
               floor: dict[str, Any] | None = None,
               noise: list[np.ndarray] | None = None,
               ) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    """SER and the three levels per band; ``failing`` when the residual is significantly above
    the best-linear floor (a linear correction could still lower it).

    ``floor`` is :func:`noise_floor` (computed when not given); ``noise`` the noise residuals
    (:func:`morbench.diagnosis.distortion.noise_residuals`; None: the floor is the noise).
    Each band gets ``bla_ceiling_db``, ``noise_ceiling_db``, ``nonlinear_distortion_db``,
    ``distortion_over_noise_db`` and ``limited_by`` (:func:`~.distortion.levels`).  Without a
    floor estimate (too few samples) every band has ``noise_ceiling_db`` None and is never
    ``failing``.
    """
    N = y.shape[0]
    if floor is None:
        floor = noise_floor(y, e, u)
    # power ratios are scale free: y and e are normalised separately (and the ratios corrected
    # by 20 log10(se/sy)) so that tiny or huge signals neither underflow nor overflow
    scale = float(np.max(np.abs(y - y.mean(axis=0))))
    if not (math.isfinite(scale) and scale > 0):
        raise MorbenchError("the output y is zero (or constant); nothing to compare")
    se = float(np.max(np.abs(e - e.mean(axis=0))))
    se = se if math.isfinite(se) and se > 0 else scale
    eoff = 20 * math.log10(se / scale)  # dB to add to a ratio (residual / output)
    y, e = y / scale, e / se
    vres = None if floor["residuals"] is None else [v / scale for v in floor["residuals"]]
    nres = None if vres is None or noise is None else [v / scale for v in noise]
    w = 2 * math.pi * np.fft.rfftfreq(N, dt)
    Y = np.abs(np.fft.rfft(y - y.mean(axis=0), axis=0)) ** 2
    E = np.abs(np.fft.rfft(e - e.mean(axis=0), axis=0)) ** 2
    Y, E = Y.sum(axis=1), E.sum(axis=1)
    welch = _Welch(y, e, dt, vres, nres)
    nper0 = welch_nperseg(N)
    first = welch.at(nper0)
    rows = [_band_row(w1, w2, w, Y, E, eoff, floor, welch, nper0, N) for (w1, w2) in bands]
    ww, Pyy_sum, Pee, noise = first
    with np.errstate(over="ignore", under="ignore"):
        spectra = {"w": ww, "residual_psd": Pee * se**2, "noise_psd": noise * scale**2,
                   "output_psd": Pyy_sum * scale**2}
    return rows, spectra


def _db(num: float, den: float) -> float | None:
    if not num > 0:
        return None
    return 10 * (math.log10(num) - math.log10(max(den, 1e-300)))


class _Welch:
    """Welch spectra of the (normalised) output, residual, noise floor and noise residuals
    ``vres``/``nres``, by segment length, each computed once."""

    def __init__(self, y: np.ndarray, e: np.ndarray, dt: float, vres, nres) -> None:
        self.y, self.e, self.dt, self.vres, self.nres = y, e, dt, vres, nres
        self.cache: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = {}
        self.ncache: dict[int, np.ndarray] = {}

    def at(self, nper: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Welch spectra (w, output, residual, noise floor) with segments of ``nper``."""
        y, e, dt, vres, nres = self.y, self.e, self.dt, self.vres, self.nres
        if nper not in self.cache:
            fw, pyy = signal.welch(y, fs=1 / dt, nperseg=nper, axis=0)
            noise_ = np.zeros_like(fw) if vres is not None else np.full_like(fw, np.nan)
            for v in vres or []:
                noise_ += signal.welch(v, fs=1 / dt, nperseg=min(nper, v.size))[1]
            pee = signal.welch(e, fs=1 / dt, nperseg=nper, axis=0)[1].sum(axis=1)
            self.cache[nper] = (2 * math.pi * fw, pyy.sum(axis=1), pee, noise_)
            if nres is not None:
                pnn = np.zeros_like(fw)
                for v in nres:
                    pnn += np.interp(fw, *signal.welch(v, fs=1 / dt,
                                                       nperseg=min(nper, v.size)))
                self.ncache[nper] = pnn
        return self.cache[nper]


def _band_row(w1: float, w2: float, w: np.ndarray, Y: np.ndarray, E: np.ndarray, eoff: float,
              floor: dict[str, Any], welch: _Welch, nper0: int, N: int) -> dict[str, Any]:
    """One row of :func:`band_table`: the band's SER (from the periodograms ``Y``, ``E`` at
    ``w``) and its levels (from the Welch spectra)."""
    sel = (w >= w1) & (w < w2)
    if not sel.any():
        return {"band": [w1, w2], "ser_db": None, **NO_LEVELS,
                "residual_over_floor_db": None, "failing": False}
    ser = _db(float(Y[sel].sum()), float(E[sel].sum()))
    ser = None if ser is None else ser - eoff
    if welch.vres is None:
        return {"band": [w1, w2], "ser_db": ser, **NO_LEVELS,
                "residual_over_floor_db": None, "failing": False,
                "note": f"noise ceiling {floor['note']}"}
    # a band narrower than the Welch resolution gets longer segments (finer bins, fewer
    # averages) until it holds a bin; if even the whole record cannot resolve it, the
    # floor is reported as unresolved rather than borrowed from a neighbouring band
    nper = nper0
    bw, bpy, bpe, bpn = welch.at(nper0)
    selw = (bw >= w1) & (bw < w2)
    while not selw.any() and nper < N:
        nper = min(2 * nper, N)
        bw, bpy, bpe, bpn = welch.at(nper)
        selw = (bw >= w1) & (bw < w2)
    if not selw.any():
        return {"band": [w1, w2], "ser_db": ser, **NO_LEVELS,
                "residual_over_floor_db": None, "failing": False,
                "note": "band narrower than the record's frequency resolution"}
    nseg = max(1, 2 * N // nper - 1)
    pn, pe, py = float(bpn[selw].sum()), float(bpe[selw].sum()), float(bpy[selw].sum())
    nb = int(selw.sum())
    over = _db(pe, pn)  # residual over floor, dB
    over = -300.0 if over is None else over + eoff
    thr = max(2.0, float(stats.f.ppf(0.99, 2 * nb * nseg, 2 * nb * nseg)))
    lv = levels(py, pn, None if welch.nres is None else float(welch.ncache[nper][selw].sum()))
    return {
        "band": [w1, w2],
        "ser_db": ser,
        **lv,
        "residual_over_floor_db": over,
        "failing": bool(over > 10 * math.log10(thr)),
    }


def windows_table(y: np.ndarray, e: np.ndarray, t: np.ndarray, n: int) -> list[dict[str, Any]]:
    if n < 1 or n > y.shape[0] // 8:
        raise MorbenchError(f"--windows must be between 1 and {y.shape[0] // 8}, got {n}")
    out = []
    for idx in np.array_split(np.arange(y.shape[0]), n):
        yy, ee = y[idx], e[idx]
        out.append({"t": [float(t[idx[0]]), float(t[idx[-1]])],
                    "ser_db": safe_ser_db(yy - yy.mean(axis=0), ee)})
    return out


def check_output_varies(data: Data) -> None:
    """Refuse an output that is zero or constant (SER, output power / error power, is undefined)
    or whose variation is beyond 1e+-100 (the fits under/overflow)."""
    for j in range(data.noutputs):
        yj = data.y[:, j]
        if float(np.ptp(yj)) <= 1e-12 * float(np.max(np.abs(yj))):
            name = "the output y" if data.noutputs == 1 else f"output {data.output_names[j]}"
            what = "zero" if not np.any(yj) else "constant"
            raise MorbenchError(
                f"{name} is {what} (no variation over the {data.n} samples); "
                "nothing to compare: give measurements in which the output responds to the input"
            )
        spread = float(np.ptp(yj))
        if not 1e-100 <= spread <= 1e100:
            name = "the output y" if data.noutputs == 1 else f"output {data.output_names[j]}"
            raise MorbenchError(
                f"{name} varies by only {spread:.3g} over the record; rescale it (e.g. to SI "
                "units) so that its variation is between 1e-100 and 1e100"
                if spread < 1 else
                f"{name} varies by {spread:.3g}; rescale it so that its variation is between "
                "1e-100 and 1e100"
            )


def compare(
    data: Data,
    model: Any,
    *,
    bands: str | list[tuple[float, float]] | None = None,
    windows: int = 4,
    plot: str | Path | None = None,
    lags: int = 25,
    intersample: str | None = None,
    noise_method: str = "auto",
    periods: int | None = None,
    x0: str = "lstsq",
) -> CompareResult:
    """Simulate ``model`` with the measured input and say where it fails.

    Parameters
    ----------
    data : Data
        Measured data (:func:`morbench.diagnosis.load_csv` or :func:`from_arrays`).
    model : Model, spec dict, python-control system or ``--model`` string.
    bands : "W1:W2,W3:W4", a list of (w1, w2) in rad/s, or None for octave bands over the excited
        range of the input.
    windows : number of equal time windows for the per-window SER.
    plot : folder to write the figures into (created); nothing is written when None.
    intersample : the input's inter-sample behaviour (as MATLAB iddata's ``InterSample``):
        ``"zoh"`` (held between samples), ``"foh"`` (linear between samples) or ``"auto"``
        (the better of the two on this model, :data:`INTERSAMPLE_RULE`); None (default): the
        data's own (:attr:`Data.intersample`, ``auto`` unless declared).  The summary's
        ``intersample`` block gives the choice and the SER under both holds.
    noise_method : how the noise floor is told from nonlinear distortion
        (:mod:`morbench.diagnosis.distortion`): ``auto`` (period-to-period variance when the
        input repeats, else a cross-validated polynomial NFIR residual), ``periodic``,
        ``nonlinear`` or ``linear`` (the best-linear floor is the noise).
    periods : the number of input periods in the record (checked; refused when the input is
        not that periodic or too short).
    x0 : how the initial state is estimated: ``"lstsq"`` (least squares on the free response)
        or ``"observer"`` (Shen's Appendix C reversed-time Luenberger observer,
        :func:`morbench.identification.initial_state.reversed_time_observer`).

    Returns
    -------
    CompareResult
        ``.summary`` (JSON form) has ``ser_db, fit_percent, bands, windows, whiteness,
        independence, x0``, the three levels ``noise_ceiling_db`` (the noise alone, by
        ``noise_ceiling_method``), ``bla_ceiling_db`` (what any linear model can reach, by
        ``bla_method``; definition in :func:`noise_floor`), ``nonlinear_distortion_db`` (output
        over distortion power), ``distortion_over_noise_db``, ``limited_by`` and
        ``levels_verdict`` (None below :data:`CEILING_MIN_SAMPLES` samples, with the reason in
        ``noise_ceiling_note``; ``noise_ceiling_lower_bound`` when the FIR floor has not
        converged).  Each band carries the same levels.

    Raises
    ------
    MorbenchError
        A ``periods`` claim the input does not bear out; data too short for the asked noise
        method.
    """
    data, model, x0_method, blist = _inputs(data, model, bands, x0)
    u, y, dt = data.u, data.y, data.dt
    with single_threaded_blas():
        hold, sims, hold_block = choose_hold(
            model, u, y, dt, data.intersample if intersample is None else intersample, x0_method,
            declared=data.intersample)
    yhat, x0 = sims[hold]
    e = y - _finite(yhat)
    floor = noise_floor(y, e, u)
    with single_threaded_blas():
        noise = noise_residuals(y, u, floor, noise_method, periods, model_filters(model, dt))
    rows, spectra = band_table(y, e, u, dt, blist, floor, noise["residuals"])
    lv = _levels_of(y, floor, noise)
    summary = _summary(data, model, yhat, e, x0, x0_method, lv, floor, noise, rows, windows,
                       lags, hold_block)
    res = CompareResult(data, model, yhat, e, summary, spectra, hold)
    if plot is not None:
        from .plots import compare_figures

        summary["figures"] = [str(p) for p in compare_figures(res, Path(plot))]
    return res


def _inputs(data: Data | str | Path, model: Any, bands, x0: str):
    """The record and the model checked, the x0 method, the bands (parsed, or as given)."""
    if isinstance(data, str | Path):
        data = load_csv(data)
    model = load_model(model)
    require_stable(model, "compare")
    x0_method = check_x0_method(x0)
    u, dt = data.u, data.dt
    if model.siso and (data.ninputs != 1 or data.noutputs != 1):
        data.siso("a SISO model")
    check_output_varies(data)
    check_signal_scale(data.u, "the input u")  # Levinson's recursion at 1e-301
    if isinstance(bands, str) or bands is None:
        blist = parse_bands(bands, u, dt)
    else:
        blist = [(float(a), float(b)) for a, b in bands]
    return data, model, x0_method, blist


def _finite(yhat: np.ndarray) -> np.ndarray:
    """``yhat``, refused where not finite (an unstable model)."""
    if not np.all(np.isfinite(yhat)):
        raise MorbenchError("the model's simulated output is not finite (unstable model?); "
                            "give a stable model or shorter data")
    return yhat


def _levels_of(y: np.ndarray, floor: dict[str, Any], noise: dict[str, Any]) -> dict[str, Any]:
    """The three levels of the record (:func:`~morbench.diagnosis.distortion.levels`) from the
    best-linear floor's and the noise's residuals (none without a floor estimate)."""
    if floor["residuals"] is None:
        lv = dict(NO_LEVELS)
    else:
        # powers per sample (the floor residual is shorter than y: its first taps are dropped);
        # the output's power about zero, as in the SER (||y|| / ||e||): a ceiling is the SER
        # the true model reaches, so it has the SER's reference (the centred power read the
        # delay + offset record's ceiling 4.1 dB low, under the true model's 44.2 dB)
        py = _norm(y) ** 2 / y.shape[0]
        pb = sum(_norm(v) ** 2 / v.size for v in floor["residuals"])
        pn = None if noise["residuals"] is None else sum(
            _norm(v) ** 2 / v.size for v in noise["residuals"])
        lv = levels(py, pb, pn)
    return lv


def _summary(data: Data, model: Model, yhat: np.ndarray, e: np.ndarray, x0, x0_method: str,
             lv: dict[str, Any], floor: dict[str, Any], noise: dict[str, Any], rows, windows: int,
             lags: int, hold_block: dict[str, Any]) -> dict[str, Any]:
    """:func:`compare`'s JSON summary (its ``Returns``)."""
    u, y, dt = data.u, data.y, data.dt
    yc = y - y.mean(axis=0)
    lv["verdict"] = levels_verdict(lv, noise, safe_ser_db(y, e))
    ceiling = lv["noise_ceiling_db"]
    summary: dict[str, Any] = {
        "model": model.describe(),
        "n_samples": data.n,
        "dt": dt,
        "ser_db": safe_ser_db(y, e),
        "ser_ac_db": safe_ser_db(yc, e - e.mean(axis=0)),
        "fit_percent": float(np.mean([fit_percent(y[:, j], yhat[:, j])
                                      for j in range(y.shape[1])])),
        "noise_ceiling_db": ceiling,
        "noise_ceiling_lower_bound": bool(floor["lower_bound"]) if ceiling is not None else None,
        "noise_ceiling_note": floor["note"],
        "noise_ceiling_method": noise["method"],
        "noise_ceiling_description": noise["description"],
        "noise_ceiling_definition": CEILING_DEFINITION,
        "bla_ceiling_db": lv["bla_ceiling_db"],
        "bla_method": floor["method"],
        "nonlinear_distortion_db": lv["nonlinear_distortion_db"],
        "distortion_over_noise_db": lv["distortion_over_noise_db"],
        "limited_by": lv["limited_by"],
        "levels_verdict": lv["verdict"],
        **({"period": noise["period"], "periods_used": noise["periods_used"]}
           if noise["method"] == "periodic" else {}),
        "excited_range": list(excited_range(u, dt)),
        "bands": rows,
        "failing_bands": [r["band"] for r in rows if r["failing"]],
        "windows": windows_table(y, e, data.t, windows),
        "whiteness": whiteness(e[:, 0], lags),
        "independence": independence(e[:, 0], u[:, 0], lags),
        "x0": [float(v) for v in np.atleast_1d(x0)],
        "x0_method": X0_METHOD if x0_method == "lstsq" else OBSERVER_X0_METHOD,
        "intersample": hold_block,
    }
    if y.shape[1] > 1:
        summary["outputs"] = [
            {"name": data.output_names[j], "ser_db": safe_ser_db(y[:, j], e[:, j]),
             "fit_percent": fit_percent(y[:, j], yhat[:, j])} for j in range(y.shape[1])]
    return summary
