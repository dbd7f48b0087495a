"""the seam rules that the code's text must keep (docs/reducer_seam.md, the audit):
warnings are filtered only inside ``warnings.catch_warnings()``, the CLI's printer lives in
``morbench.core.output``, and the tests have one CLI runner (tests/clirun.py)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("morbench", "reducers", "identifiers", "cases")
FILTERS = {"simplefilter", "filterwarnings"}


def _sources(*folders: str) -> list[Path]:
    return sorted(p for f in folders for p in (ROOT / f).rglob("*.py"))


def _filters_outside_catch_warnings(tree: ast.AST) -> list[int]:
    """Line numbers of ``warnings.simplefilter/filterwarnings`` calls that no enclosing
    ``with warnings.catch_warnings()`` scopes (a global change of the user's filters)."""
    bad: list[int] = []

    def scoped(item: ast.withitem) -> bool:
        call = item.context_expr
        return (isinstance(call, ast.Call) and isinstance(call.func, ast.Attribute)
                and call.func.attr == "catch_warnings")

    def visit(node: ast.AST, inside: bool) -> None:
        if isinstance(node, ast.With | ast.AsyncWith):
            inside = inside or any(scoped(i) for i in node.items)
        if (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
                and node.func.attr in FILTERS and isinstance(node.func.value, ast.Name)
                and node.func.value.id == "warnings" and not inside):
            bad.append(node.lineno)
        for child in ast.iter_child_nodes(node):
            visit(child, inside if not isinstance(child, ast.FunctionDef | ast.Lambda)
                  else False)

    visit(tree, False)
    return bad


def test_the_checker_sees_a_global_filter_and_passes_a_scoped_one():
    glob = ast.parse("import warnings\nwarnings.simplefilter('ignore')\n")
    scoped = ast.parse("import warnings\nwith warnings.catch_warnings():\n"
                       "    warnings.simplefilter('ignore')\n")
    inner = ast.parse("import warnings\nwith warnings.catch_warnings():\n"
                      "    def f():\n        warnings.filterwarnings('ignore')\n")
    assert _filters_outside_catch_warnings(glob) == [2]
    assert _filters_outside_catch_warnings(scoped) == []
    assert _filters_outside_catch_warnings(inner) == [4]  # a function defined inside runs later


@pytest.mark.parametrize("path", _sources(*PACKAGES), ids=lambda p: str(p.relative_to(ROOT)))
def test_no_module_changes_the_warning_filters_globally(path):
    tree = ast.parse(path.read_text(encoding="utf-8"))
    assert _filters_outside_catch_warnings(tree) == [], (
        f"{path.relative_to(ROOT)}: warnings filtered outside warnings.catch_warnings()")


def _absolute(path: Path, node: ast.ImportFrom) -> str:
    """The module an ``ImportFrom`` in ``path`` names, relative imports resolved."""
    if node.level == 0:
        return node.module or ""
    package = list(path.relative_to(ROOT).with_suffix("").parts[:-1])
    base = package[: len(package) - (node.level - 1)]
    return ".".join([*base, *([node.module] if node.module else [])])


def test_no_module_imports_the_printer_back_from_the_cli():
    offenders = []
    for path in _sources("morbench"):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom) and _absolute(path, node) == "morbench.cli" \
                    and any(a.name == "_emit" for a in node.names):
                offenders.append(f"{path.relative_to(ROOT)}:{node.lineno}")
    assert offenders == [], f"import emit from morbench.output instead: {offenders}"


def test_the_tests_have_one_cli_runner():
    """Only tests/clirun.py re-implements ``main``'s handling (``args.func(args)``); every
    other test runs the CLI through it."""
    own = [str(p.relative_to(ROOT)) for p in _sources("tests")
           if p.name not in ("clirun.py", Path(__file__).name)
           and "args.func(" in p.read_text(encoding="utf-8")]
    assert own == []


@pytest.mark.parametrize("reducers, nsr, seeds, match", [
    ([], [0.0], [0], "names no reducer"),
    (["bt", "bt"], [0.0], [0], "--reducer lists bt more than once"),
    (["bt"], [5.0, 5.0], [0], "--nsr lists 5 more than once"),
    (["bt"], [-1.0], [0], "percentages >= 0"),
    (["bt"], [0.0], range(0), "selects no valid seed"),
    (["bt"], [0.0], range(10**9), "above the limit"),  # refused before a seed is listed
])
def test_the_sweep_checks_live_in_the_sweep_module(reducers, nsr, seeds, match):
    """`morbench sweep` only parses; the Python API refuses what the CLI refuses."""
    from morbench.core.errors import MorbenchError
    from morbench.reduction.sweep import reduction_sweep

    with pytest.raises(MorbenchError, match=match):
        reduction_sweep("H3", reducers, nsr, seeds)
