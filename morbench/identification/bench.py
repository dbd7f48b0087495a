"""Identification-benchmark rows for Denery's and Passeri's identifiers beside AWLS.

One experiment, every identifier on the same records: the C-8 short period (eq. 6.3), a white
Gaussian elevator input held over each sample (so that every method's model of the samples is
exact: the ZOH transition matrix, Passeri's discrete model, the MFT regression), 20 s at 0.05 s,
white output noise of standard deviation ``sigma`` (seeded).  Per identifier and parameter: bias,
MSE, the Cramer-Rao bound for white Gaussian output noise with the input known
(``sigma^2 (J^T J)^-1``, J the sensitivity of the exact sampled response to theta at the truth,
by central differences), MSE/CRLB, failures; run times go to a separate file (they vary from run
to run; the timed comparison is in ``benchmarks/test_bench_denery.py``).

It is a stand-in for the identification harness's grid (``morbench.identification.runner``),
which can replace ``run_experiment`` and keep the rows.
"""

from __future__ import annotations

import time
import warnings

import numpy as np
import pandas as pd
import scipy.signal as sig

from morbench.core.errors import MorbenchError, MorbenchWarning
from morbench.core.threads import single_threaded_blas

__all__ = ["C8_THETA", "crlb", "record", "run_experiment"]

C8_THETA = np.array([2.558, 2.276, -1.82, -1.913])  # a0, a1, b0, b1 of eq. 6.3
NAMES = ["a0", "a1", "b0", "b1"]


def _response(theta: np.ndarray, u: np.ndarray, dt: float) -> np.ndarray:
    a0, a1, b0, b1 = theta  # observer form: no transfer-function normalization warnings
    A = np.array([[-a1, 1.0], [-a0, 0.0]])
    d = sig.cont2discrete((A, np.array([[b1], [b0]]), np.array([[1.0, 0.0]]), np.zeros((1, 1))),
                          dt, "zoh")
    return sig.dlsim((*d[:4], dt), u)[1].ravel()


def record(seed: int, sigma: float, *, T: float = 20.0, dt: float = 0.05):
    """(t, u, y_noisy, y_true) of one run."""
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, T + dt / 2, dt)
    u = rng.standard_normal(t.size) * 0.1
    y0 = _response(C8_THETA, u, dt)
    return t, u, y0 + sigma * rng.standard_normal(t.size), y0


def crlb(u: np.ndarray, dt: float, sigma: float) -> np.ndarray:
    """Diagonal of sigma^2 (J^T J)^-1 at the truth."""
    J = np.empty((u.size, 4))
    for j in range(4):
        h = 1e-6 * max(1.0, abs(C8_THETA[j]))
        e = np.zeros(4)
        e[j] = h
        J[:, j] = (_response(C8_THETA + e, u, dt) - _response(C8_THETA - e, u, dt)) / (2 * h)
    return sigma ** 2 * np.diag(np.linalg.inv(J.T @ J))


def _identify(name: str, t, u, y, sigma):
    from morbench.identification.registry import get_identifier

    if name == "awls":
        from morbench.identification.fit import fit
        from morbench.identification.registry import tf_params

        return tf_params(fit(t, u, y, 2, "awls"))
    opts: dict = {"intersample": "zoh"}
    if name == "passeri":
        opts["output_noise_var"] = sigma ** 2
    res = get_identifier(name).identify(t, u, y, 2, **opts)
    if res.failure:  # a diverged fit is a failed run (its digits are the iteration's noise)
        raise MorbenchError(res.failure)
    return res.params


def run_experiment(runs: int = 30, sigma: float = 0.005, seed0: int = 1500, *,
                   dt: float = 0.05, T: float = 20.0,
                   identifiers=("equation-error", "output-error", "combined", "passeri", "awls")
                   ) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(rows, timings): per identifier and parameter bias, MSE, CRLB, MSE/CRLB, failures."""
    rows, times = [], []
    with single_threaded_blas(), warnings.catch_warnings():
        warnings.simplefilter("ignore", MorbenchWarning)
        recs = [record(seed0 + i, sigma, T=T, dt=dt) for i in range(runs)]
        bound = np.mean([crlb(r[1], dt, sigma) for r in recs[:10]], axis=0)
        for name in identifiers:
            est, fails, dts = [], 0, []
            for t, u, y, _ in recs:
                t0 = time.perf_counter()
                try:
                    th = np.asarray(_identify(name, t, u, y, sigma), dtype=float)[:4]
                    ok = th.size == 4 and np.all(np.isfinite(th))
                except Exception:  # a failing method is a failed row, not a stopped grid
                    ok = False
                dts.append(time.perf_counter() - t0)
                if ok:
                    est.append(th)
                else:
                    fails += 1
            e = np.array(est)
            for j, pn in enumerate(NAMES):
                mse = float(np.mean((e[:, j] - C8_THETA[j]) ** 2)) if len(e) else np.nan
                rows.append({"dt": dt, "identifier": name, "param": pn, "truth": C8_THETA[j],
                             "bias": float(e[:, j].mean() - C8_THETA[j]) if len(e) else np.nan,
                             "mse": mse, "crlb": float(bound[j]),
                             "mse/crlb": mse / float(bound[j]), "failed": fails, "runs": runs})
            times.append({"dt": dt, "identifier": name, "median_time_s": float(np.median(dts))})
    return pd.DataFrame(rows), pd.DataFrame(times)
