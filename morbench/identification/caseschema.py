"""The field types of an identification case file, checked before anything reads them.

:func:`check_fields` walks the parsed TOML once against :data:`SCHEMA` (section -> key ->
:class:`Field`) and refuses the first field of the wrong type, shape or range in one line that
names it and shows a correct example (``model.den must be a list of numbers, e.g. den = [1, 3,
8]; got 8``).  What needs several fields at once (a numerator's degree against ``num_degree``,
a stable truth, lengths of a multisine, one of ``fs`` or ``dt``) stays with the loader,
:func:`morbench.identification.cases.from_dict`, which relies on the types checked here.
Unknown keys are the loader's too (it lists the known ones).
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from morbench.core.errors import MorbenchError
from morbench.core.limits import MAX_CASE_SAMPLES, MAX_RUNS_CEILING

__all__ = ["Field", "SCHEMA", "check_fields"]


@dataclass(frozen=True)
class Field:
    """One key of a case file.

    ``kind``: ``"str"``, ``"bool"``, ``"int"``, ``"number"``, ``"numbers"`` (a non-empty list of
    numbers), ``"number-or-numbers"`` (a scalar or one per state), ``"matrix"`` (a list of
    equal rows of numbers), ``"num"`` (a numerator list, SISO, or p rows of m of them),
    ``"levels"`` (noise levels: numbers, or one list per level), ``"table"``, ``"tables"`` (a
    table or a list of tables), ``"table-list"`` (a list of tables), ``"number-table"`` (a
    table of numbers).  ``lo``/``hi`` bound every number (``lo_strict``: ``> lo``);
    ``choices`` restricts a string; ``example`` is the fix shown in the message.
    """

    kind: str
    example: str
    lo: float | None = None
    hi: float | None = None
    lo_strict: bool = False
    choices: tuple[str, ...] = ()


def _num(lo: float | None = None, hi: float | None = None, strict: bool = False,
         kind: str = "number", *, ex: str) -> Field:
    return Field(kind, ex, lo, hi, strict)


def _choice(*choices: str, ex: str) -> Field:
    return Field("str", ex, choices=choices)


_STR = Field("str", '"..."')

#: section -> key -> field; ``input`` sections are per law (``input.<law>``), ``printed`` is
#: each ``[[printed]]`` row.
SCHEMA: dict[str, dict[str, Field]] = {
    "": {
        "name": Field("str", 'name = "my-case"'), "title": _STR, "source": _STR, "note": _STR,
        "model": Field("table", "[model] den = [1, 3, 8]"),
        "input": Field("tables", '[input] law = "step"'),
        "sampling": Field("table", "[sampling] fs = 25.6"),
        "initial_state": Field("table", '[initial_state] law = "zero"'),
        "noise": Field("table", "[noise] nsr = [10]"),
        "monte_carlo": Field("table", "[monte_carlo] runs = 100"),
        "identifiers": Field("table", "[identifiers.awls] fb = 0.4"),
        "printed": Field("table-list", "[[printed]] identifier = \"oe\""),
        "printed_norms": Field("table", "[printed_norms] y = 6.472"),
    },
    "model": {
        "den": Field("numbers", "den = [1, 3, 8]"),
        "num": Field("num", "num = [5] (SISO) or num = [[[1], [2]]] (p rows of m numerators)"),
        **{k: Field("matrix", f"{k} = [[-1.0, 0.0], [1.0, -2.0]]") for k in "ABCD"},
        "order": _num(1, kind="int", ex="order = 2"),
        "num_degree": _num(0, kind="int", ex="num_degree = 1"),
        "unstable": Field("bool", "unstable = true"), "note": _STR,
    },
    "input.quadratic_chirp": {
        "law": _STR, "amplitude": _num(ex="amplitude = 1.0"), "rate": _num(ex="rate = 0.2"),
        "phase": _num(ex="phase = 0.0"),
    },
    "input.multisine": {
        "law": _STR, "freqs": Field("numbers", "freqs = [0.1, 0.5, 1.0] (Hz)", 0.0, None, True),
        "amps": Field("numbers", "amps = [1.0, 1.0, 1.0]"),
        "phases": Field("numbers", "phases = [0.0, 1.2, 2.4]"),
    },
    "input.step": {"law": _STR, "amplitude": _num(ex="amplitude = 1.0"),
                   "t0": _num(0, ex="t0 = 0.5")},
    "input.prbs": {"law": _STR, "amplitude": _num(ex="amplitude = 1.0"),
                   "hold": _num(0, strict=True, ex="hold = 0.4 (s)"),
                   "seed": _num(0, kind="int", ex="seed = 0")},
    "input.csv": {"law": _STR, "file": Field("str", 'file = "u.csv"'),
                  "column": Field("str", 'column = "u"')},
    "sampling": {
        "fs": _num(0, strict=True, ex="fs = 25.6 (Hz)"),
        "dt": _num(0, strict=True, ex="dt = 0.04 (s)"),
        "n_samples": _num(16, MAX_CASE_SAMPLES, kind="int", ex="n_samples = 256"),
        "simulation": _choice("exact", "zoh", "foh", ex='simulation = "exact"'),
    },
    "initial_state": {
        "law": _choice("zero", "normal", "uniform", ex='law = "normal"'),
        "mean": Field("number-or-numbers", "mean = 0.0 (or one value per state)"),
        "std": Field("number-or-numbers", "std = 0.1 (or one value per state)", 0.0),
        "low": Field("number-or-numbers", "low = -1.0 (or one value per state)"),
        "high": Field("number-or-numbers", "high = 1.0 (or one value per state)"),
        "realization": _choice("controllable", "given", ex='realization = "controllable"'),
    },
    "noise": {
        "kind": _choice("white", "coloured", "colored", ex='kind = "white"'),
        "nsr": Field("levels", "nsr = [12.7, 25.7] (or [[12.7, 5.0]] per output)", 0.0),
        "sigma": Field("levels", "sigma = [0.05, 0.1]", 0.0),
        "scale": _choice("fixed", "per-run", ex='scale = "fixed"'),
        "filter": Field("table", "filter = {num = [1.0], den = [1.0, -0.5]}"),
    },
    "noise.filter": {"num": Field("numbers", "num = [1.0, 0.5]"),
                     "den": Field("numbers", "den = [1.0, -0.5]")},
    "monte_carlo": {"runs": _num(2, MAX_RUNS_CEILING, kind="int", ex="runs = 200"),
                    "seed": _num(0, kind="int", ex="seed = 0")},
    "printed": {
        "method": _STR, "identifier": _STR, "table": Field("str", 'table = "2.5"'),
        "nsr": _num(0, ex="nsr = 12.7"), "sigma": _num(0, ex="sigma = 0.05"),
        "mean": Field("number-table", "mean = {a0 = 7.994, b0 = 4.986}"),
        "var": Field("number-table", "var = {a0 = 0.0125, b0 = 0.0098}", 0.0),
        "settings": Field("str", 'settings = "source"'),
    },
    "printed_norms": {"y": _num(0, ex="y = 6.472"),
                      "e": Field("number-table", 'e = {"12.7" = 0.822}', 0.0)},
}


def _short(v: Any) -> str:
    text = repr(v)
    return text if len(text) <= 60 else text[:57] + "..."


def _is_number(v: Any) -> bool:
    return isinstance(v, numbers.Real) and not isinstance(v, bool)


def _numbers_ok(vals: Any, f: Field) -> bool:
    """A non-empty list of finite numbers within the field's range."""
    return isinstance(vals, list | tuple) and bool(vals) and all(_number_ok(x, f) for x in vals)


