"""``results/ident_targets.*``: the MSE/CRLB targets at NSR 12.7 % on Shen §2.4, with
enough runs (1000 by default) that the Monte Carlo standard error of an MSE ratio is about
sqrt(2 / 1000) = 0.045 instead of the 0.10 of the 200-run tables.

Per case (X0 = 0 and randomized X0), on the same seeded records: ``awls`` with the public
defaults (no bandwidth given), ``awls`` with Fb = 0.4 Hz (default exact weights), ``oe``
(output-error ML with a free initial state, FOH: the efficient reference) and ``srivc``.  Per
parameter: MSE/CRLB ± its se, and the *paired* ratio MSE / MSE(oe) on the same records ± its
se (the delta method on the per-run squared errors): the records' luck cancels in it, so it
says how far a method is from the efficient estimator far more sharply than MSE/CRLB does.

The records' luck is also measured and removed without choosing seeds: ``first_order_over_crlb``
is the mean over the same records of the squared first-order ML error ``delta_i`` (the
Gauss-Newton step from the truth on record ``i``'s noise, whose expectation is the bound
exactly; :func:`~.experiment.first_order_errors`), and ``mse_over_crlb_cv`` ± its se is the
control-variate estimate ``mean(err^2) - beta (mean(delta^2) - CRLB)`` over the bound
(:func:`~.experiment.control_variate_mse`): what the MSE/CRLB would be on records of average
luck.  The raw ``mse_over_crlb`` stays in the table.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from .cases import get as get_case
from .experiment import Experiment, control_variate_mse, first_order_errors
from .runner import run_case, run_rng, with_levels
from .tables import split_timings, to_markdown

__all__ = ["ROWS", "TARGETS", "first_order_errors_of_runs", "paired_ratio", "target_table",
           "write_targets"]

CASES = ("shen24-x0zero", "shen24-x0random")
LEVEL = 12.7
#: (identifier, settings label, options) of the target rows, and the issue's target of each.
ROWS = (("awls", "default", {}), ("awls", "fb=0.4", {"fb": 0.4}), ("oe", "default", {}),
        ("srivc", "default", {}))
TARGETS = {("awls", "default"): 1.10, ("awls", "fb=0.4"): 1.25, ("oe", "default"): 1.05,
           ("srivc", "default"): 1.10}


def paired_ratio(err2: np.ndarray, ref2: np.ndarray) -> tuple[float, float]:
    """``mean(err2) / mean(ref2)`` over the runs both have, and its standard error by the
    delta method (``d_i = (err2_i - ratio ref2_i) / mean(ref2)``)."""
    ok = np.isfinite(err2) & np.isfinite(ref2)
    a, b = err2[ok], ref2[ok]
    if a.size < 2 or b.mean() <= 0:
        return math.nan, math.nan
    ratio = float(a.mean() / b.mean())
    d = (a - ratio * b) / b.mean()
    return ratio, float(d.std(ddof=1) / math.sqrt(a.size))


def first_order_errors_of_runs(case: str, runs: int, level: float = LEVEL
                               ) -> tuple[np.ndarray, np.ndarray]:
    """``(delta, bound)``, (runs, n_theta) each: the first-order ML errors of the harness'
    records ``0 .. runs-1`` of ``case`` at ``level`` (their noise and X0 re-drawn from the runs'
    seeds, :func:`~.runner.run_rng`) and the diagonals of the runs' bounds."""
    c, _ = with_levels(get_case(case), [level])
    exp = Experiment(c)
    noise, x0s = [], []
    for r in range(runs):
        clean, noisy = exp.record(0, run_rng(c, 0, r))
        noise.append(noisy - clean)
        x0s.append(exp.draw_x0(run_rng(c, 0, r)))
    return first_order_errors(exp, 0, np.array(noise),
                              np.array(x0s) if c.initial_state.random else None)


