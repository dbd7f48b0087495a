"""The comparison grid: cases x models x bands, each cell a flat row of numbers.

Rows are plain dicts so that pandas, JSON and CSV take them as they are.  A reducer that fails
on a case becomes a row with ``error`` set (and NaN scores) instead of stopping the run.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Iterable
from dataclasses import dataclass
from functools import cache
from typing import Any

import control as ct
import numpy as np

from morbench.core.bands import Band
from morbench.core.errors import MorbenchError, UnknownNameError
from morbench.core.executors import map_ordered
from morbench.core.plugins import call_reducer, case_values, check_options, get_reducer
from morbench.core.reduction_result import run_and_collect
from morbench.core.score import score_model
from morbench.core.systems import coefficients, poles, system_order
from morbench.core.threads import single_threaded_blas
from morbench.reduction.cases import Case

__all__ = [
    "ROW_FIELDS", "GridTask", "computed_rows", "grid_tasks", "published_rows", "run_grid",
    "run_task", "score_row",
]

#: Column order of result tables.
ROW_FIELDS = [
    "case",
    "plant",
    "kind",
    "model",
    "eq",
    "order",
    "band_name",
    "w1",
    "w2",
    "ser_f_db",
    "ser_t_db",
    "hinf_error",
    "hankel_bound",
    "hinf_over_bound",
    "dc_gain_error",
    "stable",
    "num",
    "den",
    "note",
]

_NAN_SCORES = {
    "ser_f_db": math.nan,
    "ser_t_db": math.nan,
    "hinf_error": math.nan,
    "hankel_bound": math.nan,
    "hinf_over_bound": math.nan,
    "dc_gain_error": math.nan,
    "stable": None,
}


@cache
def versions() -> str:
    """The versions that produced a row (morbench and the numerical stack)."""
    from importlib.metadata import PackageNotFoundError, version

    out = []
    for pkg in ("morbench", "numpy", "scipy", "control", "slycot"):
        try:
            out.append(f"{pkg} {version(pkg)}")
        except PackageNotFoundError:  # pragma: no cover
            out.append(f"{pkg} ?")
    return ", ".join(out)


def _settings(model: Any) -> str:
    """The scalar diagnostics a reducer attached to its model (``model.info``), as JSON."""
    info = getattr(model, "info", None)
    if not isinstance(info, dict):
        return ""
    keep = {k: v for k, v in info.items()
            if isinstance(v, (bool, int, float, str)) and not (isinstance(v, float)
                                                              and not math.isfinite(v))
            and "time" not in k}  # run times vary from run to run: they go to timings.csv
    return json.dumps(keep, sort_keys=True, default=str)


def _round_list(x: np.ndarray) -> list[float]:
    return [float(f"{v:.10g}") for v in np.asarray(x, dtype=float)]


def instability_note(model: ct.LTI, reducer: Any = None) -> str:
    """``""`` for a stable model, else "unstable: ..." with the poles and the method's reason."""
    p = poles(model)
    bad = p[p.real >= 0]
    if bad.size == 0:
        return ""
    why = getattr(reducer, "unstable_reason", "") or "the method does not enforce stability"
    return (f"unstable: {bad.size} pole(s) in the closed right half-plane (largest Re "
            f"{float(np.max(bad.real)):+.4g}); {why}")


def score_row(
    case: Case, model: ct.LTI, band: Band, *, kind: str, name: str, eq: str = "", note: str = ""
) -> dict[str, Any]:
    """Score one model of ``case`` in ``band`` and return a table row."""
    scores = score_model(
        case.plant,
        model,
        band=band,
        order=case.order,
        response=case.response,
        horizon=case.horizon,
    )
    num, den = coefficients(model)
    hb = scores["hankel_bound"]
    return {
        "case": case.name,
        "plant": case.default_plant,
        "kind": kind,
        "model": name,
        "eq": eq,
        "order": system_order(model),
        "band_name": band.name,
        "w1": band.w1,
        "w2": band.w2,
        **scores,
        "hinf_over_bound": scores["hinf_error"] / hb if hb > 0 else math.inf,
        "num": _round_list(num),
        "den": _round_list(den),
        "note": note,
    }