def _number_ok(v: Any, f: Field) -> bool:
    if not _is_number(v) or not math.isfinite(v):
        return False
    if f.lo is not None and (v <= f.lo if f.lo_strict else v < f.lo):
        return False
    return f.hi is None or v <= f.hi


def _range(f: Field) -> str:
    parts = []
    if f.lo is not None:
        parts.append(f"{'>' if f.lo_strict else '>='} {f.lo:g}")
    if f.hi is not None:
        parts.append(f"<= {f.hi:,.0f}" if f.hi >= 1e5 else f"<= {f.hi:g}")
    return (" " + " and ".join(parts)) if parts else ""


def _want(f: Field) -> str:
    """What the field must be, in words."""
    r = _range(f)
    return {
        "str": "one of " + ", ".join(map(repr, f.choices)) if f.choices else "a string",
        "bool": "true or false",
        "int": "a whole number" + r,
        "number": "a finite number" + r,
        "numbers": "a non-empty list of finite numbers" + (f" (each{r})" if r else ""),
        "number-or-numbers": "a number or a list of numbers" + (f" (each{r})" if r else ""),
        "matrix": "a list of rows of numbers, all rows of one length",
        "num": "a list of numbers (SISO) or p rows of m lists of numbers (MIMO)",
        "levels": "a non-empty list of levels, each a number or a list with one number per "
                  "output" + (f" (each{r})" if r else ""),
        "table": "a table", "tables": "a table or a list of tables",
        "table-list": "a list of tables", "number-table": "a table of numbers" + (
            f" (each{r})" if r else ""),
    }[f.kind]


