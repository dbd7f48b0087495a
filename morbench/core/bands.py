"""Frequency bands: a named band of a case or an explicit ``W1:W2`` range in rad/s."""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from typing import Protocol

from morbench.core.errors import MorbenchError, UnknownNameError

__all__ = ["Band", "HasBands", "parse_band", "resolve_band"]


class HasBands(Protocol):
    """What a band lookup needs of a case (a :class:`morbench.reduction.cases.Case` is one;
    the type is named here so that the bands import no case module back)."""

    name: str
    bands: dict[str, tuple[float, float]]
    default_band: str

    @property
    def band_names(self) -> list[str]: ...

    def band(self, spec: str | None = None) -> Band: ...


@dataclass(frozen=True)
class Band:
    """A frequency range [w1, w2] in rad/s, with the name it was asked for by."""

    w1: float
    w2: float
    name: str = ""

    def __post_init__(self) -> None:
        if not (math.isfinite(self.w1) and math.isfinite(self.w2)):
            raise MorbenchError(f"band edges must be finite, got {self.w1}:{self.w2}")
        if self.w1 <= 0 or self.w2 <= self.w1:
            raise MorbenchError(
                f"a band needs 0 < w1 < w2 (rad/s), got {self.w1:g}:{self.w2:g}; e.g. 0.1:100"
            )
        if not self.name:
            object.__setattr__(self, "name", f"{self.w1:g}:{self.w2:g}")

    @property
    def edges(self) -> tuple[float, float]:
        return (self.w1, self.w2)

    def __str__(self) -> str:
        return self.name


def parse_band(spec: str | Band | tuple[float, float] | None, case: HasBands | None = None) -> Band:
    """Turn a band request into a :class:`Band`.

    Parameters
    ----------
    spec : str, Band, (w1, w2) or None
        ``None`` or ``"default"``: the case's default band (its thesis AWLS range [w0, wB]);
        a band name of the case (``low``, ``high``, ``full``...); or ``"W1:W2"`` in rad/s.
    case : HasBands (a Case), optional
        Needed for named bands.
    """
    if isinstance(spec, Band):
        return spec
    if isinstance(spec, tuple | list):
        if len(spec) != 2:
            raise MorbenchError(f"a band is two numbers (w1, w2), got {spec!r}")
        if not all(isinstance(w, numbers.Real) and not isinstance(w, bool) for w in spec):
            raise MorbenchError(f"a band is two numbers (w1, w2) in rad/s, got {spec!r}")
        return Band(float(spec[0]), float(spec[1]))
    if spec is None:
        spec = "default"
    if not isinstance(spec, str):
        raise MorbenchError(f"a band is a name or 'W1:W2', got {spec!r}")
    text = spec.strip()
    if ":" in text:
        parts = text.split(":")
        if len(parts) != 2:
            raise MorbenchError(f"malformed band '{spec}': write W1:W2 in rad/s, e.g. 0.01:1000")
        try:
            w1, w2 = float(parts[0]), float(parts[1])
        except ValueError:
            raise MorbenchError(
                f"malformed band '{spec}': write W1:W2 in rad/s, e.g. 0.01:1000"
            ) from None
        return Band(w1, w2)
    if case is None:
        raise MorbenchError(f"band '{spec}' is a name; name a case too, or give W1:W2 in rad/s")
    bands = case.bands
    key = case.default_band if text == "default" else text
    if key not in bands:
        raise UnknownNameError(
            f"case {case.name} has no band '{text}'; its bands are {', '.join(case.band_names)}"
            " (or give W1:W2 in rad/s)"
        )
    w1, w2 = bands[key]
    return Band(w1, w2, key)


def resolve_band(band: Band | str | tuple[float, float] | None, case: HasBands | None,
                 reducer: str = "this reducer") -> Band:
    """The band a band-aware reducer works in: the one passed, else the case's default band."""
    if band is not None:
        return parse_band(band, case)
    if case is not None:
        return case.band("default")
    raise MorbenchError(
        f"{reducer} is band-aware and needs a band: pass band=W1:W2 (or a case, whose default "
        "band is used)"
    )
