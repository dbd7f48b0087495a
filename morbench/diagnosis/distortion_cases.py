"""Seeded test systems for the noise / distortion levels, simulated without morbench's
simulator, and the Monte Carlo table ``morbench results`` writes (``diagnosis_distortion.md``).

* a Duffing oscillator ``y'' + 2 zeta w y' + w^2 y + k3 y^3 = w^2 u`` integrated by
  ``scipy.integrate.solve_ivp`` (input linear between samples), under band-limited Gaussian
  input;
* a third-order linear plant by ``scipy.signal.lsim`` (FOH);
* a random-phase multisine, several periods in steady state, through a ZOH-discretized plant
  (``scipy.signal.dlsim``), optionally followed by a static cubic.

White Gaussian noise of a known power is added, so the true noise ceiling (SNR) is known.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
from scipy import signal
from scipy.integrate import solve_ivp

__all__ = ["DT", "LINEAR", "duffing_data", "gaussian_input", "linear_data", "periodic_data",
           "write_distortion"]

DT = 0.05
W, ZETA = 2.0, 0.3
LINEAR = {"num": [W * W], "den": [1.0, 2 * ZETA * W, W * W]}  # the Duffing's linear part
PLANT3 = ([2.0, 3.0], [1.0, 2.0, 3.0, 1.5])


def gaussian_input(n: int, rng: np.random.Generator) -> np.ndarray:
    """Band-limited Gaussian noise (4th-order Butterworth at 0.2 Nyquist), unit variance."""
    b, a = signal.butter(4, 0.2)
    u = signal.lfilter(b, a, rng.standard_normal(n + 200))[200:]
    return u / u.std()


def _noisy(y0: np.ndarray, snr_db: float, rng: np.random.Generator) -> np.ndarray:
    return y0 + 10 ** (-snr_db / 20) * y0.std() * rng.standard_normal(y0.size)


def duffing_data(k3: float, n: int = 3000, snr_db: float = 40.0, seed: int = 1
                 ) -> tuple[np.ndarray, np.ndarray]:
    """(u, y) of the Duffing oscillator by ``solve_ivp`` (rtol 1e-8), ``snr_db`` output SNR."""
    rng = np.random.default_rng(seed)
    u = gaussian_input(n, rng)
    t = np.arange(n) * DT

    def rhs(tt: float, x: np.ndarray) -> list[float]:
        return [x[1], W * W * np.interp(tt, t, u) - 2 * ZETA * W * x[1] - W * W * x[0]
                - k3 * x[0] ** 3]

    sol = solve_ivp(rhs, (0.0, t[-1]), [0.0, 0.0], t_eval=t, rtol=1e-8, atol=1e-10)
    return u, _noisy(sol.y[0], snr_db, rng)


def linear_data(n: int = 4000, snr_db: float = 30.0, seed: int = 3
                ) -> tuple[np.ndarray, np.ndarray]:
    """(u, y) of the third-order plant :data:`PLANT3` by ``scipy.signal.lsim`` (FOH)."""
    rng = np.random.default_rng(seed)
    u = gaussian_input(n, rng)
    y0 = signal.lsim(PLANT3, u, np.arange(n) * DT)[1]
    return u, _noisy(y0, snr_db, rng)


def periodic_data(nonlinear: float = 0.0, sigma_rel: float = 0.01, periods: int = 6,
                  n_period: int = 512, seed: int = 7) -> tuple[np.ndarray, np.ndarray, float]:
    """(u, y, true SNR dB): a random-phase multisine (DFT lines 1..59, flat), ``periods``
    periods in steady state (two warm-up periods simulated and dropped) through the ZOH
    discretization of :data:`LINEAR`, then ``x + nonlinear x^3``."""
    rng = np.random.default_rng(seed)
    k = np.arange(1, 60)
    tt = np.arange(n_period)
    one = np.sum(np.cos(2 * np.pi * np.outer(tt, k) / n_period
                        + rng.uniform(0, 2 * np.pi, k.size)), axis=1)
    u = np.tile(one / one.std(), periods + 2)
    A, B, C, D, _ = signal.cont2discrete(signal.tf2ss(LINEAR["num"], LINEAR["den"]), DT,
                                         method="zoh")
    x = signal.dlsim((A, B, C, D, DT), u)[1][:, 0]
    y0 = x + nonlinear * x**3
    u, y0 = u[2 * n_period:], y0[2 * n_period:]
    sigma = sigma_rel * y0.std()
    return u, y0 + sigma * rng.standard_normal(y0.size), 10 * math.log10(np.var(y0) / sigma**2)


def _linear_fit_ser(u: np.ndarray, y: np.ndarray, hold: str) -> float:
    """SER (dB, mean removed) of an output-error fit of the Duffing's linear structure."""
    from .model import load_model
    from .oefit import fit

    r = fit(u, y, DT, load_model(LINEAR), hold=hold)
    return 10 * math.log10(float(np.sum((y - y.mean()) ** 2)) / r.rss)


