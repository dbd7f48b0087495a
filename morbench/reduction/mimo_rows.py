"""Rows for a matrix case with several ports (iss, cdplayer): every reducer gets a row.

A reducer that declares ``mimo = True`` (``bt``, ``bt-matchdc``, ``flbt``, ``flbt-matchdc``,
``hankel``) reduces the plant and is
scored by :mod:`morbench.core.mimo_score` (exact H-inf and H2 errors, band SER over all channels
and of the worst channel, the Hankel bounds); every other registered reducer gets a row whose
note says ``SISO only`` (or ``unavailable`` / ``failed``) with the reason, so a table of the
collection always lists every method.  On a 1 x 1 matrix case every reducer runs, through the
same scores.
"""

from __future__ import annotations

import math
import time
from functools import lru_cache
from typing import Any

import numpy as np

from morbench.core.bands import Band
from morbench.core.errors import MorbenchError
from morbench.core.mimo_score import (
    h2_error,
    hankel_bounds,
    hankel_singular_values_mimo,
    hinf_error_mimo,
    ser_f_channels,
    ser_f_mimo,
)
from morbench.core.plugins import available, call_reducer, get_reducer, is_available
from morbench.core.reduction_result import run_and_collect
from morbench.reduction.harness import instability_note
from morbench.reduction.matrixcase import MatrixCase, data_folder

__all__ = ["DESCRIPTOR_REFUSAL", "MIMO_ROW_FIELDS", "NUMERICAL_ERRORS", "SISO_REASONS",
           "TABLE_SETTINGS", "mimo_rows"]

#: the note of every row of a descriptor case (singular E: mna1, mna5)
DESCRIPTOR_REFUSAL = (
    "refused: a descriptor plant with a singular E (a DAE); morbench's reducers and scores need "
    "a standard (A, B, C, D) form. Of pyMOR's reductors, IRKAReductor reduced mna1 and "
    "BTReductor failed on it (E singular); see docs/slicot.md")

#: column order of the rows
MIMO_ROW_FIELDS = ["case", "reducer", "order", "band_name", "w1", "w2", "hinf_error",
                   "h2_error", "ser_f_db", "ser_f_worst_channel_db", "hankel_lower",
                   "bt_upper", "hinf_over_bound", "stable", "time_s", "note"]


def _blank(case: MatrixCase, name: str, order: int, band: Band, note: str) -> dict[str, Any]:
    row: dict[str, Any] = dict.fromkeys(MIMO_ROW_FIELDS, math.nan)
    row.update(case=case.name, reducer=name, order=order, band_name=band.name, w1=band.w1,
               w2=band.w2, stable=None, time_s=0.0, note=note)
    return row


#: why a SISO-only method has no p x m form here (the ``SISO only`` rows of cdplayer and iss)
SISO_REASONS = {
    "awls": "fits one modulated input-output record; Shen's common-denominator form "
            "(chapter 5) exists for identification (morbench fit), not as a reducer",
    "wls": "fits one modulated input-output record (Shen Algorithm 1)",
    "ls": "fits one modulated input-output record",
    "mffm": "modulating functions of one scalar response",
    "ffpade": "matches scalar Taylor coefficients (time moments)",
    "aaa": "a scalar barycentric form",
    "oracle": "the SER_f optimum of one scalar response",
    "timefit": "the ISE of one scalar impulse or step response",
    "vf": "pyMOR's vector fitting takes p x m samples, but the plugin samples a scalar response",
    "loewner": "pyMOR's Loewner reductor takes p x m samples, but the plugin samples a scalar "
               "response",
}
#: settings of the collection's rows: the oracle starts from the reducers that take seconds
#: (its default, every registered reducer, reruns mffm, irka, vf, loewner and timefit inside
#: each of its runs: minutes per order on beam), plus its 12 seeded random starts
TABLE_SETTINGS: dict[str, dict[str, Any]] = {
    "oracle": {"starts": ("bt", "bt-matchdc", "ffpade", "flbt", "hankel", "aaa", "awls")},
}
#: the exceptions of a numerical library that a table turns into a failed row (MemoryError:
#: mffm on heat's full band asks numpy for a 200 x 10,368,001 complex record, 30.9 GiB)
NUMERICAL_ERRORS = (MorbenchError, np.linalg.LinAlgError, ValueError, ArithmeticError,
                    MemoryError)


def _refusal(name: str, siso: bool = False) -> str | None:
    """Why ``name`` cannot reduce the plant (MIMO unless ``siso``), or None when it can."""
    try:
        reducer = get_reducer(name)
    except MorbenchError as e:
        return f"failed: {e}"
    if not is_available(reducer):
        return f"unavailable: {getattr(reducer, 'unavailable_reason', '') or 'not installed'}"
    if not siso and not getattr(reducer, "mimo", False):
        why = SISO_REASONS.get(name, "its plugin does not declare mimo = True")
        return f"SISO only: {name} reduces single-input single-output plants ({why})"
    return None


