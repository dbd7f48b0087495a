"""compare: where a model fails against measured data.

Overall SER and fit % (MATLAB ``compare``'s NRMSE), SER per frequency band and per time window,
a noise floor per band (the part of the measured output not coherent with the input, from Welch
spectra), ``failing`` bands, residual whiteness (autocorrelation, Ljung-Box) and residual-input
cross-correlation with 99 % bounds (as MATLAB ``resid``).  The initial state is estimated by least
squares on the free response (see :mod:`morbench.diagnosis.simulate`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from scipy import signal, stats
from scipy.optimize import least_squares

from ..bands import parse_band
from ..errors import MorbenchError
from ..score import ser_db
from ._threads import single_threaded_blas
from .data import Data, load_csv
from .model import Model, load_model, require_stable
from .oefit import lsq

__all__ = ["CompareResult", "compare", "excited_range", "octave_bands", "parse_bands"]

Z99 = 2.5758293035489004  # two-sided 99 % normal quantile
X0_METHOD = "least squares on the free response (all initial states free)"


@dataclass
class CompareResult:
    """What :func:`compare` found; ``to_dict()`` is the JSON form."""

    data: Data
    model: Model
    yhat: np.ndarray
    residual: np.ndarray
    summary: dict[str, Any]
    spectra: dict[str, np.ndarray] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        return self.summary

    def __getitem__(self, key: str) -> Any:
        return self.summary[key]


def fit_percent(y: np.ndarray, yhat: np.ndarray) -> float:
    """MATLAB ``compare``'s fit: 100 (1 - ||y - yhat|| / ||y - mean(y)||)."""
    den = float(np.linalg.norm(y - y.mean()))
    if den == 0:
        return -math.inf
    return 100.0 * (1.0 - float(np.linalg.norm(y - yhat)) / den)


