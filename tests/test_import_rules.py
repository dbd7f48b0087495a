"""The layering rules of ARCHITECTURE.md, checked on the imports themselves (parsed by ``ast``).

* a plugin (reducer, identifier) imports the core, never another plugin and never a bench
  (``morbench.diagnosis``, ``morbench.identification``);
* the core and the reduction bench (``morbench/core``, ``morbench/reduction``) import no
  bench and no plugin, except the front ends that assemble everything (the package's
  public API, the CLI, the results writers);
* the output-error engine (``morbench/core/outputerror``) reaches no bench, plugin or method family
  even transitively;
* the core imports no room (reduction, identification, diagnosis, report, studies, cli) and no
  plugin; no library module imports a paper study (``morbench.studies``) except the results
  writer and the command line that run them.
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


#: the rooms of the package besides the core
ROOMS = ("morbench.reduction", "morbench.identification", "morbench.diagnosis", "morbench.report",
         "morbench.studies", "morbench.cli")
#: the callers of the paper studies: the results writer and the command line run them
STUDY_RUNNERS = {"morbench.report.results", "morbench.cli"}


def _room_files(*rooms: str) -> list[Path]:
    return [f for room in rooms for f in sorted((ROOT / "morbench" / room).rglob("*.py"))]


def test_the_core_imports_no_room():
    files = _room_files("core")
    assert len(files) > 40
    for f in files:
        bad = _hits(_imports_of(f), ROOMS + PLUGINS)
        assert not bad, (module_name(f), bad)


def test_studies_import_the_library_never_the_reverse():
    """No library module imports a study (``morbench.studies``), except the results writer
    and the command line, which run them; a study's shared piece lives in the library."""
    files = _room_files("core", "reduction", "identification", "diagnosis", "report", "cli")
    assert len(files) > 100
    for f in files:
        if module_name(f) in STUDY_RUNNERS:
            continue
        bad = _hits(_imports_of(f), ("morbench.studies",))
        assert not bad, (module_name(f), bad)
    came_back = imported("from morbench.studies.denery_study import relative_scatter\n",
                         "morbench.diagnosis.multirecord")
    assert _hits(came_back, ("morbench.studies",))  # what the rule would catch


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
                                    "identifiers/output_error.py"])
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
            "morbench.diagnosis.iterate, morbench_identifiers.output_error, "
            "morbench_identifiers.srivc; "
            "print(sorted(m for m in sys.modules if m.split('.')[0] == 'pymor'))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "[]", out


def _module_file(mod: str) -> Path | None:
    path = ROOT.joinpath(*mod.split("."))
    for f in (path / "__init__.py", path.with_suffix(".py")):
        if f.is_file():
            return f
    return None


