"""The identification cases of Denery and Passeri (``cases/ident/*.toml``).

A small loader for the format documented in docs/denery.md (h13-ident's case format did not
exist when these were written; the integrator reconciles the two).
"""

from __future__ import annotations

import tomllib
from importlib import resources
from typing import Any

from .errors import UnknownNameError

__all__ = ["BENCH_CASES", "load", "load_bench", "names"]

#: the study files (this module's format; sub-folders, so that the identification harness'
#: registry of cases/ident/*.toml does not see them)
_FILES = {"c8": "denery/c8_study.toml", "f105b-long": "passeri/f105b_long.toml",
          "f105b-lat": "passeri/f105b_lat.toml"}
#: the same experiments as identification-benchmark cases (h13-ident's format): the SISO ones in
#: cases/ident/, the MIMO F-105B ones in cases/ident/mimo/ (add that folder with
#: MORBENCH_IDENT_CASES; the harness' built-in results grid runs SISO-only identifiers)
BENCH_CASES = {"c8": "c8.toml", "c8-maneuvers": "c8-maneuvers.toml",
               "f105b-long": "mimo/f105b-long.toml", "f105b-lat": "mimo/f105b-lat.toml"}


def names() -> list[str]:
    """The identification case names."""
    return sorted(_FILES)


def load(name: str) -> dict[str, Any]:
    """The parsed TOML of case ``name``."""
    if name not in _FILES:
        raise UnknownNameError(
            f"unknown identification case '{name}'; the cases are {', '.join(names())}")
    text = resources.files("morbench_cases").joinpath("ident", *_FILES[name].split("/"))
    return tomllib.loads(text.read_text())


def load_bench(name: str) -> dict[str, Any]:
    """The parsed TOML of benchmark case ``name`` (format of h13-ident's case loader)."""
    if name not in BENCH_CASES:
        raise UnknownNameError(
            f"unknown benchmark case '{name}'; the cases are {', '.join(sorted(BENCH_CASES))}")
    f = resources.files("morbench_cases").joinpath("ident", *BENCH_CASES[name].split("/"))
    return tomllib.loads(f.read_text())
