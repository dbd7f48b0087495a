"""The one plugin loader (``morbench.core.entrypoints``): failures are reasons, not crashes, and
the reducer, identifier and effect registries all load through it."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest
from test_import_rules import _imports_of

from morbench.core.entrypoints import load_all, load_entry_point, load_named
from morbench.core.errors import MorbenchError, UnknownNameError
from morbench.identification import registry

ROOT = Path(__file__).resolve().parents[1]


class _EP:
    def __init__(self, name, obj=None, error=None):
        self.name, self.value, self._obj, self._error = name, f"pkg.mod:{name}", obj, error

    def load(self):
        if self._error is not None:
            raise self._error
        return self._obj


class _Thing:
    made = 0

    def __init__(self):
        type(self).made += 1


class _Explodes:
    def __init__(self):
        raise ValueError("constructor exploded")


EPS = {"good": _EP("good", _Thing), "missing": _EP("missing", error=ImportError("no numpy2")),
       "broken": _EP("broken", error=RuntimeError("import exploded")),
       "ctor": _EP("ctor", _Explodes), "inst": _EP("inst", 42)}


def test_a_class_is_instantiated_an_object_passed_through():
    assert isinstance(load_entry_point(EPS["good"], "widget"), _Thing)
    assert load_entry_point(EPS["good"], "widget", instantiate=False) is _Thing
    assert load_entry_point(EPS["inst"], "widget") == 42


@pytest.mark.parametrize("name, fragment", [
    ("missing", "widget 'missing' is unavailable: no numpy2"),
    ("broken", "widget 'broken' failed to load (RuntimeError: import exploded); reinstall"),
    ("ctor", "widget 'ctor' failed to load (ValueError: constructor exploded)"),
])
def test_a_failed_load_is_one_error_naming_the_plugin(name, fragment):
    with pytest.raises(MorbenchError) as e:
        load_entry_point(EPS[name], "widget")
    assert fragment in str(e.value)


def test_load_named_refuses_unknown_names_and_wrong_objects():
    with pytest.raises(UnknownNameError, match="unknown widget 'nope'; the widgets are broken, "
                       "ctor, good, inst, missing"):
        load_named("nope", EPS, "widget", plural="widgets")
    with pytest.raises(MorbenchError, match="entry point 'inst' does not provide a widget"):
        load_named("inst", EPS, "widget", plural="widgets",
                   accept=lambda obj: isinstance(obj, _Thing))


def test_load_all_gives_a_reason_per_failed_plugin_and_loads_the_rest():
    rows = list(load_all(EPS, "widget"))
    assert [r[0] for r in rows] == list(EPS)
    reasons = {n: why for n, _, why in rows}
    assert reasons["good"] == reasons["inst"] == ""
    assert "unavailable" in reasons["missing"] and "failed to load" in reasons["broken"]
    assert {n for n, obj, _ in rows if obj is None} == {"missing", "broken", "ctor"}


def test_a_broken_identifier_plugin_is_a_reason_not_a_traceback(monkeypatch):
    monkeypatch.setattr(registry, "_entry_points", lambda: {"broken": EPS["broken"]})
    with pytest.raises(MorbenchError, match="identifier .broken. failed to load"):
        registry.get_identifier("broken")


@pytest.mark.parametrize("rel", ["morbench/core/plugins.py", "morbench/identification/registry.py",
                                 "morbench/diagnosis/effects/__init__.py"])
def test_every_registry_loads_through_the_core_loader(rel):
    names = _imports_of(ROOT / rel)
    assert "morbench.core.entrypoints" in names, rel
    assert "importlib.metadata.entry_points" not in names, rel


def _code_words(path: Path) -> str:
    """The names and string constants of a module's code, docstrings left out."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    docs = {id(n.body[0].value) for n in ast.walk(tree)
            if isinstance(n, ast.Module | ast.FunctionDef | ast.ClassDef) and n.body
            and isinstance(n.body[0], ast.Expr) and isinstance(n.body[0].value, ast.Constant)}
    words = []
    for n in ast.walk(tree):
        if isinstance(n, ast.Constant) and isinstance(n.value, str) and id(n) not in docs:
            words.append(n.value)
        elif isinstance(n, ast.Name | ast.arg):
            words.append(getattr(n, "id", None) or n.arg)
        elif isinstance(n, ast.Attribute):
            words.append(n.attr)
    return " ".join(words).lower()


def test_the_loader_names_no_family():
    code = _code_words(ROOT / "morbench/core/entrypoints.py")
    assert "entry_points" in code and "group" in code  # the scan sees the code
    for word in ("reducer", "identifier", "effect", "morbench."):
        assert word not in code, word
    assert not [n for n in _imports_of(ROOT / "morbench/core/entrypoints.py")
                if n.startswith("morbench.") and not n.startswith("morbench.core")]
