"""Monte Carlo study of Shen (1993) §2.4.1, Tables 2.3-2.5, with a Cramer-Rao bound.

Experiment (thesis lines 1200-1216): ``y'' + 3 y' + 8 y = 5 u``, zero initial
state, ``u(t) = sin(t^2 / 5)``, ``t in [0, 10]`` s sampled at 25.6 Hz,
additive white Gaussian output noise ``n = k * randn`` with
``NSR = ||n||_2 / ||y||_2 * 100 %`` (eq. 2.124), ``Fb = 0.4`` Hz so
``wB = 2 pi 0.4``, ``w0 = 2 pi / 10`` and ``M = floor(wB / w0) = 4``.

Choices made here (see the report / docstrings):

* 257 samples ``t = 0, h, ..., 10`` (the thesis says ``RANDN(256, 1)``; its
  ``||y||_2 = 6.472`` lies between our 256-sample 6.466 and 257-sample 6.476
  values).  The modulating window is the whole record, ``T = 10`` s.
* The thesis prints ``TF2SS(5, [1, 3, 5])`` (line 1206); the text, tables and
  ``||y||_2`` (6.472; ``[1, 3, 5]`` would give 8.16) all fit ``[1, 3, 8]``.
* The noise scale is fixed per level, ``k = NSR ||y||_2 / sqrt(N)``, so
  ``E ||n||^2 = (NSR ||y||)^2``; the noise-free ``y`` is integrated exactly
  (DOP853, rtol 1e-12) together with its parameter sensitivities.
* CRLB: output-error ML with known zero initial state and white Gaussian
  noise of the level's variance: ``F = S^T S / sigma^2``, ``S`` the
  sensitivities ``dy/dtheta`` at the samples.

Parameters are reported as ``a1`` (=3), ``a0`` (=8), ``b0`` (=5).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd
from scipy.integrate import solve_ivp

from morbench.core.errors import MorbenchError
from morbench.core.mft.estimate import mft_estimate

__all__ = [
    "TRUE_THETA",
    "PARAM_NAMES",
    "NSR_LEVELS",
    "THESIS_TABLES",
    "Experiment",
    "make_experiment",
    "crlb",
    "run_study",
]

PARAM_NAMES = ("a1", "a0", "b0")
TRUE_THETA = np.array([3.0, 8.0, 5.0])
NSR_LEVELS = (12.7, 25.7, 51.5, 76.3, 102.9)

# Printed values, Tables 2.2-2.5 (fixed X0 = 0, Fb = 0.4 Hz, 200 runs), keyed
# method -> NSR -> {"mean"|"var": {param: value}}.  The thesis columns are in
# the order 8, 3, 5 = (a0, a1, b0).  OCR doubts: none of the digits look
# garbled in these four tables (each row has 3-4 significant digits and the
# ||e||_2 column 0.822/1.664/3.330/4.938/6.660 matches NSR * 6.472 to 3
# digits); the WLS/AWLS variances at 102.9 % being *smaller* than at 76.3 %
# is what is printed, not an OCR artefact as far as the text shows.
_T = {
    "pem": {  # Table 2.2 (for reference only)
        12.7: ((8.509, 3.151, 5.320), (0.0171, 0.0069, 0.0153)),
        25.7: ((8.504, 3.155, 5.309), (0.0775, 0.0294, 0.0625)),
        51.5: ((8.509, 3.146, 5.328), (0.2695, 0.1119, 0.2435)),
        76.3: ((8.609, 3.201, 5.417), (0.6306, 0.2530, 0.5162)),
        102.9: ((8.599, 3.181, 5.412), (1.3089, 0.5470, 1.1467)),
    },
    "ls": {  # Table 2.3
        12.7: ((7.991, 2.988, 4.983), (0.0294, 0.0126, 0.0290)),
        25.7: ((7.961, 2.960, 4.947), (0.1350, 0.0557, 0.1283)),
        51.5: ((7.886, 2.872, 4.856), (0.5144, 0.1907, 0.4499)),
        76.3: ((7.648, 2.698, 4.614), (0.8119, 0.3434, 0.7714)),
        102.9: ((7.077, 2.347, 4.111), (1.1768, 0.4449, 1.2680)),
    },
    "wls": {  # Table 2.4
        12.7: ((7.995, 2.989, 4.985), (0.0135, 0.0049, 0.0103)),
        25.7: ((7.977, 2.967, 4.955), (0.0580, 0.0228, 0.0443)),
        51.5: ((7.859, 2.850, 4.808), (0.2129, 0.0877, 0.1649)),
        76.3: ((7.696, 2.665, 4.582), (0.4740, 0.1731, 0.3920)),
        102.9: ((7.306, 2.405, 4.253), (0.4677, 0.1779, 0.3879)),
    },
    "awls": {  # Table 2.5
        12.7: ((7.994, 2.990, 4.986), (0.0125, 0.0045, 0.0098)),
        25.7: ((7.974, 2.972, 4.959), (0.0542, 0.0212, 0.0428)),
        51.5: ((7.863, 2.870, 4.833), (0.2052, 0.0865, 0.1620)),
        76.3: ((7.703, 2.718, 4.630), (0.4291, 0.1678, 0.3523)),
        102.9: ((7.338, 2.477, 4.315), (0.4079, 0.1610, 0.3552)),
    },
}
THESIS_TABLES: dict[str, dict[float, dict[str, dict[str, float]]]] = {
    meth: {
        nsr: {
            "mean": {"a0": mv[0][0], "a1": mv[0][1], "b0": mv[0][2]},
            "var": {"a0": mv[1][0], "a1": mv[1][1], "b0": mv[1][2]},
        }
        for nsr, mv in levels.items()
    }
    for meth, levels in _T.items()
}


@dataclass(frozen=True)
class Experiment:
    """Noise-free data of the §2.4 experiment and the output sensitivities."""

    t: np.ndarray
    u: np.ndarray
    y: np.ndarray
    sens: np.ndarray  # (N, 3): dy/d(a1, a0, b0)

    @property
    def y_norm(self) -> float:
        """``||y||_2`` of the noise-free output (thesis: 6.472)."""
        return float(np.linalg.norm(self.y))

    def sigma(self, nsr: float) -> float:
        """Per-sample noise std for an NSR in percent (eq. 2.124, in expectation)."""
        return nsr / 100.0 * self.y_norm / np.sqrt(self.t.size)


def _input(t: np.ndarray | float) -> np.ndarray | float:
    return np.sin(np.asarray(t) ** 2 / 5.0)


def make_experiment(
    n_samples: int = 257, fs: float = 25.6, theta: np.ndarray = TRUE_THETA
) -> Experiment:
    """Simulate ``y'' + a1 y' + a0 y = b0 u`` from rest, with sensitivity ODEs.

    The sensitivities ``s = dy/dtheta`` obey ``s'' + a1 s' + a0 s = (-y', -y, u)``.
    """
    a1, a0, b0 = (float(v) for v in theta)
    t = np.arange(n_samples) / fs

    def rhs(tt: float, z: np.ndarray) -> list[float]:
        uu = float(np.sin(tt * tt / 5.0))
        y, yd, s1, s1d, s2, s2d, s3, s3d = z
        return [
            yd,
            -a1 * yd - a0 * y + b0 * uu,
            s1d,
            -a1 * s1d - a0 * s1 - yd,
            s2d,
            -a1 * s2d - a0 * s2 - y,
            s3d,
            -a1 * s3d - a0 * s3 + uu,
        ]

    sol = solve_ivp(
        rhs, (0.0, t[-1]), np.zeros(8), t_eval=t, method="DOP853", rtol=1e-12, atol=1e-14
    )
    if not sol.success:  # pragma: no cover
        raise MorbenchError(f"simulation failed ({sol.message}); check the parameters.")
    return Experiment(t=t, u=np.asarray(_input(t)), y=sol.y[0], sens=sol.y[[2, 4, 6]].T)


def crlb(exp: Experiment, sigma: float) -> np.ndarray:
    """Cramer-Rao bound ``(S^T S / sigma^2)^{-1}`` (3x3) for output-error ML."""
    F = exp.sens.T @ exp.sens / sigma**2
    return np.linalg.inv(F)


def _level_estimates(task: tuple) -> tuple[dict[str, np.ndarray], int | None, float | None]:
    """All runs of one NSR level (a task for :func:`morbench.core.executors.map_ordered`)."""
    from morbench.core.threads import single_threaded_blas

    with single_threaded_blas():  # executor-independent results (see harness.run_task)
        return _level_estimates_st(task)


def _level_estimates_st(task: tuple) -> tuple[dict[str, np.ndarray], int | None, float | None]:
    level, ss, n_runs, methods, wb, mod_order, exact_weights, quadrature, n_samples = task
    exp = make_experiment(n_samples=n_samples)
    rng = np.random.default_rng(ss)
    sig = exp.sigma(level)
    est = {m: np.full((n_runs, 3), np.nan) for m in methods}
    M_used = w0_used = None
    for r in range(n_runs):
        y = exp.y + sig * rng.standard_normal(exp.t.size)
        for m in methods:
            try:
                res = mft_estimate(exp.t, exp.u, y, 2, method=m, num_degree=0, wb=wb,
                                   mod_order=mod_order, exact_weights=exact_weights,
                                   quadrature=quadrature)
            except MorbenchError:
                continue
            est[m][r] = res.theta
            M_used, w0_used = res.M, res.w0
    return est, M_used, w0_used


def _check_study(n_runs: Any, methods: tuple[str, ...], nsr: tuple[float, ...]) -> None:
    """Refuse a study that cannot run: fewer than 2 runs, unknown methods, bad NSR levels."""
    if isinstance(n_runs, bool) or not isinstance(n_runs, (int, np.integer)) or n_runs < 2:
        raise MorbenchError(f"n_runs must be an integer >= 2, got {n_runs!r}.")
    bad = [m for m in methods if m not in ("ls", "wls", "awls")]
    if bad or not methods:
        raise MorbenchError(
            f"unknown or missing methods {bad}; use a subset of ('ls', 'wls', 'awls')."
        )
    if not nsr or any(not np.isfinite(v) or v <= 0 for v in nsr):
        raise MorbenchError("nsr levels must be positive percentages, e.g. (12.7, 25.7).")


def _method_rows(
    m: str, level: float, est: np.ndarray, C: np.ndarray, n_runs: int
) -> list[dict[str, Any]]:
    """One row per parameter of method ``m`` at NSR ``level``: the sample statistics of the
    successful estimates ``est`` (failed runs are NaN rows), against the CRLB diagonal ``C``
    and the thesis' printed tables."""
    rows = []
    v = est[~np.isnan(est[:, 0])]
    R = v.shape[0]
    mean = v.mean(0)
    var = v.var(0, ddof=1)
    m4 = ((v - mean) ** 4).mean(0)
    var_se = np.sqrt(np.maximum(m4 - var**2 * (R - 3) / (R - 1), 0.0) / R)
    mse = ((v - TRUE_THETA) ** 2).mean(0)
    for j, name in enumerate(PARAM_NAMES):
        th = THESIS_TABLES.get(m, {}).get(level)
        tm = th["mean"][name] if th else np.nan
        tv = th["var"][name] if th else np.nan
        rows.append(
            dict(
                method=m,
                nsr=level,
                param=name,
                true=TRUE_THETA[j],
                mean=mean[j],
                mean_se=np.sqrt(var[j] / R),
                var=var[j],
                var_se=var_se[j],
                bias=mean[j] - TRUE_THETA[j],
                mse=mse[j],
                crlb=C[j],
                mse_over_crlb=mse[j] / C[j],
                thesis_mean=tm,
                thesis_var=tv,
                var_ratio=var[j] / tv if th else np.nan,
                n_runs=R,
                n_failed=n_runs - R,
            )
        )
    return rows


