"""The effects catalogue: one class per physical effect a linear model may be missing.

Each effect owns its behaviour (:class:`~morbench.diagnosis.effects.base.Effect`): parameters
and bounds, its place in the signal path, how it acts there, its evidence test and its
applicability rule.  The built-in effects live one family per module (``dynamics``: delay, lag,
resonance; ``static``: offset, saturation, deadzone; ``stiffness``: quadratic and cubic
restoring force; ``maps``: a monotone piecewise-linear input map of unknown shape); the
registry below is one line per effect.  Effects from other packages plug in through the
entry-point group ``morbench.effects`` (``name = "package.module:Class"``; the class's
``kind`` must equal the entry-point name); a plugin that fails to load is skipped with a
:class:`~morbench.core.errors.MorbenchWarning`.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping
from typing import Any

from morbench.core.entrypoints import entry_points_in, load_all
from morbench.core.errors import MorbenchError, MorbenchWarning

from .backlash import Backlash
from .base import PLACES, Effect, mechanical, positive
from .dynamics import Delay, Lag, Resonance, SensorLag
from .friction import CoulombFriction
from .maps import Hammerstein, Wiener
from .overflow import Overflow
from .sqrt_outflow import SqrtOutflow
from .static import Deadzone, Offset, Saturation
from .stiffness import CubicStiffness, QuadraticStiffness

__all__ = ["CATALOGUE", "ENTRY_POINT_GROUP", "PLACES", "Effect", "effect_from_spec",
           "mechanical", "parse_add", "parse_adds", "path_key", "positive", "register"]

ENTRY_POINT_GROUP = "morbench.effects"

#: kind -> class; the order is the order in which candidates are listed and tried
CATALOGUE: dict[str, type[Effect]] = {}


def register(cls: type[Effect]) -> type[Effect]:
    """Add an effect class to :data:`CATALOGUE` (refuses a kind that is taken)."""
    if not (isinstance(cls, type) and issubclass(cls, Effect)) or not cls.kind:
        raise MorbenchError(f"{cls!r} is not an Effect subclass with a kind")
    if cls.place not in PLACES:
        raise MorbenchError(f"effect '{cls.kind}': place '{cls.place}' is not one of {PLACES}")
    if cls.kind in CATALOGUE and CATALOGUE[cls.kind] is not cls:
        raise MorbenchError(f"effect kind '{cls.kind}' is registered twice")
    CATALOGUE[cls.kind] = cls
    return cls


# --- the registry: one line per built-in effect ----------------------------------------------
register(Delay)
register(Lag)
register(Resonance)
register(Offset)
register(Saturation)
register(Deadzone)
register(CubicStiffness)
register(QuadraticStiffness)
register(Hammerstein)
register(SensorLag)
register(CoulombFriction)
register(Wiener)
register(Backlash)
register(SqrtOutflow)
register(Overflow)


def _load_plugins() -> None:
    eps = entry_points_in(ENTRY_POINT_GROUP)
    new = {name: ep for name, ep in eps.items() if name not in CATALOGUE}
    for name, cls, reason in load_all(new, "effect plugin", instantiate=False):
        if not reason:
            try:
                if getattr(cls, "kind", None) != name:
                    raise MorbenchError(f"its class's kind is {getattr(cls, 'kind', None)!r}")
                register(cls)
            except Exception as e:  # a class that does not register is a reason too
                reason = str(e)
        if reason:  # a broken plugin must not stop the catalogue
            warnings.warn(f"effect plugin '{name}' ({eps[name].value}) skipped: {reason}",
                          MorbenchWarning, stacklevel=2)


_load_plugins()


def path_key(e: Effect | type[Effect]) -> tuple[int, int, str]:
    """Sort key: the signal-path order (:data:`PLACES`, then the effect's rank)."""
    return (PLACES.index(e.place), e.rank, e.kind)


def effect_from_spec(spec: Any) -> Effect:
    """``{"kind": "delay", "params": {"tau": 0.1}}`` -> an :class:`Effect`."""
    if not isinstance(spec, Mapping) or "kind" not in spec:
        raise MorbenchError(
            f"an effect must be an object {{'kind': ..., 'params': {{...}}}}, got {spec!r}"
        )
    kind = str(spec["kind"])
    extra = sorted(set(spec) - {"kind", "params"})
    if extra:
        raise MorbenchError(
            f"unknown key(s) {', '.join(map(repr, extra))} in effect '{kind}'; an effect is "
            "{'kind': ..., 'params': {...}}"
        )
    if kind not in CATALOGUE:
        raise MorbenchError(f"unknown effect kind '{kind}'; choose one of {sorted(CATALOGUE)}")
    params = spec.get("params", {}) or {}
    if not isinstance(params, Mapping):
        raise MorbenchError(f"effect '{kind}': 'params' must be an object of numbers")
    return CATALOGUE[kind](**params)


def parse_add(text: str) -> tuple[str, dict[str, float]]:
    """``KIND[=k:v,k:v]`` (one effect of the ``--add`` syntax) -> (kind, initial params)."""
    kind, _, rest = text.partition("=")
    kind = kind.strip()
    if kind not in CATALOGUE:
        raise MorbenchError(
            f"--add '{text}': unknown effect kind; choose one of {sorted(CATALOGUE)}")
    params: dict[str, float] = {}
    for item in filter(None, (s.strip() for s in rest.split(","))):
        k, sep, v = item.partition(":")
        if not sep:
            raise MorbenchError(f"--add '{text}': write parameters as KIND=name:value,name:value")
        if k.strip() not in CATALOGUE[kind].names:
            raise MorbenchError(
                f"--add '{text}': '{k.strip()}' is not a parameter of {kind}; "
                f"use {list(CATALOGUE[kind].names)}"
            )
        if k.strip() in params:
            raise MorbenchError(f"--add '{text}': parameter '{k.strip()}' is given twice; "
                                "give each parameter once")
        try:
            params[k.strip()] = float(v)
        except ValueError:
            raise MorbenchError(f"--add '{text}': '{v}' is not a number") from None
        if not math.isfinite(params[k.strip()]):
            raise MorbenchError(f"--add '{text}': '{v}' is not a finite number")
    if params:
        _check_given(kind, params, text)
    return kind, params


def _check_given(kind: str, params: dict[str, float], text: str) -> None:
    """The checks of a model spec (ranges such as pole > 0) on the values given.  Values for
    only some parameters start those (the rest start where the effect's evidence puts them):
    the missing ones are set to 1 for the check, and only a complaint about a given one is
    reported (the fit checks the whole set)."""
    cls = CATALOGUE[kind]
    full = {n: params.get(n, cls.defaults.get(n, 1.0)) for n in cls.names}
    try:
        cls(**full)
    except MorbenchError as e:
        if set(params) >= set(cls.names) - set(cls.defaults) \
                or any(f"'{k}'" in str(e) for k in params):
            raise MorbenchError(f"--add '{text}': {e}") from None
    except TypeError:  # an effect that needs all of its parameters at once
        pass


def parse_adds(texts: list[str] | tuple[str, ...]) -> list[tuple[str, dict[str, float]]]:
    """Every ``--add`` value, each possibly several effects: ``offset,cubic_stiffness`` or
    ``lag=pole:4,offset`` (an item ``name:value`` continues the previous effect's parameters).
    A kind named twice is refused."""
    out: list[tuple[str, dict[str, float]]] = []
    for text in texts:
        groups: list[str] = []
        for item in (s.strip() for s in str(text).split(",")):
            if not item:
                continue
            if ":" in item and "=" not in item and groups:
                groups[-1] += "," + item
            else:
                groups.append(item)
        if not groups:
            raise MorbenchError(f"--add '{text}': name an effect kind, one of {sorted(CATALOGUE)}")
        out += [parse_add(g) for g in groups]
    kinds = [k for k, _ in out]
    dup = sorted({k for k in kinds if kinds.count(k) > 1})
    if dup:
        raise MorbenchError(f"--add names {dup[0]} twice; give each effect once")
    return out
