"""Balanced truncation and balanced residualization (Moore 1981; Shen's "B-R" rows).

Thin plugins over python-control's :func:`control.balred`, which calls SLICOT: AB09AD
(square-root balanced truncation) and AB09ND (singular-perturbation balanced approximation,
i.e. balanced residualization, MATLAB's ``modred(..., 'MatchDC')``, which is what the thesis'
``MODRED`` printed).
"""

from __future__ import annotations

from typing import Any, ClassVar

import control as ct

from morbench.bands import Band
from morbench.errors import MorbenchError
from morbench.plugins import Option, ReducerBase
from morbench.systems import as_ss, check_order, check_plant, is_stable, poles


def _balred(plant: ct.LTI, order: int, method: str, allow_unstable: bool) -> ct.StateSpace:
    check_plant(plant, need_stable=False)
    if not is_stable(plant) and not allow_unstable:
        p = poles(plant)
        raise MorbenchError(
            f"the plant has {int((p.real >= 0).sum())} unstable pole(s); balanced reduction "
            "needs a stable plant. Pass allow_unstable=True to keep the unstable part exactly "
            "and reduce the stable part (SLICOT's stable/unstable split)"
        )
    order = check_order(plant, order)
    sys = as_ss(plant)
    try:
        red = ct.balred(sys, order, method=method)
    except ValueError as e:  # SLICOT refuses, e.g. a non-minimal order request
        raise MorbenchError(f"balanced reduction to order {order} failed: {e}") from None
    if red.nstates != order:
        raise MorbenchError(
            f"balanced reduction returned {red.nstates} states instead of {order}: "
            "the plant's Hankel singular values vanish beyond that order (non-minimal plant)"
        )
    return red


class _Balanced(ReducerBase):
    """Shared by truncation and residualization: one option, one call into SLICOT."""

    needs = "plant"
    option_spec = {"allow_unstable": Option("bool", help="reduce the stable part only")}
    _method: ClassVar[str] = "truncate"

    def reduce(
        self,
        plant: ct.LTI,
        order: int,
        *,
        band: Band | None = None,
        case: Any = None,
        allow_unstable: bool = False,
        **options: Any,
    ) -> ct.StateSpace:
        self.reject_options(options)
        return _balred(plant, order, self._method, allow_unstable)


class BalancedTruncation(_Balanced):
    """Square-root balanced truncation: keeps the ``order`` largest Hankel singular values.

    Error bound: ``sigma_{r+1} <= ||G - Gr||_inf <= 2 * sum_{k>r} sigma_k``.
    """

    name = "bt"
    description = "balanced truncation (SLICOT AB09AD via python-control balred)"
    _method = "truncate"


class BalancedResidualization(_Balanced):
    """Balanced residualization (singular perturbation): matches the DC gain exactly.

    The thesis' B-R models are this method: MATLAB ``modred`` defaults to ``'MatchDC'``.
    Same error bound as truncation; exact at s = 0 instead of s = inf.
    """

    name = "bt-matchdc"
    description = "balanced residualization, DC gain matched (SLICOT AB09ND; MATLAB modred MatchDC)"
    _method = "matchdc"
