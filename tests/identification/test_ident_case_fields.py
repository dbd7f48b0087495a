"""Every field of an identification case file, given a wrong type, shape or range, is refused
through the CLI (``morbench identify --case FILE``): exit 2, one line on stderr naming the
field, nothing on stdout, no traceback and no "internal error".

The cases are made from the schema itself (:data:`morbench.identification.caseschema.SCHEMA`),
so a field added there is swept here; each mutation is applied to the built-in
``shen24-x0zero`` case, which is valid as shipped (checked first).
"""

from __future__ import annotations

import copy
import json
import math
import tomllib
from pathlib import Path

import pytest
from clirun import refused, run

import morbench
from morbench.identification.caseschema import SCHEMA, Field

BASE = Path(morbench.__file__).resolve().parents[1] / "cases" / "ident" / "shen24-x0zero.toml"


def _value(v) -> str:
    """One TOML value (inline)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float) and not math.isfinite(v):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf")
    if isinstance(v, int | float):
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{json.dumps(k)} = {_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(v)


def dumps(raw: dict) -> str:
    """A small TOML writer for case dicts: top-level keys, tables, arrays of tables."""
    head = [f"{k} = {_value(v)}" for k, v in raw.items()
            if not isinstance(v, dict) and not (isinstance(v, list) and v
                                                and all(isinstance(x, dict) for x in v))]
    body = []
    for k, v in raw.items():
        if isinstance(v, dict):
            body.append(f"[{json.dumps(k)}]")
            body += [f"{json.dumps(kk)} = {_value(vv)}" for kk, vv in v.items()]
        elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
            for row in v:
                body.append(f"[[{json.dumps(k)}]]")
                body += [f"{json.dumps(kk)} = {_value(vv)}" for kk, vv in row.items()]
    return "\n".join(head + body) + "\n"


def wrong_values(f: Field) -> list[tuple[str, object]]:
    """(what is wrong, value) for a field: a wrong type, a wrong shape, a value out of range."""
    below = [("range", f.lo - 1.0)] if f.lo is not None else []
    above = [("range", f.hi + 1)] if f.hi is not None else []
    k = f.kind
    if k == "str":
        return [("type", 5)] + ([("range", "bogus")] if f.choices else [])
    if k == "bool":
        return [("type", "yes"), ("type", 1)]
    if k == "int":
        return [("type", "abc"), ("shape", [2]), ("type", 2.5), ("type", True)] + \
            [("range", int(v)) for _, v in below + above]
    if k == "number":
        return [("type", "abc"), ("shape", [1.0, 2.0]), ("range", math.nan)] + below + above
    if k in ("numbers", "number-or-numbers"):
        return [("type", "abc"), ("type", ["a"]), ("shape", [[1.0], [2.0]])] + \
            ([("shape", [])] + ([("type", 3.0)] if k == "numbers" else [])) + \
            [(w, [v]) for w, v in below]
    if k == "matrix":
        return [("type", "abc"), ("type", [["a"]]), ("shape", [[1.0, 2.0], [3.0]])]
    if k == "num":
        return [("type", 5), ("type", ["a"]), ("shape", [[1.0]]), ("shape", [])]
    if k == "levels":
        return [("type", 12.7), ("type", ["a"]), ("shape", []), ("shape", [[[1.0]]])] + \
            [(w, [v]) for w, v in below]
    if k in ("table", "tables", "table-list"):
        return [("type", 3), ("type", "abc")] + ([("shape", [1])] if k != "table" else [])
    if k == "number-table":
        return [("type", 3), ("type", {"a0": "x"})] + [(w, {"a0": v}) for w, v in below]
    raise AssertionError(k)  # pragma: no cover


def _base() -> dict:
    raw = tomllib.loads(BASE.read_text(encoding="utf-8"))
    raw["name"] = "fields-probe"
    return raw


def _mutate(section: str, key: str, value) -> dict:
    raw = _base()
    if section == "":
        raw[key] = value
    elif section.startswith("input."):
        raw["input"] = {"law": section.split(".")[1], key: value}
    elif section == "noise.filter":
        raw["noise"] = {**raw["noise"], "kind": "coloured",
                        "filter": {"num": [1.0], "den": [1.0, -0.5], key: value}}
    elif section == "printed":
        raw["printed"][0][key] = value
    else:
        raw.setdefault(section, {})[key] = value
    return raw


def _label(section: str, key: str) -> str:
    sec = section.split(".")[0] if section.startswith("input.") else section
    return f"{sec}.{key}" if sec else key


PROBES = [
    pytest.param(section, key, value, id=f"{_label(section, key)}-{what}-{value!r}"[:80])
    for section, fields in SCHEMA.items()
    for key, f in fields.items()
    if key != "law"  # the input law picks the section; an unknown law is the loader's
    for what, value in wrong_values(f)
]


def test_the_base_case_is_valid(capsys, tmp_path):
    path = tmp_path / "ok.toml"
    path.write_text(dumps(_base()))
    code, _, err = run(capsys, "identify", "--case", path, "--identifier", "ls", "--nsr", 10,
                       "--runs", 2, "--quiet")
    assert code == 0, err


def test_the_sweep_covers_every_field_and_kind():
    kinds = {f.kind for fields in SCHEMA.values() for f in fields.values()}
    assert len(PROBES) > 150
    assert kinds == {"str", "bool", "int", "number", "numbers", "number-or-numbers", "matrix",
                     "num", "levels", "table", "tables", "table-list", "number-table"}


@pytest.mark.parametrize("section, key, value", PROBES)
def test_a_wrong_field_is_refused_in_one_line_naming_it(capsys, tmp_path, section, key, value):
    raw = _mutate(section, key, copy.deepcopy(value))
    path = tmp_path / "case.toml"
    path.write_text(dumps(raw))
    err = refused(capsys, "identify", "--case", path, "--identifier", "ls", "--runs", 2,
                  fragment="identification case case.toml")
    assert "internal error" not in err
    assert _label(section, key) in err, err


@pytest.mark.parametrize("content", [bytes(range(256)) * 8, b"u\n1\n\xff\xfe\x00\x01\n"])
def test_an_input_file_that_is_no_text_table_is_refused(capsys, tmp_path, content):
    (tmp_path / "u.csv").write_bytes(content)
    raw = _base()
    raw["input"] = {"law": "csv", "file": "u.csv", "column": "u"}
    raw["sampling"]["simulation"] = "zoh"
    path = tmp_path / "case.toml"
    path.write_text(dumps(raw))
    err = refused(capsys, "identify", "--case", path, "--identifier", "ls", "--runs", 2,
                  fragment="u.csv")
    assert "internal error" not in err


def test_a_malformed_multisine_is_refused(capsys, tmp_path):
    raw = _base()
    raw["input"] = {"law": "multisine", "freqs": [0.5, 1.0], "amps": [1.0]}
    path = tmp_path / "case.toml"
    path.write_text(dumps(raw))
    refused(capsys, "identify", "--case", path, "--identifier", "ls", "--runs", 2,
            fragment="equal lengths")