def published_rows(case: Case, bands: Iterable[Band]) -> list[dict[str, Any]]:
    """One row per published model per band."""
    rows = []
    for band in bands:
        for m in case.published.values():
            rows.append(
                score_row(
                    case,
                    m.system,
                    band,
                    kind="published",
                    name=m.name,
                    eq=m.eq,
                    note=m.note.split("\n")[0] if m.note else "",
                )
            )
    return rows


def computed_rows(
    case: Case,
    reducer_name: str,
    bands: list[Band],
    *,
    order: int | None = None,
    options: dict[str, Any] | None = None,
    models: dict[tuple[str, str, str], ct.LTI] | None = None,
) -> list[dict[str, Any]]:
    """Run one reducer on ``case`` and score it in every band.

    Band-blind reducers (``uses_band = False``) run once and are scored in each band; band-aware
    ones run once per band.  Each row has ``time_s``, the reducer's own wall time in-process.
    When ``models`` is given, the reduced systems are stored in it under
    ``(case, reducer, band_name)``.
    """
    order = case.order if order is None else order
    try:
        reducer = get_reducer(reducer_name)
    except UnknownNameError:
        raise
    except MorbenchError as e:  # a plugin that does not load is a failed row, not a stop
        if not isinstance(reducer_name, str):
            raise
        return [_failed_row(case, reducer_name, order, b, str(e), options or {}, None, 0.0)
                for b in bands]
    options = check_options(reducer, options or {})  # the one check of the user's options
    runs: list[tuple[Band | None, list[Band]]] = (
        [(b, [b]) for b in bands] if getattr(reducer, "uses_band", False) else [(None, bands)]
    )
    rows = []
    for run_band, score_bands in runs:
        band_in = run_band or score_bands[0]
        t0 = time.perf_counter()
        try:
            # the harness resolves what the reducer needs; the reducer never sees the case
            settings = {**case_values(reducer, case, band_in), **options}
            result = run_and_collect(
                lambda: call_reducer(reducer, case.plant, order, band_in, settings),  # noqa: B023
                reducer.name,
            )
            model, error = result.model, ""
            said = "; ".join(dict.fromkeys(result.warnings))  # the method's warnings, once
        except MorbenchError as e:
            model, error, said = None, str(e), ""
        except Exception as e:  # any plugin failure is a failed row: the grid always finishes
            model, error, said = None, f"{type(e).__name__}: {e}", ""
        elapsed = time.perf_counter() - t0
        for band in score_bands:
            row = None
            if model is not None:
                try:
                    note = instability_note(model, reducer)
                    if said:
                        note = f"{note}; warning: {said}" if note else f"warning: {said}"
                    row = score_row(case, model, band, kind="computed", name=reducer.name,
                                    note=note)
                except Exception as e:  # what the plugin returned cannot be scored
                    error = f"its model could not be scored: {type(e).__name__}: {e}"
            if row is None:
                rows.append(_failed_row(case, reducer.name, order, band, error, options, None,
                                        elapsed))
                continue
            if models is not None:
                models[(case.name, reducer.name, band.name)] = model
            rows.append(_row_extras(row, reducer.name, options, model, elapsed))
    return rows


def _row_extras(row: dict[str, Any], name: str, options: dict[str, Any], model: Any,
                elapsed: float) -> dict[str, Any]:
    row["reducer"] = name
    row["options"] = json.dumps(options, sort_keys=True, default=str)
    row["seed"] = options.get("seed", 0)
    row["settings"] = _settings(model)
    row["versions"] = versions()
    row["time_s"] = elapsed
    return row