def _control_variate_columns(err2: np.ndarray, delta2: np.ndarray, bound: np.ndarray
                             ) -> tuple[float, float, float]:
    """``(first_order_over_crlb, mse_over_crlb_cv, its se)`` of one parameter over the runs
    the identifier returned (the bound is the mean of those runs' bounds, as in the table)."""
    ok = np.isfinite(err2)
    C = float(bound[ok].mean())
    if ok.sum() < 3 or C <= 0:
        return math.nan, math.nan, math.nan
    cv, se, _ = control_variate_mse(err2[ok], delta2[ok], C)
    return float(delta2[ok].mean() / C), cv / C, se / C


def target_table(case: str, *, runs: int = 1000, workers: int | None = 1,
                 dask: str | None = None, quiet: bool = True) -> pd.DataFrame:
    """The target rows of one case (module docstring), with ``ms_per_fit``."""
    parts, est = [], {}
    for name, label, opts in ROWS:
        got: dict = {}
        d = run_case(case, [name], levels=[LEVEL], runs=runs, settings="default",
                     options={name: opts} if opts else None, workers=workers, dask=dask,
                     quiet=quiet, estimates=got)
        parts.append(d.assign(settings=label))
        est[(name, label)] = got[(LEVEL, name)]
    df = pd.concat(parts, ignore_index=True)
    truth = df.drop_duplicates("param")["true"].to_numpy()
    ref2 = (est[("oe", "default")] - truth) ** 2
    ratios = {key: [paired_ratio((th - truth)[:, j] ** 2, ref2[:, j])
                    for j in range(truth.size)] for key, th in est.items()}
    j_of = {p: j for j, p in enumerate(df.drop_duplicates("param")["param"])}
    df["mse_over_oe"] = [ratios[(i, s)][j_of[p]][0]
                         for i, s, p in zip(df["identifier"], df["settings"], df["param"],
                                            strict=True)]
    df["mse_over_oe_se"] = [ratios[(i, s)][j_of[p]][1]
                            for i, s, p in zip(df["identifier"], df["settings"], df["param"],
                                               strict=True)]
    delta, bound = first_order_errors_of_runs(case, runs)
    cvs = {key: [_control_variate_columns((th[:, j] - truth[j]) ** 2, delta[:, j] ** 2,
                                          bound[:, j]) for j in range(truth.size)]
           for key, th in est.items()}
    for col, pos in (("first_order_over_crlb", 0), ("mse_over_crlb_cv", 1),
                     ("mse_over_crlb_cv_se", 2)):
        df[col] = [cvs[(i, s)][j_of[p]][pos]
                   for i, s, p in zip(df["identifier"], df["settings"], df["param"],
                                      strict=True)]
    df["target"] = [TARGETS[(i, s)] for i, s in zip(df["identifier"], df["settings"],
                                                    strict=True)]
    return df


COLUMNS = ["case", "identifier", "settings", "param", "bias", "mse_over_crlb",
           "mse_over_crlb_se", "first_order_over_crlb", "mse_over_crlb_cv",
           "mse_over_crlb_cv_se", "target", "mse_over_oe", "mse_over_oe_se", "coverage95", "runs",
           "failed", "converged"]


