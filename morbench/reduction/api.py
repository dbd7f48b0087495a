"""The top-level Python API: ``morbench.reduce``."""

from __future__ import annotations

from typing import Any

import control as ct
import numpy as np

from morbench.core.bands import Band
from morbench.core.errors import MorbenchError
from morbench.core.mimo_score import check_mimo_plant, is_mimo
from morbench.core.plants import as_plant
from morbench.core.plugins import Reducer, band_for, call_reducer, get_reducer, resolve_settings
from morbench.core.reduction_result import ReductionResult, run_and_collect
from morbench.core.systems import check_plant, system_order

__all__ = ["reduce"]


def reduce(
    plant: ct.LTI,
    order: int,
    method: str | Reducer = "bt-matchdc",
    band: Band | str | tuple[float, float] | None = None,
    *,
    case: Any = None,
    return_result: bool = False,
    **options: Any,
) -> ct.LTI | ReductionResult:
    """Reduce ``plant`` to ``order`` states with a registered reducer.

    Parameters
    ----------
    plant : control system, SparsePlant, pyMOR LTIModel, (A, B, C[, D[, E]]) or callable
        Stable, proper, continuous-time plant: dense (python-control; p x m for a reducer
        that declares ``mimo = True``), sparse
        (:class:`morbench.plants.SparsePlant`, a pyMOR ``LTIModel`` or a tuple of
        ``scipy.sparse`` matrices; reducers that sample the frequency response never
        densify it) or a frequency-response callable ``H(w)``.
    order : int
        Reduced order r, ``1 <= r < n``.
    method : str or reducer
        A name from ``morbench reducers`` (e.g. ``"bt"``, ``"bt-matchdc"``) or a reducer object.
    band : Band, "W1:W2", (w1, w2), band name or None
        The frequency band of interest; named bands need ``case``.  Band-blind methods ignore it.
    case : morbench.cases.Case, optional
        Supplies named bands and the per-case values the reducer declares (e.g. the thesis'
        AWLS settings); resolved here exactly as the results grid does, the reducer never sees
        the case.
    return_result : bool
        Return the :class:`morbench.core.reduction_result.ReductionResult` (model, converged,
        iterations,
        bounds, warnings) instead of the model alone.
    **options
        The reducer's options, checked once against its ``option_spec``.

    Examples
    --------
    >>> import morbench
    >>> h3 = morbench.cases.get("H3")
    >>> r = morbench.reduce(h3.plant, 3, "bt-matchdc")
    >>> round(float(r.dcgain()), 6)
    1.0
    """
    plant = as_plant(plant)
    if is_mimo(plant):  # the reducers with ``mimo = True`` take it; the others refuse
        reducer0 = get_reducer(method)
        if not getattr(reducer0, "mimo", False):
            raise MorbenchError(
                f"{reducer0.name} reduces SISO plants only; this plant is {plant.noutputs} x "
                f"{plant.ninputs}: use bt, bt-matchdc, flbt, flbt-matchdc, hankel or irka (pyMOR)")
        check_mimo_plant(plant)
    else:
        check_plant(plant, need_stable=False)
    n = system_order(plant)
    if isinstance(order, bool) or not isinstance(order, int | np.integer) or not 1 <= order < n:
        raise MorbenchError(
            f"order must be an integer between 1 and {n - 1} for this plant, got {order!r}"
        )
    order = int(order)
    reducer = get_reducer(method)
    b = band_for(reducer, band, case)
    settings = resolve_settings(reducer, options, case=case, band=b)
    result = run_and_collect(lambda: call_reducer(reducer, plant, order, b, settings),
                             reducer.name)
    return result if return_result else result.model
