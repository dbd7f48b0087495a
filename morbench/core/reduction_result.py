"""What a reducer returns: the model plus what the method knows about it.

A reducer may return a python-control system (``model.info`` optional) or a
:class:`ReductionResult`, as SciPy's ``AAA`` and pyMOR's reductors report convergence and error
bounds next to the model.  The harness and :func:`morbench.reduce` take either
(:func:`as_result`).  Warnings a method raises are :class:`morbench.core.errors.MorbenchWarning`
(issued with :func:`warnings.warn`, never silenced globally); :func:`collect_warnings` records
them on the result as well, so a table row can say them.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

import control as ct

from morbench.core.errors import MorbenchError, MorbenchWarning

__all__ = ["ReductionResult", "as_result", "collect_warnings"]


@dataclass
class ReductionResult:
    """A reduced model and what the method knows about it.

    Attributes
    ----------
    model : control.LTI
        The reduced model.
    converged : bool or None
        Whether an iterative method met its tolerance (None: not iterative).
    iterations : int or None
        Iterations (or function evaluations) the method used.
    bounds : dict
        Error bounds the method guarantees, e.g. ``{"hinf_lower": sigma_{r+1},
        "hinf_upper": 2 sum_{k>r} sigma_k}`` for balanced truncation.
    warnings : list of str
        The :class:`MorbenchWarning` messages issued while reducing.
    info : dict
        Everything else the method reports (settings used, costs, histories).  A model's own
        ``model.info`` (what the results tables' ``settings`` column shows) is kept apart.
    """

    model: ct.LTI
    converged: bool | None = None
    iterations: int | None = None
    bounds: dict[str, float] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)
    info: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not isinstance(self.model, ct.LTI):
            raise MorbenchError(
                f"a reduction result needs a python-control model, got {type(self.model).__name__}"
            )
        for k, v in self.bounds.items():
            if not isinstance(v, int | float) or math.isnan(v):
                raise MorbenchError(f"bound {k} must be a number, got {v!r}")


def as_result(out: Any) -> ReductionResult:
    """What a reducer returned, as a :class:`ReductionResult` (a bare model is wrapped, its
    ``info`` read for ``converged`` and ``iterations``)."""
    if isinstance(out, ReductionResult):
        return out
    if not isinstance(out, ct.LTI):
        raise MorbenchError(
            f"a reducer must return a python-control system or a ReductionResult, got "
            f"{type(out).__name__}"
        )
    info = getattr(out, "info", None)
    info = info if isinstance(info, dict) else {}
    conv = info.get("converged")
    its = info.get("iterations", info.get("nfev"))
    return ReductionResult(
        out,
        converged=bool(conv) if isinstance(conv, bool | int) else None,
        iterations=int(its) if isinstance(its, int) and not isinstance(its, bool) else None,
        info=info,
    )


@contextmanager
def collect_warnings(into: list[str]) -> Iterator[None]:
    """Record the :class:`MorbenchWarning` messages issued inside the block in ``into`` and
    re-issue them, so callers still see (or filter) them as usual."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", MorbenchWarning)
        yield
    for w in caught:
        if issubclass(w.category, MorbenchWarning):
            into.append(str(w.message))
        warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)


def run_and_collect(fn: Callable[[], Any], source: str = "") -> ReductionResult:
    """Call ``fn`` (a reducer call) and return its result with the warnings it issued.

    A result that says ``converged=False`` while its method issued no warning (a reducer that
    records its solver's status in ``model.info`` and says nothing) gets one
    :class:`MorbenchWarning` here, naming ``source`` (the reducer): non-convergence is never
    silent.
    """
    seen: list[str] = []
    with collect_warnings(seen):
        res = as_result(fn())
    for msg in seen:
        if msg not in res.warnings:
            res.warnings.append(msg)
    if res.converged is False and not res.warnings:
        its = f" after {res.iterations} iteration(s)" if res.iterations is not None else ""
        msg = (f"{source or 'the reducer'}: its iteration did not converge{its}; the model is "
               "the last iterate (see its settings for the solver's status)")
        warnings.warn(msg, MorbenchWarning, stacklevel=2)
        res.warnings.append(msg)
    return res
