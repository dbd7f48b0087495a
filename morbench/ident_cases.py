"""The identification cases of Denery and Passeri (``cases/ident/*.toml``).

A small loader for the format documented in docs/denery.md (h13-ident's case format did not
exist when these were written; the integrator reconciles the two).
"""

from __future__ import annotations

import tomllib
from importlib import resources
from typing import Any

from .errors import UnknownNameError

__all__ = ["load", "names"]

_FILES = {"c8": "c8.toml", "f105b-long": "f105b_long.toml", "f105b-lat": "f105b_lat.toml"}


def names() -> list[str]:
    """The identification case names."""
    return sorted(_FILES)


def load(name: str) -> dict[str, Any]:
    """The parsed TOML of case ``name``."""
    if name not in _FILES:
        raise UnknownNameError(
            f"unknown identification case '{name}'; the cases are {', '.join(names())}")
    text = resources.files("morbench_cases").joinpath("ident", _FILES[name]).read_text()
    return tomllib.loads(text)