def _type_checking(node: ast.AST) -> bool:
    test = getattr(node, "test", None)
    return isinstance(node, ast.If) and (
        (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING")
        or (isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"))


def _run_time_nodes(tree: ast.AST):
    """Every node of ``tree`` but those under ``if TYPE_CHECKING:`` (never run)."""
    todo = [tree]
    while todo:
        node = todo.pop()
        yield node
        if _type_checking(node):
            todo += node.orelse
        else:
            todo += list(ast.iter_child_nodes(node))


def import_edges(path: Path) -> list[tuple[str, str | None, int]]:
    """``(module, name, line)`` for every import statement of ``path`` that runs, wherever it is
    (module level and inside functions; not the annotations' ``if TYPE_CHECKING:`` imports):
    ``from a import b`` names the module ``a.b`` (name None) where that is a module of the
    tree, else the module ``a`` and the name ``b``; relative imports resolved."""
    mod = module_name(path)
    here = mod.split(".") if path.name == "__init__.py" else mod.split(".")[:-1]
    out: list[tuple[str, str | None, int]] = []
    for node in _run_time_nodes(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            out += [(a.name, None, node.lineno) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = here[: len(here) - node.level + 1]
                m = ".".join(base + ([node.module] if node.module else []))
            else:
                m = node.module or ""
            for a in node.names:
                sub = f"{m}.{a.name}"
                out.append((sub, None, node.lineno) if _module_file(sub)
                           else (m, a.name, node.lineno))
    return out


def import_graph(files: list[Path], inside: str) -> dict[str, set[str]]:
    """module -> the modules under ``inside`` it imports (anywhere in the file)."""
    graph = {module_name(f): set() for f in files}
    for f in files:
        me = module_name(f)
        graph[me] |= {m for m, _, _ in import_edges(f)
                      if (m == inside or m.startswith(inside + ".")) and m != me}
    return graph


def circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The import circles of ``graph``: its strongly connected components of more than one
    module (Tarjan's algorithm, iterative), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []
    for root in sorted(graph):
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = len(index)
        stack.append(root)
        on.add(root)
        while work:
            v, it = work[-1]
            w = next((w for w in it if w in graph), None)
            if w is not None:
                if w not in index:
                    index[w] = low[w] = len(index)
                    stack.append(w)
                    on.add(w)
                    work.append((w, iter(sorted(graph[w]))))
                elif w in on:
                    low[v] = min(low[v], index[w])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[v])
            if low[v] == index[v]:
                comp = []
                while True:
                    w = stack.pop()
                    on.discard(w)
                    comp.append(w)
                    if w == v:
                        break
                if len(comp) > 1:
                    out.append(sorted(comp))
    return out


def private_imports(files: list[Path]) -> list[str]:
    """``module:line name from other`` for every private (underscore) name one module of the
    tree imports from another (dunders aside)."""
    out = []
    for f in files:
        for m, name, line in import_edges(f):
            if (name and name.startswith("_") and not name.startswith("__")
                    and m.startswith("morbench")):
                out.append(f"{module_name(f)}:{line} {name} from {m}")
    return out


def test_the_circle_finder_sees_a_circle_through_a_function_level_import(tmp_path):
    g = {"p.a": {"p.b"}, "p.b": {"p.c"}, "p.c": {"p.a", "p.d"}, "p.d": set(), "p.e": {"p.e"}}
    assert circles(g) == [["p.a", "p.b", "p.c"]]
    assert circles({"p.a": {"p.b"}, "p.b": set()}) == []


#: the diagnosis's own modules, the grey-box engine ``lfr`` included
DIAGNOSIS_FILES = sorted((ROOT / "morbench" / "diagnosis").rglob("*.py"))


def test_the_diagnosis_has_no_import_circle():
    """record -> model -> simulate -> fit -> rank -> iterate -> report, one way: no module of
    the diagnosis imports, at module level or inside a function, one that imports it back
    (an effect with its own fitter names it through :meth:`Effect.fitter`, which is handed the
    classes it builds; ``diagnose`` is the front end above ``rank`` and ``iterate``)."""
    assert len(DIAGNOSIS_FILES) > 30
    graph = import_graph(DIAGNOSIS_FILES, "morbench.diagnosis")
    assert "morbench.diagnosis.rank" in graph["morbench.diagnosis.iterate"]  # the finder sees
    assert circles(graph) == []
    graph["morbench.diagnosis.rank"].add("morbench.diagnosis.iterate")  # what it would catch
    assert circles(graph) == [["morbench.diagnosis.iterate", "morbench.diagnosis.rank"]]


def test_the_diagnosis_imports_no_private_name_across_modules():
    assert private_imports(DIAGNOSIS_FILES) == []


#: compiled (numba) kernels kept whole: one hot loop each; split, they would rest on numba
#: inlining the pieces (not measured)
WHOLE_KERNELS = {("morbench.diagnosis.stickslip", "_friction_kernel"),
                 ("morbench.diagnosis.stickslip", "rk4_friction_chain")}


def test_no_diagnosis_function_is_over_80_lines():
    """Every function (and method) of the diagnosis, docstring included, is at most 80 lines
    long, but for the compiled kernels of :data:`WHOLE_KERNELS`."""
    long = []
    for f in DIAGNOSIS_FILES:
        for node in ast.walk(ast.parse(f.read_text(encoding="utf-8"))):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                n = node.end_lineno - node.lineno + 1
                if n > 80 and (module_name(f), node.name) not in WHOLE_KERNELS:
                    long.append(f"{module_name(f)}.{node.name}: {n} lines")
    assert long == []


#: every module of the package and of the plugin folders that install beside it
PACKAGE_FILES = sorted((ROOT / "morbench").rglob("*.py")) + [
    f for folder in PLUGINS for f in sorted((ROOT / folder).rglob("*.py"))]


def test_the_package_has_no_import_circle():
    """Across the rooms too (the results writer imports the rooms' table writers, and they
    print with :mod:`morbench.report.markdown`, never with the writer that runs them)."""
    assert len(PACKAGE_FILES) > 150
    graph = import_graph(PACKAGE_FILES, "morbench")
    assert "morbench.report.markdown" in graph["morbench.identification.tables"]
    assert circles(graph) == []


def test_the_package_imports_no_private_name_across_modules():
    assert private_imports(PACKAGE_FILES) == []


def test_no_function_of_the_package_is_over_100_lines():
    long = []
    for f in PACKAGE_FILES:
        for node in ast.walk(ast.parse(f.read_text(encoding="utf-8"))):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                n = node.end_lineno - node.lineno + 1
                if n > 100 and (module_name(f), node.name) not in WHOLE_KERNELS:
                    long.append(f"{module_name(f)}.{node.name}: {n} lines")
    assert long == []
