"""The top-level Python API: ``morbench.reduce``."""

from __future__ import annotations

from typing import Any

import control as ct

from .bands import Band, parse_band
from .errors import MorbenchError
from .plugins import Reducer, check_options, get_reducer
from .systems import check_plant, system_order

__all__ = ["reduce"]


def reduce(
    plant: ct.LTI,
    order: int,
    method: str | Reducer = "bt-matchdc",
    band: Band | str | tuple[float, float] | None = None,
    *,
    case: Any = None,
    **options: Any,
) -> ct.LTI:
    """Reduce ``plant`` to ``order`` states with a registered reducer.

    Parameters
    ----------
    plant : control.TransferFunction or control.StateSpace
        Stable, proper, SISO, continuous-time plant.
    order : int
        Reduced order r, ``1 <= r < n``.
    method : str or reducer
        A name from ``morbench reducers`` (e.g. ``"bt"``, ``"bt-matchdc"``) or a reducer object.
    band : Band, "W1:W2", (w1, w2), band name or None
        The frequency band of interest; named bands need ``case``.  Band-blind methods ignore it.
    case : morbench.cases.Case, optional
        Supplies named bands and per-case settings (e.g. the thesis' AWLS settings).
    **options
        Passed to the reducer.

    Examples
    --------
    >>> import morbench
    >>> h3 = morbench.cases.get("H3")
    >>> r = morbench.reduce(h3.plant, 3, "bt-matchdc")
    >>> round(float(r.dcgain()), 6)
    1.0
    """
    check_plant(plant, need_stable=False)
    n = system_order(plant)
    if not isinstance(order, int) or not 1 <= order < n:
        raise MorbenchError(
            f"order must be an integer between 1 and {n - 1} for this plant, got {order!r}"
        )
    reducer = get_reducer(method)
    options = check_options(reducer, options)
    b = parse_band(band, case) if (band is not None or case is not None) else None
    return reducer.reduce(plant, order, band=b, case=case, **options)
