"""The one plugin loader: objects named by ``importlib.metadata`` entry points.

A plugin family (reducers, identifiers, effects, ...) is an entry-point group; its registry
asks this module for the group's entry points and loads them here, so that every family
finds, loads and refuses plugins the same way.  A plugin that fails to load never crashes its
caller: the failure becomes a reason, a :class:`~morbench.core.errors.MorbenchError` naming
the plugin and the fix (:func:`load_entry_point`, :func:`load_named`), or a
``(name, None, reason)`` row (:func:`load_all`).  This module knows no family: the caller says
what the plugins are called and what a loaded one must be.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping
from functools import cache
from importlib.metadata import EntryPoint, entry_points
from typing import Any

from morbench.core.errors import MorbenchError, UnknownNameError

__all__ = ["entry_points_in", "load_all", "load_entry_point", "load_named"]


@cache
def entry_points_in(group: str) -> dict[str, EntryPoint]:
    """The entry points of ``group``, by name (read once per process)."""
    return {ep.name: ep for ep in entry_points(group=group)}


def load_entry_point(ep: Any, what: str, *, instantiate: bool = True) -> Any:
    """The object ``ep`` names (a class instantiated without arguments when ``instantiate``).

    ``what`` is the family's word for one plugin (``"reducer"``).  A missing dependency
    (``ImportError``) is refused as unavailable, anything else the plugin raises as a failed
    load; both as one :class:`MorbenchError`, never a traceback.
    """
    try:
        obj = ep.load()
        return obj() if instantiate and isinstance(obj, type) else obj
    except ImportError as e:
        raise MorbenchError(f"{what} '{ep.name}' is unavailable: {e}") from None
    except Exception as e:  # a broken plugin is named, never a traceback
        raise MorbenchError(
            f"{what} '{ep.name}' failed to load ({type(e).__name__}: {e}); reinstall or fix "
            "its package"
        ) from None


def load_named(name: str, eps: Mapping[str, Any], what: str, *, plural: str, article: str = "a",
               accept: Callable[[Any], bool] = lambda obj: True, instantiate: bool = True) -> Any:
    """The plugin registered as ``name`` among ``eps`` (:func:`entry_points_in`).

    An unknown name is refused (:class:`UnknownNameError`) with the registered ones (``plural``
    names them: ``"reducers"``); a loaded object that ``accept`` refuses is refused as not
    being ``article what`` (``"an identifier"``).
    """
    if name not in eps:
        raise UnknownNameError(
            f"unknown {what} '{name}'; the {plural} are {', '.join(sorted(eps)) or '(none)'}"
        )
    obj = load_entry_point(eps[name], what, instantiate=instantiate)
    if not accept(obj):
        raise MorbenchError(f"entry point '{name}' does not provide {article} {what} object")
    return obj


def load_all(eps: Mapping[str, Any], what: str, *, instantiate: bool = True,
             ) -> Iterator[tuple[str, Any, str]]:
    """Every entry point of ``eps`` loaded, in order: ``(name, object, "")``, or
    ``(name, None, reason)`` for one that failed to load (:func:`load_entry_point`)."""
    for name, ep in eps.items():
        try:
            yield name, load_entry_point(ep, what, instantiate=instantiate), ""
        except MorbenchError as e:
            yield name, None, str(e)
