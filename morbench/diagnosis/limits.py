"""The model order ``diagnose`` takes, and the refusal above it.

``diagnose`` refits every parameter of the model by output error, several times (the model as
given, one order higher with three starting poles, every catalogue effect, both holds under
``auto``), with a finite-difference Jacobian: the cost grows about as the cube of the order.
Measured on 5,000 samples with one candidate (two cores shared with five other jobs): order 4
13 s, order 10 23 s, order 20 159 s; an order-60 model did not finish in 10 minutes.  Its
coefficient form (the fits' parameterization) also loses every digit at such orders.  So
``diagnose`` refuses models above :data:`MAX_DIAGNOSE_ORDER` with the limit and the two ways
out: reduce the model first, or raise the limit (``--max-order``, ``max_order=``).
``compare`` (one exact simulation) takes any order: an order-60 model is compared in seconds.
"""

from __future__ import annotations

import numbers

from morbench.core.errors import MorbenchError

__all__ = ["MAX_DIAGNOSE_ORDER", "check_diagnose_order"]

#: Highest model order ``diagnose`` takes unless told otherwise.
MAX_DIAGNOSE_ORDER = 12


def check_diagnose_order(order: int, max_order: int | None = None) -> None:
    """Refuse a model of ``order`` states above ``max_order`` (default
    :data:`MAX_DIAGNOSE_ORDER`) with the limit, the reason and how to raise it."""
    limit = MAX_DIAGNOSE_ORDER if max_order is None else max_order
    if isinstance(limit, bool) or not isinstance(limit, numbers.Integral) or limit < 1:
        raise MorbenchError(f"--max-order must be a whole number >= 1, got {limit!r}")
    if order > limit:
        raise MorbenchError(
            f"the model has order {order}, above diagnose's limit of {limit} (every parameter "
            "is refitted several times; the cost grows as the order cubed: order 20 took "
            f"minutes): reduce the model first (morbench reduce, control.balred) or raise the "
            f"limit with --max-order {order}")
