"""The reducer plugin contract and registry.

A reducer is a small object with

* ``name`` (str) — what ``--reducer`` and ``morbench.reduce(..., method=name)`` call it;
* ``description`` (str) — one line;
* ``needs`` (str) — what it consumes: ``"plant"`` (a model), ``"data"`` (sampled I/O data) or
  ``"freq"`` (frequency-response samples);
* ``reduce(plant, order, *, band=None, case=None, **options)`` returning a python-control system.

Reducers are found through the entry-point group ``morbench.reducers``: the built-ins are
registered in morbench's own ``pyproject.toml``, and a third-party package registers the same way::

    [project.entry-points."morbench.reducers"]
    my-method = "my_package.module:MyReducer"

The entry point may name a class (instantiated without arguments) or an instance.
"""

from __future__ import annotations

from functools import cache
from importlib.metadata import entry_points
from typing import Any, ClassVar, Protocol, runtime_checkable

import control as ct

from .bands import Band
from .errors import MorbenchError, UnknownNameError

__all__ = [
    "ENTRY_POINT_GROUP", "Reducer", "ReducerBase", "available", "get_reducer", "is_available",
]

ENTRY_POINT_GROUP = "morbench.reducers"


@runtime_checkable
class Reducer(Protocol):
    """What the harness needs of a reducer."""

    name: str
    description: str
    needs: str

    def reduce(
        self,
        plant: ct.LTI,
        order: int,
        *,
        band: Band | None = None,
        case: Any = None,
        **options: Any,
    ) -> ct.LTI: ...


class ReducerBase:
    """Convenience base class: class attributes for the metadata, a readable repr."""

    name: ClassVar[str] = ""
    description: ClassVar[str] = ""
    needs: ClassVar[str] = "plant"
    #: True when the model depends on the band (the harness then reduces once per band).
    uses_band: ClassVar[bool] = False
    #: True for reducers that synthesize data: they take ``seed`` and ``output_nsr`` options.
    seeded: ClassVar[bool] = False
    #: Why this method can return an unstable model (written in the row of an unstable result).
    unstable_reason: ClassVar[str] = "the method does not enforce stability"

    def reject_options(self, options: dict[str, Any]) -> None:
        """Refuse options this reducer does not know, instead of silently ignoring a typo."""
        if options:
            raise MorbenchError(
                f"reducer '{self.name}' takes no option(s) {', '.join(sorted(options))}"
            )

    def reduce(
        self,
        plant: ct.LTI,
        order: int,
        *,
        band: Band | None = None,
        case: Any = None,
        **options: Any,
    ) -> ct.LTI:  # pragma: no cover - interface
        raise NotImplementedError

    def __repr__(self) -> str:
        return f"<reducer {self.name}: {self.description}>"


@cache
def _entry_points() -> dict[str, Any]:
    return {ep.name: ep for ep in entry_points(group=ENTRY_POINT_GROUP)}


def available() -> dict[str, Any]:
    """Registered reducer names mapped to their (not yet loaded) entry points."""
    return dict(_entry_points())


def is_available(reducer: Reducer) -> bool:
    """False for a plugin whose optional dependency is missing (its ``available`` attribute).

    Such a plugin still loads, lists itself with ``unavailable_reason`` (the install hint), and
    raises :class:`MorbenchError` from ``reduce``; the results grid leaves it out.
    """
    return bool(getattr(reducer, "available", True))


def get_reducer(name: str | Reducer) -> Reducer:
    """Load a reducer by its registered name (or pass an object through)."""
    if not isinstance(name, str):
        if isinstance(name, Reducer):
            return name
        raise MorbenchError(f"not a reducer: {name!r} (needs name, description, needs, reduce)")
    eps = _entry_points()
    if name not in eps:
        raise UnknownNameError(
            f"unknown reducer '{name}'; the reducers are {', '.join(sorted(eps)) or '(none)'}"
        )
    try:
        obj = eps[name].load()
    except ImportError as e:
        raise MorbenchError(f"reducer '{name}' is unavailable: {e}") from None
    obj = obj() if isinstance(obj, type) else obj
    if not isinstance(obj, Reducer):
        raise MorbenchError(f"entry point '{name}' does not provide a reducer object")
    return obj
