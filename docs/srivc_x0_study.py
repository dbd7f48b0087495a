"""Evidence for docs/identification.md, "SRIVC and the initial state": why ``srivc`` with the
initial-condition terms in its regression only (``x0="regression"``, the method before this
study) was 4-9 % worse than ``oe`` on Shen §2.4 with a random X0, and what the auxiliary model
with the estimated initial condition (``x0="estimate"``, now the default) changes.

On the harness' own records (the same seeds as ``morbench identify``) at one NSR level, per
variant: MSE/CRLB per parameter (the bound of the runs' own X0, as the harness computes it),
the paired MSE / MSE(oe) on the same records ± its se, and the coverage of the method's own
95 % intervals.  "free response removed" runs the method on ``y - y_free(X0_true)``: the record
the system would have given from rest, with the same noise.  MSE/CRLB is against the bound of
the runs' own X0 for every variant (the bound at X0 = 0 is printed as a ratio to it).

Run: ``OMP_NUM_THREADS=1 .venv/bin/python docs/srivc_x0_study.py [runs] [case] [nsr]``
(defaults 200, shen24-x0random, 12.7; about a minute per 200 runs).
"""

from __future__ import annotations

import sys
import warnings

import numpy as np

from morbench.identification import cases
from morbench.identification.experiment import Experiment, crlb
from morbench.identification.registry import get_identifier
from morbench.identification.runner import _with_levels, run_rng
from morbench.identification.targets import paired_ratio

VARIANTS = (
    ("oe", "oe", {}, False),
    ("oe, free response removed", "oe", {}, True),
    ("srivc x0=regression (before)", "srivc", {"x0": "regression"}, False),
    ("srivc x0=regression, free response removed", "srivc", {"x0": "regression"}, True),
    ("srivc x0=zero, free response removed", "srivc", {"x0": "zero"}, True),
    ("srivc x0=estimate (now)", "srivc", {"x0": "estimate"}, False),
)


def main(runs: int = 200, case_name: str = "shen24-x0random", nsr: float = 12.7) -> None:
    case, (li,) = _with_levels(cases.get(case_name), [nsr])
    exp = Experiment(case)
    truth = case.theta
    t, u = exp.t, exp.u[:, 0]
    est = {v[0]: np.full((runs, truth.size), np.nan) for v in VARIANTS}
    std = {v[0]: np.full((runs, truth.size), np.nan) for v in VARIANTS}
    x0s = []
    for r in range(runs):
        rng = run_rng(case, li, r)
        x0 = exp.draw_x0(run_rng(case, li, r))
        x0s.append(x0)
        yc, y = exp.record(li, rng)
        free = yc[:, 0] - exp.y0[:, 0]
        for label, name, opts, remove in VARIANTS:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                res = get_identifier(name).identify(
                    t, u, y[:, 0] - free if remove else y[:, 0], case.order,
                    num_degree=case.num_degree, intersample="foh", **opts)
            est[label][r] = res.params
            if res.std() is not None:
                std[label][r] = res.std()
    bound = np.diag(crlb(exp, li, np.array(x0s) if x0s[0] is not None else None))
    rest = np.diag(crlb(exp, li))  # X0 = 0 (still a nuisance when the case's X0 is random)
    ref2 = (est["oe"] - truth) ** 2
    print(f"{case_name}, NSR {nsr} %, {runs} runs; parameters {case.param_names}")
    print("CRLB at X0 = 0 over the mean CRLB of the runs' X0: "
          + " / ".join(f"{r:.3f}" for r in rest / bound))
    print("| variant | MSE/CRLB | MSE/MSE(oe) ± se | coverage95 |")
    print("|---|---|---|---|")
    for label, *_ in VARIANTS:
        err2 = (est[label] - truth) ** 2
        ratio = " / ".join(f"{m:.3f}" for m in err2.mean(0) / bound)
        paired = " / ".join("{:.3f} ± {:.3f}".format(*paired_ratio(err2[:, j], ref2[:, j]))
                            for j in range(truth.size))
        cover = " / ".join(f"{c:.3f}" for c in np.mean(
            np.abs(est[label] - truth) <= 1.96 * std[label], axis=0))
        print(f"| {label} | {ratio} | {paired} | {cover} |", flush=True)


if __name__ == "__main__":
    args = sys.argv[1:]
    main(int(args[0]) if args else 200, args[1] if len(args) > 1 else "shen24-x0random",
         float(args[2]) if len(args) > 2 else 12.7)