def _row(name: str, truth: float, runs: list[dict[str, Any]]) -> str:
    def ms(key: str) -> str:
        v = np.array([r[key] for r in runs], dtype=float)
        return f"{v.mean():.2f} +/- {v.std(ddof=1):.2f}" if v.size > 1 else f"{v[0]:.2f}"

    err = np.array([r["noise"] - truth for r in runs])
    lim = sum(r["limited_by"] == "nonlinear distortion" for r in runs)
    fit = ms("fit") if "fit" in runs[0] else "—"
    return (f"| {name} | {len(runs)} | {truth:.2f} | {ms('noise')} | {np.max(np.abs(err)):.2f} "
            f"| {ms('bla')} | {fit} | {ms('over')} | {lim}/{len(runs)} | {runs[0]['method']} |")


def write_distortion(path: str | Path, runs: int = 6) -> Path:
    """Monte Carlo of the three levels on the systems above (``runs`` seeds each); the table
    (markdown) is written to ``path``."""
    from .compare import compare
    from .data import from_arrays

    def levels(u: np.ndarray, y: np.ndarray, model: dict, hold: str, **kw: Any) -> dict:
        s = compare(from_arrays(u, y, dt=DT, intersample=hold), model, **kw).summary
        return {"noise": s["noise_ceiling_db"], "bla": s["bla_ceiling_db"],
                "over": s["distortion_over_noise_db"], "limited_by": s["limited_by"],
                "method": s["noise_ceiling_method"]}

    rows = []
    for k3 in (0.0, 0.3, 1.0):
        rr = []
        for seed in range(runs):
            u, y = duffing_data(k3, seed=100 + seed)
            r = levels(u, y, LINEAR, "foh")
            r["fit"] = _linear_fit_ser(u, y, "foh")
            rr.append(r)
        what = "linear" if k3 == 0 else "solve_ivp"
        rows.append(_row(f"Duffing k3 = {k3:g} ({what}), 40 dB", 40.0, rr))
    rr = []
    for seed in range(runs):
        u, y = linear_data(seed=200 + seed)
        rr.append(levels(u, y, {"num": PLANT3[0], "den": PLANT3[1]}, "foh"))
    rows.append(_row("3rd-order linear (lsim), 30 dB", 30.0, rr))
    for c in (0.0, 0.1):
        rr = []
        for seed in range(runs):  # sigma = 1 % of the noise-free output: 40 dB in every run
            u, y, snr = periodic_data(nonlinear=c, seed=300 + seed)
            rr.append(levels(u, y, LINEAR, "zoh"))
        rows.append(_row(f"multisine, 6 periods, + {c:g} x^3", snr, rr))
    from .distortion import realizations_levels

    for c in (0.0, 0.1):
        rr = []
        for seed in range(runs):
            recs = [periodic_data(nonlinear=c, periods=4, seed=500 + 10 * seed + m)[:2]
                    for m in range(6)]
            r = realizations_levels(recs, 4)
            rr.append({"noise": r["noise_ceiling_db"], "bla": r["bla_ceiling_db"],
                       "over": r["distortion_over_noise_db"], "limited_by": r["limited_by"],
                       "method": r["method"]})
        rows.append(_row(f"multisine, 6 realizations x 4 periods, + {c:g} x^3", 40.0, rr))
    lines = [
        "# Noise, best-linear ceiling and nonlinear distortion (compare)",
        "",
        "<!-- generated by `morbench results` (morbench.diagnosis.distortion_cases); "
        "do not edit -->",
        "",
        f"{runs} seeded runs per row; mean +/- standard deviation over the runs. Data made "
        "without morbench's simulator (solve_ivp, lsim, dlsim); white noise of known power, so "
        "the true noise ceiling is known. `linear fit` is an output-error fit of the Duffing's "
        "linear structure (what a linear model reaches); the BLA ceiling should match it. "
        "`distortion` is the BLA floor over the noise (0 dB: none). Method: "
        "`morbench.diagnosis.distortion`; docs/diagnosis.md.",
        "",
        "| system | runs | true noise ceiling dB | noise ceiling dB | max abs error dB | "
        "BLA ceiling dB | linear fit dB | distortion over noise dB | limited by distortion | "
        "noise method |",
        "|---|---|---|---|---|---|---|---|---|---|",
        *rows, ""]
    p = Path(path)
    p.write_text("\n".join(lines), encoding="utf-8")
    return p
