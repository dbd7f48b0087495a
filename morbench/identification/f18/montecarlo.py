"""Monte Carlo studies of Shen (1993) §5.2.4 and §5.3.4 (Tables 5.1-5.3), with a Cramer-Rao bound.

Experiment: the printed NASA model (A.2 / B.2) driven from rest by the case's synthesized
pilot inputs (:mod:`morbench.identification.f18.case`), white Gaussian noise on every output with
standard
deviations ``NNSR/100 * sigma_unit`` (sigma_unit: 0.1 deg / 0.05 deg/s longitudinal; 0.1 deg,
0.05, 0.05 deg/s, 0.01 deg lateral), 50 seeded runs per level.  Each run is identified by
Algorithm 6 (longitudinal, ``nu = 0.25`` as in Table 5.1's heading) or Algorithm 7 (lateral,
``nu = 1``; 2I4O and 2I3O) with the thesis' ``M`` (9 and 10).  S/E per channel (eq. 5.1) is the
estimated model's zero-state response against the noise-free output, as in the thesis'
simulation studies (its S/E of 35-40 dB at NSR 32 % can only be against the noise-free output).

CRLB: output-error maximum likelihood with the same parametrization (common monic denominator,
all numerators), known zero initial state and the level's noise variances:
``F = sum_k S_k^T S_k / sigma_k^2``, ``S_k = d y_k / d theta`` from the sensitivity filters
``-p^i / A(p) y_k`` and ``p^i / A(p) u_j``.

Run ``r`` of level ``l`` draws its noise from ``numpy.random.default_rng([seed, l, r])``: the
same command gives the same tables whatever the number of workers.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd
from scipy import signal

from morbench.core.executors import map_ordered
from morbench.core.mft.constrained import constrained_awls
from morbench.identification.f18.case import load_case

__all__ = ["Study", "STUDIES", "PRINTED", "run_study", "crlb", "param_labels"]


@dataclass(frozen=True)
class Study:
    """One Monte Carlo configuration."""

    name: str
    case: str
    outputs: tuple[str, ...]
    nu: float
    table: str


STUDIES = {
    "longitudinal": Study("longitudinal", "f18-longitudinal", ("alpha", "q"), 0.25, "5.1"),
    "lateral-2I4O": Study("lateral-2I4O", "f18-lateral", ("beta", "p", "r", "phi"), 1.0, "5.2"),
    "lateral-2I3O": Study("lateral-2I3O", "f18-lateral", ("beta", "p", "r"), 1.0, "5.3"),
}

_NAN = float("nan")
# Printed means and standard deviations (OCR of the thesis; rows by NNSR %).  Table 5.1:
# numerators (alpha: s, 1; q: s, 1), denominator (s, 1), S/E alpha, S/E q -- all legible.
# Tables 5.2-5.3: the denominator (s^3, s^2, s, 1) and the S/E columns; their numerator blocks
# are too garbled by the OCR to transcribe reliably (docs/f18.md).  nan = illegible.
PRINTED: dict[str, dict[int, tuple[tuple[float, ...], tuple[float, ...]]]] = {
    "longitudinal": {
        63: ((-0.0568, -1.4842, -1.5333, -0.2407, 0.5070, 0.3576, 39.14, 44.92),
             (0.01168, 0.01279, 0.00657, 0.01006, 0.00716, 0.00362, 3.091, 3.482)),
        100: ((-0.0458, -1.4862, -1.5355, -0.2478, 0.5111, 0.3592, 34.75, 40.96),
              (0.01901, 0.01843, 0.01127, 0.01575, 0.01094, 0.00629, 3.234, 2.780)),
        157: ((-0.0531, -1.4898, -1.5356, -0.2497, 0.5128, 0.3595, 31.23, 35.96),
              (0.02610, 0.03085, 0.01940, 0.03123, 0.02062, 0.00904, 3.948, 3.577)),
        314: ((-0.0698, -1.4777, -1.5313, -0.2328, 0.4995, 0.3556, 25.18, 30.25),
              (0.05507, 0.06405, 0.03754, 0.05004, 0.03557, 0.01733, 3.146, 3.191)),
        628: ((-0.0454, -1.5089, -1.5214, -0.2451, 0.5123, 0.3616, 20.00, 25.13),
              (0.09989, 0.13374, 0.07999, 0.09704, 0.06864, 0.03403, 3.437, 3.899)),
    },
    "lateral-2I4O": {
        63: ((0.4957, 2.0449, 0.5458, -0.0051, 20.58, 28.60, 28.41, 26.72),
             (0.03881, 0.02845, 0.04582, 0.00373, 4.479, 4.438, 4.331, 4.233)),
        100: ((0.4875, 2.0450, 0.5398, -0.0048, 15.81, 24.29, 24.48, 25.05),
              (0.05198, 0.04271, 0.07106, 0.00490, 4.840, 4.052, 4.319, 6.126)),
        157: ((0.4884, 2.0434, 0.5414, -0.0049, 12.79, 20.58, 20.94, 19.88),
              (0.09070, 0.06864, 0.11525, 0.00874, 4.503, 4.234, 4.556, 5.900)),
        314: ((0.4658, 2.0590, 0.5233, -0.0040, 6.44, 12.80, 13.03, 12.74),
              (0.18730, 0.13720, 0.25562, 0.01793, 6.137, 5.228, 4.861, 6.458)),
        628: ((0.4475, 2.5177, 0.6517, -0.0126, -1.28, 1.78, _NAN, 5.76),
              (0.24609, 0.47250, 0.51007, 0.04366, 6.822, 7.378, 6.203, 7.422)),
    },
    "lateral-2I3O": {
        63: ((0.5896, 2.0898, 0.7455, 0.0365, 20.24, _NAN, _NAN),
             (0.07444, 0.03430, 0.16395, 0.02451, 4.124, _NAN, 4.139)),
        100: ((0.6384, 2.1117, 0.8310, 0.0609, 17.10, _NAN, _NAN),
              (0.12285, 0.08427, 0.28007, 0.04930, 4.372, 6.131, 3.322)),
        157: ((0.6435, 2.1299, 0.8666, 0.0645, 14.06, 19.42, 13.52),
              (0.12532, 0.08223, 0.26781, 0.04421, 4.570, 4.561, 3.136)),
        314: ((0.7178, 2.3007, 1.1456, 0.1165, 8.23, 12.25, 10.42),
              (0.3840, 0.22805, 0.78506, 0.11557, 5.548, 5.364, 3.237)),
        628: ((0.6107, 3.7172, 1.6432, 0.3034, 0.93, 4.01, 6.83),
              (0.27017, 0.97554, 0.91253, 0.23535, 3.953, 4.083, 3.021)),
    },
}


def param_labels(study: Study) -> list[str]:
    """Thesis table order: numerators (output-major, descending powers), then ``den[1:]``."""
    case = load_case(study.case)
    n = int(case.experiment["order"])
    nb = int(case.experiment["num_degree"])
    labels = [f"B[{o}/{u}] s^{nb - i}" for o in study.outputs for u in case.inputs
              for i in range(nb + 1)]
    return labels + [f"A s^{n - i}" for i in range(1, n + 1)]


def _printed_labels(study: Study) -> list[str]:
    labels = param_labels(study)
    den = [lab for lab in labels if lab.startswith("A ")]
    se = [f"S/E {o}" for o in study.outputs]
    return (labels if study.name == "longitudinal" else den) + se


def _one_level(task: tuple[str, int, int, int, int]) -> dict[str, Any]:
    name, level_index, nnsr, runs, seed = task
    study = STUDIES[name]
    case = load_case(study.case)
    df = case.data()
    t = df["t"].to_numpy()
    U = df[case.inputs].to_numpy()
    Y0 = df[list(study.outputs)].to_numpy()
    sig = case.unit_sigma(list(study.outputs)) * nnsr / 100.0
    ex = case.experiment
    thetas, stds, sers, conv = [], [], [], []
    for r in range(runs):
        rng = np.random.default_rng([seed, level_index, r])
        Y = Y0 + rng.standard_normal(Y0.shape) * sig
        res = constrained_awls(t, U, Y, int(ex["order"]), M=int(ex["M"]), nu=study.nu,
                               num_degree=int(ex["num_degree"]), max_iter=50, tol=1e-7)
        thetas.append(np.concatenate([res.num.reshape(-1), res.den[1:]]))
        stds.append(np.concatenate([res.num_std.reshape(-1), res.den_std]))
        sers.append(res.ser_db(t, U, Y0))
        conv.append(res.converged)
    return {"theta": np.array(thetas), "std": np.array(stds), "ser": np.array(sers),
            "converged": np.array(conv)}


def crlb(study: Study, nnsr: float) -> np.ndarray:
    """Cramer-Rao standard deviations of the parameters (table order) at ``nnsr`` %."""
    case = load_case(study.case)
    df = case.data()
    t = df["t"].to_numpy()
    U = df[case.inputs].to_numpy()
    outs = list(study.outputs)
    Y = df[outs].to_numpy()
    sig = case.unit_sigma(outs) * nnsr / 100.0
    den = case.published_den()
    n = den.size - 1
    nb = int(case.experiment["num_degree"])
    m, p = U.shape[1], len(outs)
    nnum = p * m * (nb + 1)

    def filt(x: np.ndarray, power: int) -> np.ndarray:
        b = np.zeros(power + 1)
        b[0] = 1.0
        return signal.lsim((b, den), x, t)[1]

    F = np.zeros((nnum + n, nnum + n))
    for k in range(p):
        S = np.zeros((t.size, nnum + n))
        for j in range(m):
            for i in range(nb + 1):
                S[:, (k * m + j) * (nb + 1) + i] = filt(U[:, j], nb - i)
        for i in range(1, n + 1):
            S[:, nnum + i - 1] = -filt(Y[:, k], n - i)
        F += S.T @ S / sig[k] ** 2
    return np.sqrt(np.diag(np.linalg.inv(F)))


def run_study(name: str, *, runs: int | None = None, levels: Any = None, workers: int | None = 1,
              quiet: bool = True, keep: dict | None = None) -> pd.DataFrame:
    """One row per (level, parameter or S/E channel): mean, std, MC standard errors, printed
    mean/std, CRLB, MSE/CRLB, the coverage of the estimates' own 95 % intervals, and whether
    the mean agrees with the printed one within 2 MC standard errors
    (``|d| <= 2 sqrt(s^2/R + s_printed^2/50)``).  ``keep``, a dict, receives every run's
    estimates per level (``keep[nnsr] = {"theta", "std", "ser", "converged"}``)."""
    study = STUDIES[name]
    case = load_case(study.case)
    nz = case.noise
    runs = int(nz["runs"]) if runs is None else int(runs)
    levels = list(nz["nnsr_percent"]) if levels is None else [int(v) for v in levels]
    tasks = [(name, i, lv, runs, int(nz["seed"])) for i, lv in enumerate(levels)]
    out = map_ordered(_one_level, tasks, workers=workers, quiet=quiet, desc=f"f18 {name}")
    labels = param_labels(study)
    true = np.concatenate([case.published_num(list(study.outputs)).reshape(-1),
                           case.published_den()[1:]])
    plabels = _printed_labels(study)
    rows = []
    for lv, res in zip(levels, out, strict=True):
        if keep is not None:
            keep[lv] = res
        bound = crlb(study, lv)
        pm, ps = PRINTED[name].get(lv, ((), ()))
        printed = dict(zip(plabels, zip(pm, ps, strict=True), strict=True)) if pm else {}
        X = res["theta"]
        for i, lab in enumerate(labels):
            x = X[:, i]
            row = _row(name, lv, lab, true[i], x, printed.get(lab), bound[i],
                       int(res["converged"].sum()))
            # the estimate's own +/- 1.96 se (constrained_awls' covariance) covering the truth
            row["coverage_95"] = float(np.mean(np.abs(x - true[i]) <= 1.96 * res["std"][:, i]))
            rows.append(row)
        for k, o in enumerate(study.outputs):
            lab = f"S/E {o}"
            rows.append(_row(name, lv, lab, _NAN, res["ser"][:, k], printed.get(lab), _NAN,
                             int(res["converged"].sum())))
    return pd.DataFrame(rows)


def _row(name: str, lv: int, lab: str, true: float, x: np.ndarray, printed: Any, bound: float,
         converged: int) -> dict[str, Any]:
    R = x.size
    mean, std = float(np.mean(x)), float(np.std(x, ddof=1))
    pmean, pstd = printed if printed is not None else (_NAN, _NAN)
    se = float(np.sqrt(std**2 / R + (pstd**2 / 50 if np.isfinite(pstd) else 0.0)))
    agree = bool(abs(mean - pmean) <= 2 * se) if np.isfinite(pmean) else None
    mse = float(np.mean((x - true) ** 2)) if np.isfinite(true) else _NAN
    return {
        "study": name, "nnsr": lv, "param": lab, "true": true, "mean": mean,
        "mean_se": std / np.sqrt(R), "std": std, "bias/std": (mean - true) / std
        if np.isfinite(true) and std > 0 else _NAN,
        "thesis_mean": pmean, "thesis_std": pstd, "agrees_2se": agree,
        "std_ratio": std / pstd if np.isfinite(pstd) and pstd > 0 else _NAN,
        "crlb_std": bound, "mse/crlb": mse / bound**2 if np.isfinite(bound) else _NAN,
        "runs": R, "converged": converged,
    }