def write_targets(out: str | Path, *, runs: int = 1000, workers: int | None = 1,
                  dask: str | None = None, quiet: bool = True) -> list[Path]:
    """Write ``ident_targets.md``/``.csv`` and ``ident_targets_timings.csv``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    df = pd.concat([target_table(c, runs=runs, workers=workers, dask=dask, quiet=quiet)
                    for c in CASES], ignore_index=True)
    table, timings = split_timings(df)
    table = table[COLUMNS]
    paths = [out / "ident_targets.csv", out / "ident_targets.md",
             out / "ident_targets_timings.csv"]
    table.to_csv(paths[0], index=False, float_format="%.6g")
    se = math.sqrt(2 / runs)
    paths[1].write_text(
        "# Identification targets at NSR 12.7 % (Shen section 2.4)\n\n"
        f"{runs} seeded runs per case (the case files' seeds; the first 200 are the records of "
        "`ident_shen24-*.md`), every identifier on the same records. `mse_over_crlb` ± its "
        f"Monte Carlo standard error (about sqrt(2/{runs}) = {se:.3f} for an efficient "
        "estimator); the bound with random X0 is the mean of the runs' own bounds "
        "(docs/identification.md). `mse_over_oe`: MSE over the MSE of `oe` (output-error ML, "
        "the efficient reference) on the same records, ± its paired standard error: the "
        "records' luck cancels in it. `first_order_over_crlb`: the mean over the same records "
        "of the squared first-order ML error (the Gauss-Newton step from the truth on each "
        "record's noise; its expectation is the bound exactly), i.e. the records' luck: above "
        "1 on unlucky records. `mse_over_crlb_cv` ± se: the control-variate estimate "
        "mean(err^2) - beta (mean(delta^2) - CRLB), over the bound: the MSE/CRLB on records "
        "of average luck, with a far smaller se (no seeds chosen). `target`: the bound "
        "on the MSE/CRLB (tests: on `mse_over_crlb_cv`). "
        "`default` = no bandwidth given (awls: the coherent-energy band capped at the noise "
        "floor, exact weights; oe: FOH); `fb=0.4` = awls with Fb = 0.4 Hz (M = 4) and exact "
        "weights. Run times: `ident_targets_timings.csv`. Regenerated by `make results`.\n\n"
        + to_markdown(table) + "\n", encoding="utf-8")
    timings.to_csv(paths[2], index=False, float_format="%.3g")
    return paths


def control_variate_check(case: str, row: tuple[str, str], *, runs: int = 10000,
                          first: int = 1000, workers: int | None = 1) -> pd.DataFrame:
    """The large-run check of the control-variate estimate (docs/identification.md): the CV
    MSE/CRLB of runs ``0 .. first-1`` (the table's records) against the raw MSE/CRLB of the
    independent runs ``first .. runs-1``, per parameter, each ± its se.  Slow (``runs`` fits
    of one identifier; about 3 CPU-minutes for oe at 10^4 runs): not run by ``make results``.
    Command: ``python -m morbench.identification.targets shen24-x0zero oe default 10000``."""
    opts = dict(ROWS_BY_KEY[row])
    first = min(first, runs // 2)
    got: dict = {}
    run_case(case, [row[0]], levels=[LEVEL], runs=runs, settings="default",
             options={row[0]: opts} if opts else None, workers=workers, estimates=got)
    th = got[(LEVEL, row[0])]
    c = get_case(case)
    delta, bound = first_order_errors_of_runs(case, runs)
    out = []
    for j, p in enumerate(c.param_names):
        err2 = (th[:, j] - c.theta[j]) ** 2
        C1, C2 = bound[:first, j].mean(), bound[first:, j].mean()
        cv, se, _ = control_variate_mse(err2[:first], delta[:first, j] ** 2, C1)
        rest = err2[first:]
        out.append(dict(case=case, identifier=row[0], settings=row[1], param=p,
                        cv_first=cv / C1, cv_first_se=se / C1, raw_rest=rest.mean() / C2,
                        raw_rest_se=rest.std(ddof=1) / math.sqrt(rest.size) / C2,
                        luck_all=float((delta[:, j] ** 2).mean() / bound[:, j].mean())))
    return pd.DataFrame(out)


ROWS_BY_KEY = {(name, label): opts for name, label, opts in ROWS}

if __name__ == "__main__":  # pragma: no cover - the offline check of the docs
    import sys

    case_, name_, label_, runs_ = sys.argv[1:5]
    print(control_variate_check(case_, (name_, label_), runs=int(runs_)).to_string(
        float_format=lambda v: f"{v:.3f}"))
