"""The effects catalogue: one small class per physical effect a linear model may be missing.

Each effect says how it augments a model (where it sits in the signal path), which physical
parameters it has, which of them the output-error fit adjusts nonlinearly (``nl``; the others are
linear and solved by least squares inside the fit), sensible bounds, and how to read its
parameters back.  How each effect is *detected* (its evidence test) lives in
:mod:`morbench.diagnosis.diagnose` next to the statistics it needs.

Signal path of a model with effects (each part optional)::

    u -> +input bias -> deadzone -> saturation -> delay -> lag -> base G(s) (+ resonance)
      -> +output bias -> y;   cubic stiffness: a feedback inside a second-order G
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any, ClassVar

import numpy as np

from ..errors import MorbenchError

__all__ = ["CATALOGUE", "Effect", "effect_from_spec", "parse_add"]


class Effect:
    """Base class: ``params`` is a dict of floats (physical units)."""

    kind: ClassVar[str] = ""
    summary: ClassVar[str] = ""
    names: ClassVar[tuple[str, ...]] = ()  # all parameters
    nl: ClassVar[tuple[str, ...]] = ()  # the ones fitted by nonlinear least squares
    defaults: ClassVar[dict[str, float]] = {}
    units: ClassVar[dict[str, str]] = {}

    def __init__(self, **params: Any) -> None:
        unknown = set(params) - set(self.names)
        if unknown:
            raise MorbenchError(
                f"effect '{self.kind}' has no parameter(s) {sorted(unknown)}; "
                f"its parameters are {list(self.names)}"
            )
        p: dict[str, float] = {}
        for k in self.names:
            v = params.get(k, self.defaults.get(k))
            if v is None:
                raise MorbenchError(f"effect '{self.kind}' needs parameter '{k}'")
            try:
                fv = float(v)
            except (TypeError, ValueError):
                raise MorbenchError(
                    f"effect '{self.kind}' parameter '{k}' must be a number") from None
            if not math.isfinite(fv):
                raise MorbenchError(f"effect '{self.kind}' parameter '{k}' must be finite")
            p[k] = fv
        self.params = p
        self.check()

    def check(self) -> None:
        """Raise :class:`MorbenchError` for physically meaningless values."""

    def input_map(self, u: np.ndarray) -> np.ndarray:
        return u

    def breakpoints(self) -> tuple[float, ...]:
        """Inputs at which :meth:`input_map` bends (a static map is piecewise linear)."""
        return ()

    def preimage(self, v: float) -> float:
        """An input that :meth:`input_map` sends to ``v`` (to carry breakpoints upstream)."""
        return v

    def to_spec(self) -> dict[str, Any]:
        return {"kind": self.kind, "params": dict(self.params)}

    def copy(self, **changes: float) -> Effect:
        return type(self)(**{**self.params, **changes})

    def __repr__(self) -> str:
        inner = ", ".join(f"{k}={v:.4g}" for k, v in self.params.items())
        return f"{self.kind}({inner})"


def _positive(e: Effect, *keys: str) -> None:
    for k in keys:
        if e.params[k] <= 0:
            raise MorbenchError(f"effect '{e.kind}' parameter '{k}' must be > 0")


class Delay(Effect):
    kind = "delay"
    summary = "input transport delay exp(-s tau)"
    names = ("tau",)
    nl = ("tau",)
    units = {"tau": "s"}

    def check(self) -> None:
        if self.params["tau"] < 0:
            raise MorbenchError("effect 'delay' parameter 'tau' must be >= 0 seconds")


class Lag(Effect):
    kind = "lag"
    summary = "extra real pole in series, pole/(s + pole) (actuator or sensor)"
    names = ("pole",)
    nl = ("pole",)
    units = {"pole": "rad/s"}

    def check(self) -> None:
        _positive(self, "pole")


class Resonance(Effect):
    kind = "resonance"
    summary = ("unmodelled lightly damped mode in parallel, "
               "(r1 s + r0)/(s^2 + 2 zeta omega s + omega^2)")
    names = ("omega", "zeta", "r1", "r0")
    nl = ("omega", "zeta")
    defaults = {"r1": 0.0, "r0": 0.0}
    units = {"omega": "rad/s", "zeta": "", "r1": "", "r0": ""}

    def check(self) -> None:
        _positive(self, "omega", "zeta")


class Offset(Effect):
    kind = "offset"
    summary = "constant bias (trim): output bias, or input bias through the model"
    names = ("output", "input")
    nl = ()
    defaults = {"output": 0.0, "input": 0.0}
    units = {"output": "output units", "input": "input units"}

    def input_map(self, u: np.ndarray) -> np.ndarray:
        return u + self.params["input"] if self.params["input"] else u

    def preimage(self, v: float) -> float:
        return v - self.params["input"]


class Saturation(Effect):
    kind = "saturation"
    summary = "static input saturation, clip(u, -level, level)"
    names = ("level",)
    nl = ("level",)
    units = {"level": "input units"}

    def check(self) -> None:
        _positive(self, "level")

    def input_map(self, u: np.ndarray) -> np.ndarray:
        lv = self.params["level"]
        return np.clip(u, -lv, lv)

    def breakpoints(self) -> tuple[float, ...]:
        return (-self.params["level"], self.params["level"])


class Deadzone(Effect):
    kind = "deadzone"
    summary = "static input deadzone, sign(u) max(|u| - width, 0)"
    names = ("width",)
    nl = ("width",)
    units = {"width": "input units"}

    def check(self) -> None:
        if self.params["width"] < 0:
            raise MorbenchError("effect 'deadzone' parameter 'width' must be >= 0")

    def input_map(self, u: np.ndarray) -> np.ndarray:
        w = self.params["width"]
        return np.sign(u) * np.maximum(np.abs(u) - w, 0.0)

    def breakpoints(self) -> tuple[float, ...]:
        w = self.params["width"]
        return (-w, w) if w > 0 else ()

    def preimage(self, v: float) -> float:
        w = self.params["width"]
        return v + w if v > 0 else v - w if v < 0 else 0.0


class CubicStiffness(Effect):
    kind = "cubic_stiffness"
    summary = "Duffing restoring force: y'' + a1 y' + a0 y + k3 y^3 = b0 u (2nd-order model)"
    names = ("k3",)
    nl = ("k3",)
    units = {"k3": "1/(s^2 y^2)"}


CATALOGUE: dict[str, type[Effect]] = {
    c.kind: c for c in (Delay, Lag, Resonance, Offset, Saturation, Deadzone, CubicStiffness)
}

# order in the signal path (input side first)
PATH_ORDER = ("offset", "deadzone", "saturation", "delay", "lag", "resonance", "cubic_stiffness")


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
    """``KIND[=k:v,k:v]`` (the ``--add`` syntax) -> (kind, initial params)."""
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
        try:
            params[k.strip()] = float(v)
        except ValueError:
            raise MorbenchError(f"--add '{text}': '{v}' is not a number") from None
    if params:
        try:  # the same checks as in a model spec (ranges such as pole > 0)
            CATALOGUE[kind](**params)
        except MorbenchError as e:
            raise MorbenchError(f"--add '{text}': {e}") from None
        except TypeError:  # an effect that needs all of its parameters at once
            pass
    return kind, params
