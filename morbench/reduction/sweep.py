"""Monte Carlo sweeps: noise level x seed x reducer, on the same executors as the grid.

* :func:`reduction_sweep` — reduce a case with each reducer from data synthesized with each
  excitation seed and output-noise level (option ``output_nsr`` of the data-driven reducers),
  and score every model; a summary per reducer and level.
* :func:`morbench.studies.mft_montecarlo.run_study` — Shen's chapter-2 study (Tables 2.3-2.5),
  parallel over noise levels.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import pandas as pd

from morbench.core.bands import Band
from morbench.core.errors import MorbenchError
from morbench.core.executors import map_ordered
from morbench.core.limits import DEFAULT_MAX_RUNS, check_max_runs, check_run_count
from morbench.core.plugins import get_reducer, is_available
from morbench.core.threads import single_threaded_blas
from morbench.reduction import cases as cases_mod
from morbench.reduction.harness import computed_rows

__all__ = ["DEFAULT_MAX_RUNS", "check_reduction_sweep", "check_study", "check_sweep_size",
           "reduction_sweep", "refuse_repeats", "summarize"]


def check_sweep_size(factors: dict[str, int], max_runs: int | None = None) -> int:
    """The number of runs of a sweep (the product of ``factors``, e.g. {"reducers": 3, "noise
    levels": 2, "seeds": 10}); a :class:`MorbenchError` when it exceeds ``max_runs``
    (:func:`morbench.core.limits.check_run_count`, the limit every Monte Carlo shares).

    Computed from the counts alone, before any list of seeds or task is built.  ``max_runs``
    None is :data:`DEFAULT_MAX_RUNS`.
    """
    return check_run_count(factors, max_runs)


def refuse_repeats(vals: Sequence[Any], what: str) -> None:
    """A value listed twice would count the same run twice: refuse it."""
    seen: set[Any] = set()
    for v in vals:
        if v in seen:
            raise MorbenchError(f"{what} lists {v:g} more than once; give each value once"
                                if isinstance(v, float) else
                                f"{what} lists {v} more than once; give each value once")
        seen.add(v)


def _seed_text(seeds: Sequence[int]) -> str:
    if isinstance(seeds, range):
        return f"{seeds.start}:{seeds.stop}"
    return ",".join(str(s) for s in seeds)


def check_reduction_sweep(reducers: Sequence[str], nsr: Sequence[float], seeds: Sequence[int],
                          max_runs: int | None = None) -> int:
    """Refuse a reduction sweep before anything runs, each problem with its fix; the number
    of runs.

    ``reducers``: at least one, each once, each loadable and available (its optional
    dependency installed); ``nsr``: at least one level, finite percentages >= 0, each once;
    ``seeds``: at least one, all >= 0 (a ``range`` is never expanded, so a billion seeds are
    refused by the size check at no cost); reducers x levels x seeds <= ``max_runs``
    (:func:`check_sweep_size`).
    """
    max_runs = check_max_runs(max_runs)  # the ceiling of --max-runs itself, first
    if not reducers:
        raise MorbenchError("--reducer names no reducer; give e.g. awls,bt-matchdc")
    refuse_repeats(reducers, "--reducer")
    for name in reducers:
        r = get_reducer(name)
        if not is_available(r):
            reason = getattr(r, "unavailable_reason", "") or "its optional dependency is missing"
            raise MorbenchError(f"reducer '{name}' is unavailable: {reason}")
    levels = [float(v) for v in nsr]
    if not levels or not all(math.isfinite(v) and v >= 0 for v in levels):
        raise MorbenchError("--nsr levels must be percentages >= 0, got "
                            f"'{','.join(f'{v:g}' for v in levels)}'")
    refuse_repeats(levels, "--nsr")
    if not seeds or (seeds.start if isinstance(seeds, range) else min(seeds)) < 0:
        raise MorbenchError(
            f"--seeds '{_seed_text(seeds)}' selects no valid seed; give N >= 1, A:B with "
            "0 <= A < B, or a list of seeds >= 0"
        )
    return check_sweep_size({"reducers": len(reducers), "noise levels": len(levels),
                             "seeds": len(seeds)}, max_runs)


def check_study(runs: int, seed: int, max_runs: int | None = None) -> int:
    """Refuse Shen's chapter-2 study (5 noise levels x 3 methods) before it runs: at least 2
    runs per level, a seed >= 0, and a size within ``max_runs``; the number of runs."""
    max_runs = check_max_runs(max_runs)
    if runs < 2:
        raise MorbenchError(f"--runs must be at least 2 (runs per noise level), got {runs}")
    if seed < 0:
        raise MorbenchError(f"--seed must be >= 0, got {seed}")
    return check_sweep_size({"runs per level": runs, "noise levels": 5, "methods": 3}, max_runs)


def _reduction_task(task: tuple[str, str, str, tuple[float, float, str], float, int]) -> dict:
    case_name, plant, reducer, (w1, w2, bname), nsr, seed = task
    case = cases_mod.get(case_name, plant=plant)
    seeded = bool(getattr(get_reducer(reducer), "seeded", False))
    options: dict[str, Any] = {}
    if seeded:
        options["seed"] = seed
        if nsr:
            options["output_nsr"] = nsr
    with single_threaded_blas():  # executor-independent results (see harness.run_task)
        row = computed_rows(case, reducer, [Band(w1, w2, bname)], options=options)[0]
    row["nsr_percent"] = nsr
    row["seed"] = seed
    if not seeded and not str(row["note"]).startswith("failed"):
        # a failed row is no reference: its note stays the reason it failed
        row["note"] = (row["note"] + "; " if row["note"] else "") + (
            "deterministic, from the plant: seed and noise do not apply (reference)")
    return row


def reduction_sweep(
    case: str,
    reducers: Sequence[str],
    nsr: Sequence[float],
    seeds: Sequence[int],
    *,
    band: str | None = None,
    plant: str | None = None,
    workers: int | None = 1,
    dask: str | None = None,
    quiet: bool = True,
    max_runs: int | None = None,
) -> pd.DataFrame:
    """One row per (reducer, noise level, seed), in that order; the inputs are checked first
    (:func:`check_reduction_sweep`)."""
    check_reduction_sweep(reducers, nsr, seeds, max_runs)
    c = cases_mod.get(case, plant=plant)
    b = c.band(band)
    tasks = [(c.name, c.default_plant, r, (b.w1, b.w2, b.name), float(level), int(s))
             for r in reducers for level in nsr for s in seeds]
    rows = map_ordered(_reduction_task, tasks, workers=workers, dask=dask, quiet=quiet,
                       desc="sweep")
    df = pd.DataFrame(rows)
    cols = ["case", "model", "band_name", "w1", "w2", "nsr_percent", "seed", "ser_f_db",
            "ser_t_db", "hinf_error", "stable", "note"]
    return df[cols]


def summarize(df: pd.DataFrame) -> pd.DataFrame:
    """Mean, standard deviation and worst SER per reducer and noise level."""
    g = df.groupby(["model", "nsr_percent"], sort=False)
    out = g.agg(
        runs=("ser_f_db", "size"),
        ser_f_mean=("ser_f_db", "mean"), ser_f_std=("ser_f_db", "std"),
        ser_f_min=("ser_f_db", "min"), ser_t_mean=("ser_t_db", "mean"),
        stable_fraction=("stable", lambda s: float(pd.Series(s, dtype=float).mean())),
    )
    return out.reset_index()