def run_study(
    n_runs: int = 200,
    seed: int = 0,
    methods: tuple[str, ...] = ("ls", "wls", "awls"),
    nsr: tuple[float, ...] = NSR_LEVELS,
    *,
    fb: float = 0.4,
    mod_order: int | None = None,
    exact_weights: bool = False,
    quadrature: str = "gregory",
    n_samples: int = 257,
    workers: int | None = 1,
    dask: str | None = None,
    quiet: bool = True,
) -> pd.DataFrame:
    """Run the §2.4.1 Monte Carlo study.

    ``workers``/``dask`` spread the NSR levels over processes or a Dask cluster
    (:func:`morbench.core.executors.map_ordered`); the result is the same either way.

    Every noisy record is passed to all methods (as in the thesis).  Noise is
    drawn from ``numpy.random.default_rng(SeedSequence(seed).spawn(...))``,
    one independent stream per NSR level.

    Returns
    -------
    pandas.DataFrame
        One row per (method, nsr, param) with columns ``true``, ``mean``,
        ``mean_se``, ``var`` (ddof=1), ``var_se``, ``bias``, ``mse``,
        ``crlb``, ``mse_over_crlb``, ``thesis_mean``, ``thesis_var``,
        ``var_ratio`` (ours / printed), ``n_runs``, ``n_failed``; the
        attribute ``df.attrs`` holds ``y_norm``, ``M``, ``w0`` and the run time.
    """
    _check_study(n_runs, methods, nsr)
    t0 = time.perf_counter()
    exp = make_experiment(n_samples=n_samples)
    wb = 2.0 * np.pi * fb
    streams = np.random.SeedSequence(seed).spawn(len(nsr))
    tasks = [
        (level, ss, n_runs, tuple(methods), wb, mod_order, exact_weights, quadrature, n_samples)
        for level, ss in zip(nsr, streams, strict=True)
    ]
    from morbench.core.executors import map_ordered

    done = map_ordered(_level_estimates, tasks, workers=workers, dask=dask, quiet=quiet,
                       desc="Monte Carlo")
    rows = []
    M_used = w0_used = None
    for level, (est, m_used, w_used) in zip(nsr, done, strict=True):
        sig = exp.sigma(level)
        M_used = m_used if m_used is not None else M_used
        w0_used = w_used if w_used is not None else w0_used
        C = np.diag(crlb(exp, sig))
        for m in methods:
            rows += _method_rows(m, level, est[m], C, n_runs)
    df = pd.DataFrame(rows)
    df.attrs.update(y_norm=exp.y_norm, M=M_used, w0=w0_used, seconds=time.perf_counter() - t0)
    return df