def _failed_row(case: Case, name: str, order: int, band: Band, error: str,
                options: dict[str, Any], model: Any, elapsed: float) -> dict[str, Any]:
    row = {
        "case": case.name,
        "plant": case.default_plant,
        "kind": "computed",
        "model": name,
        "eq": "",
        "order": order,
        "band_name": band.name,
        "w1": band.w1,
        "w2": band.w2,
        **_NAN_SCORES,
        "num": [],
        "den": [],
        "note": f"failed: {error}",
    }
    return _row_extras(row, name, options, model, elapsed)


@dataclass(frozen=True)
class GridTask:
    """One reducer on one case over some bands: the unit the executors distribute."""

    case: str
    plant: str
    reducer: str
    bands: tuple[tuple[float, float, str], ...]
    order: int | None = None
    options: tuple[tuple[str, Any], ...] = ()


def _to_wire(sys: ct.LTI) -> tuple:
    """python-control systems do not pickle (a lambda inside); send their matrices instead."""
    s = sys if isinstance(sys, ct.StateSpace) else ct.ss(sys)
    return (s.A, s.B, s.C, s.D)


def run_task(task: GridTask) -> tuple[list[dict[str, Any]], dict[tuple[str, str, str], tuple]]:
    """Run a :class:`GridTask` (in this process or a worker); rows and the reduced models
    (as state-space matrices; :func:`run_grid` rebuilds the systems)."""
    from morbench.reduction import cases as cases_mod

    case = cases_mod.get(task.case, plant=task.plant)
    bands = [Band(w1, w2, name) for w1, w2, name in task.bands]
    models: dict[tuple[str, str, str], ct.LTI] = {}
    # one BLAS thread everywhere: the same sums in the same order whatever the executor (a
    # Dask worker runs single-threaded BLAS, a serial run would not), so tables are identical
    with single_threaded_blas():
        rows = computed_rows(case, task.reducer, bands, order=task.order,
                             options=dict(task.options), models=models)
    return rows, {k: _to_wire(m) for k, m in models.items()}


def grid_tasks(
    cases: Iterable[Case],
    reducers: Iterable[str],
    bands: dict[str, list[Band]] | None = None,
    *,
    order: int | None = None,
    options: dict[str, Any] | None = None,
) -> list[GridTask]:
    """The tasks of a grid, in table order (case, then reducer)."""
    opts = tuple(sorted((options or {}).items()))
    out = []
    reducers = list(reducers)
    for case in cases:
        bs = (bands or {}).get(case.name) or [case.band(b) for b in case.band_names]
        spec = tuple((b.w1, b.w2, b.name) for b in bs)
        out += [GridTask(case.name, case.default_plant, r, spec, order, opts) for r in reducers]
    return out


def run_grid(
    cases: Iterable[Case],
    reducers: Iterable[str],
    *,
    with_published: bool = True,
    models: dict[tuple[str, str, str], ct.LTI] | None = None,
    workers: int | None = 1,
    dask: str | None = None,
    quiet: bool = True,
) -> list[dict[str, Any]]:
    """Every band of every case: the published rows and every reducer's rows.

    ``models``, when given, collects the reduced systems (see :func:`computed_rows`).
    ``workers``/``dask`` choose the executor (:func:`morbench.core.executors.map_ordered`); the
    rows come back in the same order whichever is used.
    """
    cases = list(cases)
    results = map_ordered(run_task, grid_tasks(cases, reducers), workers=workers, dask=dask,
                          quiet=quiet, desc="reducing")
    by_case: dict[str, list[dict[str, Any]]] = {}
    for rows_, models_ in results:
        if rows_:
            by_case.setdefault(rows_[0]["case"], []).extend(rows_)
        if models is not None:
            models.update({k: ct.ss(*abcd) for k, abcd in models_.items()})
    rows: list[dict[str, Any]] = []
    for case in cases:
        if with_published:
            rows += published_rows(case, [case.band(b) for b in case.band_names])
        rows += by_case.get(case.name, [])
    return rows
