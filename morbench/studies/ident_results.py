"""results/denery_* and results/passeri_*: the Denery C-8 and Passeri F-105B tables.

Written by ``morbench results`` (:func:`morbench.report.results.write_results` calls
:func:`write_denery_passeri`); deterministic (fixed seeds, single-threaded BLAS).  Run time on
this machine: about a minute.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from morbench.core.threads import single_threaded_blas
from morbench.identification.cases import load_study
from morbench.studies import denery_study as ds
from morbench.studies import passeri_study as ps

__all__ = ["printed_maneuver_check", "write_denery_passeri"]


def _md(df: pd.DataFrame, digits: int = 4) -> str:
    from morbench.report.markdown import markdown_table

    def f(v):
        if isinstance(v, float) and np.isfinite(v):
            return float(f"{v:.{digits}g}")
        return v

    return markdown_table(df.map(f))


def printed_maneuver_check() -> pd.DataFrame:
    """Figures 14-16: the printed mean and M.S.E. recomputed from the printed per-maneuver
    estimates (maneuver 6 and non-converged ones left out, as Denery did)."""
    pr = load_study("c8")["printed"]
    rows = []
    for fig in ("fig14", "fig15", "fig16"):
        for p in ds.DENERY_NAMES:
            v = np.array(pr[fig][p], dtype=float)
            keep = np.isfinite(v)
            keep[5] = False
            m = float(v[keep].mean())
            rows.append({"figure": fig, "parameter": p, "printed mean": pr[fig]["mean"][p],
                         "recomputed mean": m, "printed M.S.E.": pr[fig]["mse"][p],
                         "recomputed M.S.E.": float(((v[keep] - m) ** 2).mean())})
    return pd.DataFrame(rows)


def _write(out: Path, stem: str, title: str, intro: str, parts: list[tuple[str, pd.DataFrame]],
           digits: int = 4) -> list[Path]:
    written = []
    text = [f"# {title}\n", intro + "\n"]
    frames = []
    for head, df in parts:
        text.append(f"## {head}\n\n" + _md(df, digits))
        frames.append(df.assign(section=head))
    p = out / f"{stem}.md"
    p.write_text("\n".join(text), encoding="utf-8")
    written.append(p)
    p = out / f"{stem}.csv"
    pd.concat(frames, ignore_index=True).to_csv(p, index=False, float_format="%.6g")
    written.append(p)
    return written


def write_denery_passeri(out: str | Path) -> list[Path]:
    """Write every Denery and Passeri table under ``out``; return the files."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    with single_threaded_blas():
        six = ds.six_runs()
        written += _write(
            out, "denery_c8_six_runs", "Denery section 6.1.1: equation-error bias and its removal",
            "Truth eq. 6.3; six runs (three Gauss-Markov sequences, variance 0.005, 0.2 s, added "
            "and subtracted; smoothed doublets of amplitude 2, dt 0.05 s, 20 s; seed 15). "
            "Parameters in Denery's convention q/de = (b1 s + b0)/(s^2 - a1 s - a0). Figure 5 "
            "pattern: equation error averaged over the six runs per iteration (from the nominal "
            "start, poles at -1); figure 6 pattern: output error started from that average. "
            "Monte Carlo: 20 further noise pairs (seed 16), mean, bias and its standard error.",
            [("Averaged estimates per iteration (figures 5-6)", six.iterations),
             ("Per run", six.runs), ("Monte Carlo, 40 runs", six.montecarlo)])
        rd = ds.input_readings()
        pr = load_study("c8")["printed"]["fig13"]
        printed = pd.DataFrame({"u_bar(t_j) read as": pr["readings"],
                                **{p: pr[p] for p in ds.DENERY_NAMES}})
        written += _write(
            out, "denery_c8_readings", "Denery figure 13: how the input is read between samples",
            "Transition matrix method (6.8-6.10), combined algorithm, the noise-free continuous "
            "record of eq. 6.3 (solve_ivp). Denery's numbers are from C-8 flight data (a "
            "different record and system): compare the directions of the shifts, not values.",
            [("Ours (simulated eq. 6.3)", rd), ("Printed (flight data, figure 13)", printed)])
        table, summary = ds.maneuvers()
        written += _write(
            out, "denery_c8_maneuvers", "Denery section 6.1.4: eight maneuvers, three ways",
            "Eight simulated C-8 maneuvers (4 s, doublet 0.05 rad) with x1(0) ~ N(0, 0.002^2), "
            "x2(0) ~ N(0, 0.02^2), trim bias ~ N(0, 0.005^2) rad and white noise N(0, 0.003^2) "
            "rad/s (seed 614), identified by the combined algorithm (switch 2). Mean and M.S.E. "
            "over the converged maneuvers. Scatter over 5 further sets of eight (seeds 615..619):"
            " the median per-set M.S.E. Printed check: figures 14-16's mean and M.S.E. "
            "recomputed from their printed per-maneuver values.",
            [("One set of eight (figures 14-16)", table),
             ("Scatter over five sets", summary),
             ("Printed figures 14-16 recomputed", printed_maneuver_check())])
        tabs = ps.tables()
        tabs["inside p10-p90"] = (tabs["printed_error"] >= tabs["p10"]) & (
            tabs["printed_error"] <= tabs["p90"])
        summ = (tabs.groupby(["table", "system", "snr_db", "iteration"], as_index=False)
                .agg(**{"median printed percentile": ("printed percentile", "median"),
                        "share inside p10-p90": ("inside p10-p90", "mean"),
                        "printed median error": ("printed_error", "median"),
                        "our median error": ("median", "median")}))
        written += _write(
            out, "passeri_f105b", "Passeri Tables 4.3-4.8: the printed single runs in our "
            "distribution",
            "Decade-normalized error | |f| - |f_hat| | / 10^(floor(log10 |f|) + 1) per parameter "
            "and iteration, 200 seeded runs per S/N (seeds 1972..2171), noise moments known "
            "(3.38), input and output noise at the table's S/N. `printed percentile`: share of "
            "our runs with an error at or below the printed one (50 = typical; a faithful "
            "reproduction puts ~80 % of printed entries inside our 10-90 % band).",
            [("Summary per table and iteration", summ), ("Every entry", tabs)])
        from morbench.studies import vtol

        written += _write(
            out, "denery_vtol", "Denery section 6.2: the nonlinear VTOL model (6.14)",
            "Truth: figure 17's simulated values; u0 = 40, w0 = 2 ft/s, theta0 and g from the "
            "trim; a 3-2-1-1 elevator multistep of 0.015 rad (1 s unit), 10 s at 0.05 s, white "
            "noise of figure 17(b)'s R (seed 62).  Equation error = the derivative method on "
            "the measured states; five quasi-linearization passes, W = R^-1 re-estimated from "
            "the residuals from pass 3; estimated std from (2.32).  Printed columns beside "
            "(Cornell's data, a different and larger maneuver: compare the pattern).",
            [("Parameters", vtol.study())], digits=4)
        from morbench.identification.bench import run_experiment

        fast, t_fast = run_experiment(runs=30, dt=0.05, T=20.0)
        slow, t_slow = run_experiment(runs=25, dt=0.3, T=90.0)
        written += _write(
            out, "ident_bench_c8", "Identification benchmark: C-8 (eq. 6.3), five identifiers",
            "Same records for every identifier: white Gaussian input (std 0.1) held over each "
            "sample, white output noise std 0.005 (signal/noise variance ratio about 20), seeds "
            "1500..; dt = 0.05 s over 20 s (Denery's sampling, 30 runs) and dt = 0.3 s over 90 s "
            "(Passeri's ~12 samples per short-period cycle, 25 runs). `crlb`: the Cramer-Rao "
            "bound for white Gaussian output noise with the input known (sigma^2 (J^T J)^-1 at "
            "the truth); MSE/CRLB near 1 is efficient (30 runs: +/- ~25 %). `passeri` is given "
            "the noise variance; `awls` is `morbench.fit` with its defaults. Median times per "
            "fit: `ident_bench_timings.csv` (they vary; the timed comparison is `make bench`).",
            [("dt = 0.05 s", fast), ("dt = 0.3 s", slow)])
        p = out / "ident_bench_timings.csv"
        pd.concat([t_fast, t_slow]).to_csv(p, index=False, float_format="%.3g")
        written.append(p)
    return written