def _valid(v: Any, f: Field) -> bool:  # noqa: PLR0911 - one return per kind
    k = f.kind
    if k == "str":
        return isinstance(v, str) and (not f.choices or v in f.choices)
    if k == "bool":
        return isinstance(v, bool)
    if k == "int":
        return isinstance(v, int) and not isinstance(v, bool) and _number_ok(v, f)
    if k == "number":
        return _number_ok(v, f)
    if k == "numbers":
        return _numbers_ok(v, f)
    if k == "number-or-numbers":
        return _number_ok(v, f) or _numbers_ok(v, f)
    if k == "matrix":
        rows = v if isinstance(v, list | tuple) and v and isinstance(v[0], list | tuple) else [v]
        return all(_numbers_ok(r, f) for r in rows) and len({len(r) for r in rows}) == 1
    if k == "num":
        if _numbers_ok(v, f):
            return True
        return (isinstance(v, list | tuple) and bool(v)
                and all(isinstance(r, list | tuple) and r and all(_numbers_ok(n, f) for n in r)
                        for r in v))
    if k == "levels":
        return isinstance(v, list | tuple) and bool(v) and all(
            _number_ok(x, f) or _numbers_ok(x, f) for x in v)
    if k == "table":
        return isinstance(v, Mapping)
    if k == "tables":
        return isinstance(v, Mapping) or (isinstance(v, list | tuple) and bool(v)
                                          and all(isinstance(x, Mapping) for x in v))
    if k == "table-list":
        return isinstance(v, list | tuple) and all(isinstance(x, Mapping) for x in v)
    if k == "number-table":
        return isinstance(v, Mapping) and all(_number_ok(x, f) for x in v.values())
    raise AssertionError(f"unknown field kind {k}")  # pragma: no cover


def _check_section(tab: Mapping[str, Any], section: str, where: str) -> None:
    spec = SCHEMA[section]
    label = section.split(".")[0] if section.startswith("input.") else section
    for key, value in tab.items():
        f = spec.get(key)
        if f is None or _valid(value, f):
            continue  # unknown keys: the loader names them with the known ones
        name = f"{label}.{key}" if label else key
        raise MorbenchError(f"identification case {where}: {name} must be {_want(f)}, e.g. "
                            f"{f.example}; got {_short(value)}")


def check_fields(raw: Mapping[str, Any], where: str) -> None:
    """Refuse the first field of ``raw`` (a parsed case file) whose type, shape or range is
    wrong (:data:`SCHEMA`), in one line naming it, what it must be and an example."""
    _check_section(raw, "", where)
    for section in ("model", "sampling", "initial_state", "noise", "monte_carlo",
                    "printed_norms"):
        if section in raw:
            _check_section(raw[section], section, where)
    if isinstance(raw.get("noise"), Mapping) and "filter" in raw["noise"]:
        _check_section(raw["noise"]["filter"], "noise.filter", where)
    inputs = raw.get("input", [])
    for tab in [inputs] if isinstance(inputs, Mapping) else inputs:
        law = tab.get("law")
        if f"input.{law}" in SCHEMA:  # an unknown or missing law: the loader lists the laws
            _check_section(tab, f"input.{law}", where)
    for row in raw.get("printed", []):
        _check_section(row, "printed", where)
    for name, tab in (raw.get("identifiers") or {}).items():
        if not isinstance(tab, Mapping):
            raise MorbenchError(f"identification case {where}: identifiers.{name} must be a "
                                f"table of that identifier's options, e.g. [identifiers.awls] "
                                f"fb = 0.4; got {_short(tab)}")