def _settings(reducer: Any, case: MatrixCase) -> dict[str, Any]:
    """The case values a reducer declares that a matrix case carries (the horizon), and the
    table's own settings (:data:`TABLE_SETTINGS`)."""
    keys = getattr(reducer, "case_settings", ()) or ()
    out = {"horizon": case.horizon} if "horizon" in keys and case.horizon else {}
    return {**out, **TABLE_SETTINGS.get(reducer.name, {})}


def _scored(case: MatrixCase, name: str, plant: Any, model: Any, order: int, band: Band,
            hsv: np.ndarray, elapsed: float, note: str) -> dict[str, Any]:
    lower, upper = hankel_bounds(hsv, order)
    hinf = hinf_error_mimo(plant, model)
    row = _blank(case, name, order, band, note)
    row.update(hinf_error=hinf, h2_error=h2_error(plant, model),
               ser_f_db=ser_f_mimo(plant, model, band),
               ser_f_worst_channel_db=float(np.min(ser_f_channels(plant, model, band))),
               hankel_lower=lower, bt_upper=upper,
               hinf_over_bound=hinf / lower if lower > 0 else math.inf,
               stable=math.isfinite(hinf), time_s=elapsed)
    return row


def _plant_and_hsv(case: MatrixCase) -> tuple[Any, np.ndarray]:
    """The dense plant and its Hankel singular values, once per case, data folder and process
    (a table asks for them once per reducer)."""
    return _cached_plant_and_hsv(case, str(data_folder()))


@lru_cache(maxsize=8)
def _cached_plant_and_hsv(case: MatrixCase, folder: str) -> tuple[Any, np.ndarray]:
    plant = case.load().statespace()
    return plant, hankel_singular_values_mimo(plant)


def mimo_rows(case: MatrixCase, reducers: list[str] | None = None,
              orders: list[int] | None = None, bands: list[str] | None = None,
              models: dict[tuple[str, int, str], Any] | None = None
              ) -> list[dict[str, Any]]:
    """One row per reducer, order and band of ``case`` (default: every registered reducer,
    the case's orders and its default band).  A reducer that fails is a row with the reason;
    on a descriptor case every row is :data:`DESCRIPTOR_REFUSAL`.  On a 1 x 1 case every
    reducer runs (the SISO-only ones too).  ``models``, when given, receives each reduced
    model under ``(reducer, order, band name)`` (the band it was reduced for, the first band
    for a band-blind reducer)."""
    names = list(available()) if reducers is None else list(reducers)
    chosen = [case.band(b) for b in (bands or [case.default_band])]
    if case.descriptor:
        return [_blank(case, name, order, b, DESCRIPTOR_REFUSAL) for name in names
                for order in orders or case.orders for b in chosen]
    plant, hsv = _plant_and_hsv(case)
    siso = plant.ninputs == plant.noutputs == 1
    rows: list[dict[str, Any]] = []
    for name in names:
        why = _refusal(name, siso)
        for order in orders or case.orders:
            if why is not None:
                rows += [_blank(case, name, order, b, why) for b in chosen]
                continue
            rows += _reduced_rows(case, name, plant, order, chosen, hsv, models)
    return rows


def _reduced_rows(case: MatrixCase, name: str, plant: Any, order: int, chosen: list[Band],
                  hsv: np.ndarray, models: dict[tuple[str, int, str], Any] | None = None
                  ) -> list[dict[str, Any]]:
    """A band-aware reducer (``uses_band``) runs once per band, any other once for all."""
    reducer = get_reducer(name)
    runs = ([(b, [b]) for b in chosen] if getattr(reducer, "uses_band", False)
            else [(chosen[0], chosen)])
    settings = _settings(reducer, case)
    rows: list[dict[str, Any]] = []
    for run_band, score_bands in runs:
        t0 = time.perf_counter()
        try:
            result = run_and_collect(
                lambda b=run_band: call_reducer(reducer, plant, order, b, settings), name)
        except NUMERICAL_ERRORS as e:
            why = str(e) if isinstance(e, MorbenchError) else f"{type(e).__name__}: {e}"
            rows += [_blank(case, name, order, b, f"failed: {why}") for b in score_bands]
            continue
        if models is not None:
            models[(name, order, run_band.name)] = result.model
        elapsed = time.perf_counter() - t0
        said = "; ".join(dict.fromkeys(result.warnings))
        note = "; ".join(x for x in (instability_note(result.model, reducer),
                                     f"warning: {said}" if said else "") if x)
        for b in score_bands:
            try:
                rows.append(_scored(case, name, plant, result.model, order, b, hsv, elapsed,
                                    note))
            except NUMERICAL_ERRORS as e:
                rows.append(_blank(case, name, order, b, f"failed: scoring the model: "
                                   f"{type(e).__name__}: {e}"))
    return rows
