"""The resource limits every bench checks before it allocates: runs, samples, workers.

One place, so that ``sweep``, ``identify``, the identification case files and ``results``
refuse the same sizes with the same words:

* :data:`DEFAULT_MAX_RUNS` — the runs (fits) a Monte Carlo may have unless the user raises
  the limit (``--max-runs``); :data:`MAX_RUNS_CEILING` — the highest limit a user may set (the
  task list and the table of a run take about a kilobyte each: 10^6 runs are a gigabyte);
* :data:`MAX_CASE_SAMPLES` — the longest record an identification case may synthesize;
* :func:`worker_count` — processes asked for, capped at the cores this process may use.

:func:`check_run_count` counts from the sizes alone (a product of integers), so a billion
runs are refused before any list of seeds, runs or tasks exists.
"""

from __future__ import annotations

import numbers
import os
import warnings
from typing import Any

from morbench.core.errors import MorbenchError, MorbenchWarning

__all__ = ["DEFAULT_MAX_RUNS", "MAX_CASE_SAMPLES", "MAX_RUNS_CEILING", "available_cores",
           "check_max_runs", "check_run_count", "worker_count"]

#: Runs a Monte Carlo may have unless the user raises the limit (``--max-runs``): about an
#: hour of the slowest reducers on two cores; the default chapter-2 study has 3000, the
#: largest identification case 11,000 (200 runs x 5 levels x 11 identifiers).
DEFAULT_MAX_RUNS = 20_000

#: The highest ``--max-runs`` accepted: beyond it the task list and the table alone outgrow
#: the memory of an ordinary machine (about 1 kB per run).
MAX_RUNS_CEILING = 1_000_000

#: The longest record (samples) an identification case may synthesize: its experiment keeps
#: the record, its sensitivities and free responses (a few times N x n_theta numbers) in memory.
MAX_CASE_SAMPLES = 1_000_000


def check_max_runs(max_runs: Any, option: str = "--max-runs") -> int:
    """``max_runs`` (None: :data:`DEFAULT_MAX_RUNS`) as an int in 1..:data:`MAX_RUNS_CEILING`,
    else a :class:`MorbenchError` naming ``option``."""
    if max_runs is None:
        return DEFAULT_MAX_RUNS
    if isinstance(max_runs, bool) or not isinstance(max_runs, numbers.Integral) \
            or max_runs < 1:
        raise MorbenchError(f"{option} must be a whole number >= 1, got {max_runs!r}")
    if max_runs > MAX_RUNS_CEILING:
        raise MorbenchError(
            f"{option} {int(max_runs):,} is above the ceiling of {MAX_RUNS_CEILING:,} runs "
            "(the task list and the table alone would not fit in memory); split the work into "
            "several runs")
    return int(max_runs)


def check_run_count(factors: dict[str, int], max_runs: int | None = None, *,
                    what: str = "sweep", option: str = "--max-runs") -> int:
    """The number of runs (the product of ``factors``, e.g. {"reducers": 3, "noise levels": 2,
    "seeds": 10}); a :class:`MorbenchError` when it exceeds ``max_runs`` (None:
    :data:`DEFAULT_MAX_RUNS`).  Computed from the counts alone, before anything is built."""
    max_runs = DEFAULT_MAX_RUNS if max_runs is None else int(max_runs)
    runs = 1
    for n in factors.values():
        runs *= max(int(n), 0)
    if runs > max_runs:
        sizes = " x ".join(f"{n:,} {k}" for k, n in factors.items())
        fix = (f"ask for fewer, or raise the limit with {option} {runs}"
               if runs <= MAX_RUNS_CEILING else
               f"ask for fewer (at most {MAX_RUNS_CEILING:,} runs in one command)")
        raise MorbenchError(
            f"this {what} has {runs:,} runs ({sizes}), above the limit of {max_runs:,}; {fix}")
    return runs


def available_cores() -> int:
    """The number of cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def worker_count(workers: int | None, option: str = "--workers") -> int:
    """Processes to start for ``workers`` (None: one per core), capped at the cores: more
    processes than cores only add memory (each one imports the whole stack, ~250 MB).
    A cap is reported as a :class:`MorbenchWarning`."""
    cores = available_cores()
    if workers is None:
        return cores
    if isinstance(workers, bool) or not isinstance(workers, numbers.Integral) or workers < 1:
        raise MorbenchError(f"{option} must be at least 1, got {workers!r}")
    if workers > cores:
        warnings.warn(f"{option} {int(workers)} is more than the {cores} core(s) of this "
                      f"machine; using {cores}", MorbenchWarning, stacklevel=2)
        return cores
    return int(workers)
