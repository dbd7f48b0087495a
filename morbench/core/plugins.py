"""The reducer plugin contract and registry.

A reducer is a small object with

* ``name`` (str) — what ``--reducer`` and ``morbench.reduce(..., method=name)`` call it;
* ``description`` (str) — one line;
* ``needs`` (str) — what it consumes: ``"plant"`` (a model), ``"data"`` (sampled I/O data) or
  ``"freq"`` (frequency-response samples);
* ``reduce(plant, order, band=None, settings=None)`` returning a python-control system (or a
  :class:`morbench.core.reduction_result.ReductionResult`).  ``band`` is a
  :class:`morbench.core.bands.Band` (or
  None), ``settings`` a plain dict: the reducer's checked ``-o`` options over the values of the
  case it declared in ``case_settings``.  A reducer never sees the case itself.

The harness and :func:`morbench.reduce` resolve both with :func:`resolve_settings` (the one
place options are checked) and call the reducer with :func:`call_reducer`.  Calling a
:class:`ReducerBase` subclass directly with keyword options (``reduce(plant, r, band=b,
tol=1e-3)``, optionally ``case=...``) resolves them the same way first.

Reducers are found through the entry-point group ``morbench.reducers``: the built-ins are
registered in morbench's own ``pyproject.toml``, and a third-party package registers the same way::

    [project.entry-points."morbench.reducers"]
    my-method = "my_package.module:MyReducer"

The entry point may name a class (instantiated without arguments) or an instance.
"""

from __future__ import annotations

import functools
import inspect
import math
import numbers
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar, Protocol, runtime_checkable

import control as ct
import numpy as np

from morbench.core.bands import Band
from morbench.core.entrypoints import entry_points_in, load_named
from morbench.core.errors import MorbenchError

__all__ = [
    "CASE_FACTS", "ENTRY_POINT_GROUP", "Option", "Reducer", "ReducerBase", "available",
    "call_reducer", "case_values", "check_options", "get_reducer", "grid_reducers",
    "is_available", "reduce_with", "resolve_settings",
]

ENTRY_POINT_GROUP = "morbench.reducers"


@runtime_checkable
class Reducer(Protocol):
    """What the harness needs of a reducer."""

    name: str
    description: str
    needs: str

    def reduce(
        self, plant: ct.LTI, order: int, band: Band | None = None,
        settings: Mapping[str, Any] | None = None,
    ) -> Any: ...


@dataclass(frozen=True)
class Option:
    """One ``-o KEY=VALUE`` option of a reducer: its type and range, checked before a run.

    ``kind`` is ``"int"``, ``"float"``, ``"bool"``, ``"str"`` or ``"any"`` (objects such as
    start models, checked by the reducer itself).  ``lo``/``hi`` bound numbers (``lo_strict``:
    ``> lo``); ``hi`` also keeps sizes (sample or point counts) from exhausting memory.
    ``choices`` restricts strings; ``nullable`` admits ``None`` (the reducer's "automatic").
    """

    kind: str
    lo: float | None = None
    hi: float | None = None
    lo_strict: bool = False
    choices: tuple[str, ...] = ()
    nullable: bool = False
    help: str = ""

    def _want(self) -> str:
        if self.kind == "bool":
            return "true or false"
        if self.kind == "str":
            return "one of " + ", ".join(repr(c) for c in self.choices) if self.choices \
                else "a string"
        what = "an integer" if self.kind == "int" else "a number"
        def num(x: float) -> str:
            return str(int(x)) if self.kind == "int" else f"{x:g}"

        rng = []
        if self.lo is not None:
            rng.append(f"{'>' if self.lo_strict else '>='} {num(self.lo)}")
        if self.hi is not None:
            rng.append(f"<= {num(self.hi)}")
        return what + (" " + " and ".join(rng) if rng else "")

    def check(self, name: str, value: Any) -> Any:
        """The value, coerced (``2.0`` -> ``2`` for an integer), or a :class:`MorbenchError`."""
        if value is None and (self.nullable or self.kind == "any"):
            return None
        if self.kind == "any":
            return value
        bad = MorbenchError(f"option {name} must be {self._want()}, got {value!r}")
        if self.kind == "bool":
            if not isinstance(value, bool | np.bool_):
                raise bad
            return bool(value)
        if self.kind == "str":
            if not isinstance(value, str) or (self.choices and value not in self.choices):
                raise bad
            return value
        if isinstance(value, bool | np.bool_) or not isinstance(value, numbers.Real) \
                or not math.isfinite(value):
            raise bad
        if self.kind == "int":
            if not float(value).is_integer():
                raise bad
            value = int(value)
        else:
            value = float(value)
        if self.lo is not None and (value <= self.lo if self.lo_strict else value < self.lo):
            raise bad
        if self.hi is not None and value > self.hi:
            raise bad
        return value


