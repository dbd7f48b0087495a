"""The layering rules of ARCHITECTURE.md, checked on the imports themselves (parsed by ``ast``).

* a plugin (reducer, identifier) imports the core, never another plugin and never a bench
  (``morbench.diagnosis``, ``morbench.identification``);
* the core and the reduction bench (``morbench/core``, ``morbench/reduction``) import no
  bench and no plugin, except the front ends that assemble everything (the package's
  public API, the CLI, the results writers);
* the output-error engine (``morbench/core/outputerror``) reaches no bench, plugin or method family
  even transitively.
"""

from __future__ import annotations

import ast
import functools
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
BENCHES = ("morbench.diagnosis", "morbench.identification", "morbench.identification.f18")
PLUGINS = ("morbench_reducers", "morbench_identifiers", "reducers", "identifiers")
METHOD_FAMILIES = ("morbench.core.mft",)
#: modules that assemble the benches and are allowed to import them
FRONT_ENDS = {"morbench", "morbench.cli", "morbench.report.results", "morbench.cli.scatter",
              "morbench.studies.ident_results"}
CORE_PACKAGES = ("core", "reduction")


def module_name(path: Path, root: Path = ROOT) -> str:
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def imported(source: str, module: str, is_package: bool = False) -> set[str]:
    """Every module named by an import statement of ``source`` (relative ones resolved; for
    ``from a import b`` both ``a`` and ``a.b``), wherever the statement is (functions too)."""
    here = module.split(".") if is_package else module.split(".")[:-1]
    out: set[str] = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = here[: len(here) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            out.add(mod)
            out |= {f"{mod}.{a.name}" for a in node.names}
    return out


@functools.cache  # each file parsed once per run: the closures below revisit the same files
def _imports_of(path: Path) -> frozenset[str]:
    return frozenset(imported(path.read_text(encoding="utf-8"), module_name(path),
                              path.name == "__init__.py"))


def _hits(names: set[str], prefixes: tuple[str, ...]) -> list[str]:
    return sorted(n for n in names if any(n == p or n.startswith(p + ".") for p in prefixes))


def test_the_parser_sees_relative_nested_and_aliased_imports():
    src = ("import morbench.diagnosis.oefit as o\n"
           "def f():\n    from ..diagnosis import simulate\n"
           "from . import sibling\n")
    got = imported(src, "morbench.outputerror.linear")
    assert {"morbench.diagnosis.oefit", "morbench.diagnosis.simulate",
            "morbench.outputerror.sibling"} <= got
    assert _hits(got, BENCHES) == ["morbench.diagnosis", "morbench.diagnosis.oefit",
                                   "morbench.diagnosis.simulate"]


#: what each plugin folder must not import (an identifier may use its own bench's helpers,
#: ``morbench.identification``: the option specs and the output-error front end)
FORBIDDEN = {"reducers": BENCHES, "identifiers": ("morbench.diagnosis",
                                                  "morbench.identification.f18")}


@pytest.mark.parametrize("folder", ["reducers", "identifiers"])
def test_plugins_import_no_bench_and_no_other_plugin(folder):
    files = sorted((ROOT / folder).glob("*.py"))
    assert len(files) >= 5
    for f in files:
        if f.name == "__init__.py":
            continue
        names = _imports_of(f)
        assert not _hits(names, FORBIDDEN[folder]), (f.name, _hits(names, FORBIDDEN[folder]))
        assert not _hits(names, PLUGINS), (f.name, _hits(names, PLUGINS))


def test_the_core_imports_no_bench_and_no_plugin():
    files: list[Path] = []
    for pkg in CORE_PACKAGES:
        files += sorted((ROOT / "morbench" / pkg).rglob("*.py"))
    checked = 0
    for f in files:
        if module_name(f) in FRONT_ENDS:
            continue
        names = _imports_of(f)
        bad = _hits(names, BENCHES + PLUGINS)
        assert not bad, (module_name(f), bad)
        checked += 1
    assert checked > 40


@functools.cache
def _closure(start: str) -> frozenset[str]:
    """The morbench modules ``start`` imports, transitively (through files in the tree)."""
    seen: set[str] = set()
    todo = [start]
    while todo:
        mod = todo.pop()
        if mod in seen:
            continue
        path = ROOT.joinpath(*mod.split("."))
        f = path / "__init__.py" if path.is_dir() else path.with_suffix(".py")
        if not f.is_file():
            continue
        seen.add(mod)
        todo += [n for n in _imports_of(f) if n.startswith("morbench")]
    return frozenset(seen)


def test_the_output_error_engine_reaches_no_bench_plugin_or_method_family():
    reach = _closure("morbench.core.outputerror")
    assert "morbench.core.outputerror.simulate" in reach and "morbench.core.rational" in reach
    bad = _hits(reach, BENCHES + PLUGINS + METHOD_FAMILIES)
    assert not bad, bad


def test_its_users_call_the_engine():
    """timefit, oracle, the oe identifier's front end and the diagnosis fitter import it."""
    for rel in ("reducers/timefit.py", "reducers/oracle.py",
                "morbench/identification/outputerror.py", "morbench/diagnosis/oefit.py",
                "morbench/diagnosis/simulate.py"):
        names = _imports_of(ROOT / rel)
        assert _hits(names, ("morbench.core.outputerror",)), rel


@pytest.mark.parametrize("plugin", ["reducers/timefit.py", "reducers/oracle.py",
                                    "identifiers/oe.py"])
def test_the_engines_users_reach_no_diagnosis_module_even_transitively(plugin):
    reach: set[str] = set()
    for name in _imports_of(ROOT / plugin):
        if name.startswith("morbench"):
            reach |= _closure(name)
    assert ("morbench.core.outputerror.linear" in reach
            or "morbench.core.outputerror.varpro" in reach)
    assert not _hits(reach, ("morbench.diagnosis",)), _hits(reach, ("morbench.diagnosis",))



def _top_level_imports(path: Path) -> set[str]:
    """The modules imported by ``path``'s module-level statements (not inside functions)."""
    out: set[str] = set()
    for node in ast.parse(path.read_text(encoding="utf-8")).body:
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and not node.level and node.module:
            out.add(node.module)
    return out


@pytest.mark.parametrize("folder", ["morbench/diagnosis", "morbench/identification",
                                    "identifiers"])
def test_the_diagnosis_and_identification_rooms_never_import_pymor(folder):
    """CI runs these rooms' tests once, in the venv without pyMOR (``.ci/run``).  That is
    sound because importing them never imports pyMOR: no module they reach, transitively,
    imports ``pymor`` at module level (the bridge and ``SparsePlant.to_pymor`` import it on
    demand, inside functions, and are tested in CI's pyMOR venv)."""
    reach: set[str] = set()
    for f in sorted((ROOT / folder).rglob("*.py")):
        reach |= {module_name(f)} | {r for n in _imports_of(f) if n.startswith("morbench")
                                     for r in _closure(n)}
    assert len(reach) > 5
    for mod in sorted(reach):
        path = ROOT.joinpath(*mod.split("."))
        f = path / "__init__.py" if path.is_dir() else path.with_suffix(".py")
        if f.is_file():
            bad = _hits(_top_level_imports(f), ("pymor",))
            assert not bad, (folder, mod, bad)


def test_importing_the_rooms_loads_no_pymor_module():
    """The same at run time, in a fresh interpreter (meaningful in CI's pyMOR venv)."""
    import subprocess
    import sys
    code = ("import sys, morbench, morbench.diagnosis, morbench.identification, "
            "morbench.diagnosis.iterate, morbench_identifiers.oe, morbench_identifiers.srivc; "
            "print(sorted(m for m in sys.modules if m.split('.')[0] == 'pymor'))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "[]", out