def _welch_n(N: int) -> int:
    return int(max(32, 2 ** int(math.floor(math.log2(max(N // 8, 32))))))


def excited_range(u: np.ndarray, dt: float, level_db: float = -20.0) -> tuple[float, float]:
    """Frequencies (rad/s) where the input spectrum is within ``level_db`` of its peak."""
    u = np.asarray(u, dtype=float)
    if u.ndim == 1:
        u = u[:, None]
    nper = _welch_n(u.shape[0])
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


def _estimate_x0(model: Model, u: np.ndarray, y: np.ndarray, dt: float):
    """Forced + free response with x0 by least squares; returns yhat (N x p) and x0."""
    if model.siso and model.effect("cubic_stiffness") is not None:
        y1 = y[:, 0]
        x0g = np.array([y1[0], (y1[1] - y1[0]) / dt])

        def res(x):
            r = y1 - model.simulate_duffing(u[:, 0], dt, (x[0], x[1]))
            return np.where(np.isfinite(r), r, 1e6)

        sol = least_squares(res, x0g, x_scale="jac", max_nfev=60)
        return model.simulate_duffing(u[:, 0], dt, tuple(sol.x))[:, None], sol.x
    yf, Ob = model.simulate(u, dt)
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

    A FIR model with ``taps`` coefficients per input (default N/8, at most 800), fitted by the
    correlation (Wiener-Hopf) equations, is flexible enough to follow any stable linear system
    whose impulse response dies out within the taps; what it cannot explain is measurement noise
    (and nonlinear distortion, which counts as noise here).  The first ``taps`` samples (the
    unknown initial state) are dropped and the rest scaled by N/(N - taps) for the fitted
    coefficients.
    """
    N = y.size
    L = int(taps or min(800, max(8, N // 8)))
    m = u.shape[1]
    nf = 1 << int(math.ceil(math.log2(2 * N)))
    U = np.fft.rfft(u - u.mean(axis=0), nf, axis=0)
    Yf = np.fft.rfft(y - y.mean(), nf)
    yhat = np.zeros(N)
    from scipy.linalg import solve, solve_toeplitz

    if m == 1:
        ruu = np.fft.irfft(np.abs(U[:, 0]) ** 2, nf)[:L]
        ryu = np.fft.irfft(Yf * np.conj(U[:, 0]), nf)[:L]
        h = solve_toeplitz(ruu, ryu)
        yhat = signal.lfilter(h, [1.0], u[:, 0] - u[:, 0].mean())
    else:
        R = np.zeros((m * L, m * L))
        rhs = np.zeros(m * L)
        for i in range(m):
            rhs[i * L:(i + 1) * L] = np.fft.irfft(Yf * np.conj(U[:, i]), nf)[:L]
            for j in range(m):
                c = np.fft.irfft(U[:, j] * np.conj(U[:, i]), nf)
                idx = np.arange(L)[:, None] - np.arange(L)[None, :]
                R[i * L:(i + 1) * L, j * L:(j + 1) * L] = c[idx % nf]
        h = solve(R, rhs, assume_a="sym")
        for i in range(m):
            yhat += signal.lfilter(h[i * L:(i + 1) * L], [1.0], u[:, i] - u[:, i].mean())
    r = (y - y.mean()) - yhat
    r = r[L:] if N - L >= 64 else r
    return r * math.sqrt(N / max(1, N - m * L))


def band_table(y: np.ndarray, e: np.ndarray, u: np.ndarray, dt: float,
               bands: list[tuple[float, float]]) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    """SER and noise floor per band; ``failing`` when the residual is significantly above it."""
    N = y.shape[0]
    w = 2 * math.pi * np.fft.rfftfreq(N, dt)
    Y = np.abs(np.fft.rfft(y - y.mean(axis=0), axis=0)) ** 2
    E = np.abs(np.fft.rfft(e - e.mean(axis=0), axis=0)) ** 2
    Y, E = Y.sum(axis=1), E.sum(axis=1)
    cache: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = {}

    def spectra_at(nper: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Welch spectra (w, output, residual, noise floor) with segments of ``nper``."""
        if nper not in cache:
            fw, pyy = signal.welch(y, fs=1 / dt, nperseg=nper, axis=0)
            noise_ = np.zeros_like(fw)
            for j in range(y.shape[1]):
                v = fir_residual(y[:, j], u)
                noise_ += signal.welch(v, fs=1 / dt, nperseg=min(nper, v.size))[1]
            pee = signal.welch(e, fs=1 / dt, nperseg=nper, axis=0)[1].sum(axis=1)
            cache[nper] = (2 * math.pi * fw, pyy.sum(axis=1), pee, noise_)
        return cache[nper]

    nper0 = _welch_n(N)
    ww, Pyy_sum, Pee, noise = spectra_at(nper0)
    rows = []
    for (w1, w2) in bands:
        sel = (w >= w1) & (w < w2)
        if not sel.any():
            rows.append({"band": [w1, w2], "ser_db": None, "noise_ceiling_db": None,
                         "residual_over_floor_db": None, "failing": False})
            continue
        ser = 10 * math.log10(Y[sel].sum() / max(E[sel].sum(), 1e-300))
        # a band narrower than the Welch resolution gets longer segments (finer bins, fewer
        # averages) until it holds a bin; if even the whole record cannot resolve it, the
        # floor is reported as unresolved rather than borrowed from a neighbouring band
        nper = nper0
        bw, bpy, bpe, bpn = ww, Pyy_sum, Pee, noise
        selw = (bw >= w1) & (bw < w2)
        while not selw.any() and nper < N:
            nper = min(2 * nper, N)
            bw, bpy, bpe, bpn = spectra_at(nper)
            selw = (bw >= w1) & (bw < w2)
        if not selw.any():
            rows.append({"band": [w1, w2], "ser_db": ser, "noise_ceiling_db": None,
                         "residual_over_floor_db": None, "failing": False,
                         "note": "band narrower than the record's frequency resolution"})
            continue
        nseg = max(1, 2 * N // nper - 1)
        pn, pe, py = float(bpn[selw].sum()), float(bpe[selw].sum()), float(bpy[selw].sum())
        nb = int(selw.sum())
        ratio = pe / max(pn, 1e-300)
        thr = max(2.0, float(stats.f.ppf(0.99, 2 * nb * nseg, 2 * nb * nseg)))
        rows.append({
            "band": [w1, w2],
            "ser_db": ser,
            "noise_ceiling_db": 10 * math.log10(py / max(pn, 1e-300)),
            "residual_over_floor_db": 10 * math.log10(max(ratio, 1e-300)),
            "failing": bool(ratio > thr),
        })
    spectra = {"w": ww, "residual_psd": Pee, "noise_psd": noise, "output_psd": Pyy_sum}
    return rows, spectra


def windows_table(y: np.ndarray, e: np.ndarray, t: np.ndarray, n: int) -> list[dict[str, Any]]:
    if n < 1 or n > y.shape[0] // 8:
        raise MorbenchError(f"--windows must be between 1 and {y.shape[0] // 8}, got {n}")
    out = []
    for idx in np.array_split(np.arange(y.shape[0]), n):
        yy, ee = y[idx], e[idx]
        out.append({"t": [float(t[idx[0]]), float(t[idx[-1]])],
                    "ser_db": ser_db(yy - yy.mean(axis=0), ee)})
    return out


def compare(
    data: Data,
    model: Any,
    *,
    bands: str | list[tuple[float, float]] | None = None,
    windows: int = 4,
    plot: str | Path | None = None,
    lags: int = 25,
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

    Returns
    -------
    CompareResult
        ``.summary`` (JSON form) has ``ser_db, fit_percent, bands, windows, whiteness,
        independence, x0``.
    """
    if isinstance(data, str | Path):
        data = load_csv(data)
    model = load_model(model)
    require_stable(model, "compare")
    u, y, dt = data.u, data.y, data.dt
    if model.siso and (data.ninputs != 1 or data.noutputs != 1):
        data.siso("a SISO model")
    if isinstance(bands, str) or bands is None:
        blist = parse_bands(bands, u, dt)
    else:
        blist = [(float(a), float(b)) for a, b in bands]
    with single_threaded_blas():
        yhat, x0 = _estimate_x0(model, u, y, dt)
    e = y - yhat
    if not np.all(np.isfinite(yhat)):
        raise MorbenchError("the model's simulated output is not finite (unstable model?); "
                            "give a stable model or shorter data")
    rows, spectra = band_table(y, e, u, dt, blist)
    yc = y - y.mean(axis=0)
    noise_total = float(np.sum(spectra["noise_psd"]))
    summary: dict[str, Any] = {
        "model": model.describe(),
        "n_samples": data.n,
        "dt": dt,
        "ser_db": ser_db(y, e),
        "ser_ac_db": ser_db(yc, e - e.mean(axis=0)),
        "fit_percent": float(np.mean([fit_percent(y[:, j], yhat[:, j])
                                      for j in range(y.shape[1])])),
        "noise_ceiling_db": 10 * math.log10(float(np.sum(spectra["output_psd"]))
                                            / max(noise_total, 1e-300)),
        "excited_range": list(excited_range(u, dt)),
        "bands": rows,
        "failing_bands": [r["band"] for r in rows if r["failing"]],
        "windows": windows_table(y, e, data.t, windows),
        "whiteness": whiteness(e[:, 0], lags),
        "independence": independence(e[:, 0], u[:, 0], lags),
        "x0": [float(v) for v in np.atleast_1d(x0)],
        "x0_method": X0_METHOD,
    }
    if y.shape[1] > 1:
        summary["outputs"] = [
            {"name": data.output_names[j], "ser_db": ser_db(y[:, j], e[:, j]),
             "fit_percent": fit_percent(y[:, j], yhat[:, j])} for j in range(y.shape[1])]
    res = CompareResult(data, model, yhat, e, summary, spectra)
    if plot is not None:
        from .plots import compare_figures

        summary["figures"] = [str(p) for p in compare_figures(res, Path(plot))]
    return res