def check_options(reducer: Any, options: dict[str, Any]) -> dict[str, Any]:
    """Check ``options`` against ``reducer.option_spec`` and return a checked copy.

    Unknown names are refused with the list of known ones; a reducer without an
    ``option_spec`` (a third-party plugin that checks its own) gets the options unchanged.
    The caller's dict is never modified.
    """
    spec: dict[str, Option] = getattr(reducer, "option_spec", None) or {}
    options = dict(options)
    if not spec:
        return options
    unknown = sorted(set(options) - set(spec))
    if unknown:
        raise MorbenchError(_unknown_message(reducer, unknown, spec))
    return {k: spec[k].check(k, v) for k, v in options.items()}


def _unknown_message(reducer: Any, unknown: list[str], spec: dict[str, Option]) -> str:
    name = getattr(reducer, "name", "?")
    known = ", ".join(sorted(spec)) if spec else "none"
    return (f"reducer '{name}' takes no option(s) {', '.join(unknown)}; its options: {known} "
            "(`morbench reducers` lists them)")


class ReducerBase:
    """Convenience base class: class attributes for the metadata, a readable repr.

    ``option_spec`` declares the ``-o`` options (:class:`Option` per name); the harness and
    :func:`morbench.reduce` check them once with :func:`resolve_settings` before calling
    ``reduce(plant, order, band, settings)``, and ``option_names`` lists them (``morbench
    reducers``).  ``case_settings`` names what the reducer takes from a case (see
    :data:`CASE_FACTS`); those values arrive in ``settings`` under the same names, below the
    user's options.
    """

    name: ClassVar[str] = ""
    description: ClassVar[str] = ""
    needs: ClassVar[str] = "plant"
    #: True when the model depends on the band (the harness then reduces once per band).
    uses_band: ClassVar[bool] = False
    #: True for reducers that synthesize data: they take ``seed`` and ``output_nsr`` options.
    seeded: ClassVar[bool] = False
    #: Why this method can return an unstable model (written in the row of an unstable result).
    unstable_reason: ClassVar[str] = "the method does not enforce stability"
    #: The ``-o`` options: name -> :class:`Option`.
    option_spec: ClassVar[dict[str, Option]] = {}
    #: Their names, sorted (set for each subclass from ``option_spec``).
    option_names: ClassVar[tuple[str, ...]] = ()
    #: What this reducer takes from a case: names of :data:`CASE_FACTS` or of case-file tables.
    case_settings: ClassVar[tuple[str, ...]] = ()

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        cls.option_names = tuple(sorted(cls.option_spec))
        impl = cls.__dict__.get("reduce")
        if impl is not None and _takes_settings(impl) and not hasattr(impl, "__wrapped__"):
            cls.reduce = _accepting_options(impl)  # type: ignore[method-assign]

    def reject_options(self, options: dict[str, Any]) -> None:
        """Refuse options this reducer does not know, instead of silently ignoring a typo."""
        if options:
            raise MorbenchError(_unknown_message(self, sorted(options), self.option_spec))

    def reduce(
        self, plant: ct.LTI, order: int, band: Band | None = None,
        settings: Mapping[str, Any] | None = None,
    ) -> Any:  # pragma: no cover - interface
        raise NotImplementedError

    def __repr__(self) -> str:
        return f"<reducer {self.name}: {self.description}>"


def _takes_settings(fn: Any) -> bool:
    try:
        return "settings" in inspect.signature(fn).parameters
    except (TypeError, ValueError):  # pragma: no cover - builtins
        return False


def _accepting_options(impl: Any) -> Any:
    """Let ``reduce`` also be called the old way, with keyword options (and a case): they are
    resolved by :func:`resolve_settings` exactly as the harness does, then ``impl`` runs and
    its model is returned (``morbench.reduce(..., return_result=True)`` gives the full
    :class:`morbench.core.reduction_result.ReductionResult`)."""

    @functools.wraps(impl)
    def reduce(self: Any, plant: ct.LTI, order: int, band: Any = None,
               settings: Mapping[str, Any] | None = None, *, case: Any = None,
               **options: Any) -> Any:
        if settings is not None and (options or case is not None):
            raise MorbenchError("pass either settings or keyword options (and case), not both")
        if settings is None:  # the old way: the model, as before (result objects unwrapped)
            from morbench.core.reduction_result import as_result

            b = band_for(self, band, case)
            out = impl(self, plant, order, b, resolve_settings(self, options, case=case, band=b))
            return as_result(out).model
        return impl(self, plant, order, band, dict(settings))

    return reduce


#: What a case can give a reducer that names it in ``case_settings`` (besides any table of the
#: case file, e.g. ``"mffm"`` for ``[mffm]``; ``"awls"`` gives the band's ``[awls.<band>]``
#: settings, a :class:`morbench.cases.RecordSettings`, when the band is one of them):
#: ``response`` and ``horizon`` (the case's time response and T_s), ``published_models``
#: (``(name, system)`` pairs) and ``start_settings`` (reducer name -> the case values of that
#: reducer, for methods that start from other reducers).
CASE_FACTS = ("response", "horizon", "published_models", "start_settings")


def case_values(reducer: Any, case: Any, band: Band | None, *, _nested: bool = False
                ) -> dict[str, Any]:
    """The values of ``case`` that ``reducer`` declares in ``case_settings``, for ``band``."""
    out: dict[str, Any] = {}
    if case is None:
        return out
    for key in getattr(reducer, "case_settings", ()) or ():
        if key in ("response", "horizon"):
            out[key] = getattr(case, key)
        elif key == "published_models":
            out[key] = tuple((m.name, m.system) for m in case.published.values())
        elif key == "start_settings":
            if not _nested:  # one level: a start's own starts get no case values
                out[key] = {n: case_values(r, case, band, _nested=True)
                            for n, r in _loadable().items() if r is not reducer}
        else:
            value = case.settings_table(key, band.name if band is not None else None)
            if value is not None:
                out[key] = value
    return out


def _loadable() -> dict[str, Any]:
    out = {}
    for n in available():
        try:
            out[n] = get_reducer(n)
        except MorbenchError:
            continue
    return out


def band_for(reducer: Any, band: Any, case: Any) -> Band | None:
    """The band a call means: a name or ``W1:W2`` parsed (names need the case), ``None`` with
    a case the case's default band, else ``None`` (a band-aware reducer then asks for one)."""
    from morbench.core.bands import parse_band

    if band is None and case is None:
        return None
    return parse_band(band, case)


def resolve_settings(reducer: Any, options: Mapping[str, Any], *, case: Any = None,
                     band: Band | None = None) -> dict[str, Any]:
    """What ``reducer`` gets as ``settings``: the case's values it declared (for ``band``),
    overridden by ``options`` checked against its ``option_spec`` (the one check).

    The caller's ``options`` are never modified.
    """
    checked = check_options(reducer, dict(options))
    return {**case_values(reducer, case, band), **checked}


def call_reducer(reducer: Any, plant: ct.LTI, order: int, band: Band | None,
                 settings: Mapping[str, Any]) -> Any:
    """Run ``reducer`` with resolved ``settings``; what it returned (model or result object).

    A third-party reducer written for the old keyword protocol (``reduce(plant, order, *,
    band=None, **options)``, no ``settings`` parameter) gets the user's options as keywords
    and no case values.
    """
    if _takes_settings(reducer.reduce):
        return reducer.reduce(plant, order, band, dict(settings))
    case_keys = set(getattr(reducer, "case_settings", ()) or ())
    return reducer.reduce(plant, order, band=band,
                          **{k: v for k, v in settings.items() if k not in case_keys})


def _entry_points() -> dict[str, Any]:
    return entry_points_in(ENTRY_POINT_GROUP)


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
    return load_named(name, _entry_points(), "reducer", plural="reducers",
                      accept=lambda obj: isinstance(obj, Reducer))


def grid_reducers() -> list[str]:
    """The reducers a results grid runs, sorted: every registered one that is available.

    A plugin that fails to load stays in (the grid writes its failed rows with the reason);
    one that loads and says ``available = False`` (a missing optional dependency) is left out.
    """
    out = []
    for n in available():
        try:
            if not is_available(get_reducer(n)):
                continue
        except MorbenchError:
            pass
        out.append(n)
    return sorted(out)


def reduce_with(name: str, plant: ct.LTI, order: int, band: Band | None,
                settings: Mapping[str, Any] | None = None) -> ct.LTI:
    """The model of registered reducer ``name`` (for methods that start from another one,
    e.g. ``oracle`` and ``timefit``), called with ``settings`` as given (the case values the
    harness resolved for it, see ``start_settings`` in :data:`CASE_FACTS`)."""
    from morbench.core.reduction_result import as_result

    reducer = get_reducer(name)
    if not is_available(reducer):
        raise MorbenchError(f"reducer '{name}' is unavailable: "
                            f"{getattr(reducer, 'unavailable_reason', '')}")
    return as_result(call_reducer(reducer, plant, order, band, dict(settings or {}))).model
