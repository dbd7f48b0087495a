"""The sealed reducer seam: reduce(plant, order, band, settings), settings resolved once by the
core, the case never passed; the reduction guide's minimal plugin runs as printed."""

import re
from pathlib import Path

import control as ct
import numpy as np
import pytest

import morbench
from morbench.core import plugins
from morbench.core.errors import MorbenchError
from morbench.core.plugins import Option, ReducerBase, call_reducer, resolve_settings
from morbench.reduction import cases
from morbench.reduction.harness import computed_rows

GUIDE = Path(__file__).resolve().parents[1] / "docs" / "reduction-bench.md"


def readme_plugin():
    text = GUIDE.read_text(encoding="utf-8")
    block = re.search(r"A complete minimal plugin:\n\n```python\n(.*?)```", text, re.S).group(1)
    assert len(block.strip().splitlines()) < 15
    ns: dict = {}
    exec(compile(block, "docs/reduction-bench.md", "exec"), ns)
    return ns["Truncate"]()


def test_the_readme_minimal_plugin_runs_through_the_api_and_the_harness():
    red = readme_plugin()
    h3 = cases.get("H3")
    m = morbench.reduce(h3.plant, 3, red, matchdc=True)
    ref = ct.balred(ct.ss(h3.plant), 3, method="matchdc")
    np.testing.assert_allclose(m.dcgain(), ref.dcgain(), rtol=1e-12)
    with pytest.raises(MorbenchError, match="option matchdc must be true or false"):
        morbench.reduce(h3.plant, 3, red, matchdc="yes")  # checked by the core, once
    rows = computed_rows(h3, red, [h3.band()])
    assert rows[0]["note"] == "" and np.isfinite(rows[0]["ser_f_db"])


class _Spy(ReducerBase):
    name = "spy"
    description = "records what it is given"
    uses_band = True
    option_spec = {"k": Option("int", lo=0)}
    case_settings = ("horizon", "awls", "published_models")
    seen: list = []

    def reduce(self, plant, order, band=None, settings=None):
        type(self).seen.append((band, dict(settings)))
        return ct.balred(ct.ss(plant), order)


def test_the_harness_passes_values_not_the_case():
    _Spy.seen = []
    h1 = cases.get("H1")
    computed_rows(h1, _Spy(), [h1.band("low"), h1.band("full")], options={"k": 2.0})
    (b_low, s_low), (b_full, s_full) = _Spy.seen
    assert b_low.name == "low" and b_full.name == "full"
    for s in (s_low, s_full):
        assert s["k"] == 2 and isinstance(s["k"], int)  # checked and coerced once
        assert s["horizon"] == h1.horizon
        assert [n for n, _ in s["published_models"]] == list(h1.published)
        assert not any(isinstance(v, cases.Case) for v in s.values())
    assert s_low["awls"].fs == 64.0 and "awls" not in s_full  # only a thesis band has one


def test_user_options_override_case_values_and_are_not_modified():
    h1 = cases.get("H1")
    opts = {"k": 1}
    s = resolve_settings(_Spy(), opts, case=h1, band=h1.band("low"))
    assert opts == {"k": 1}
    assert s["k"] == 1 and s["horizon"] == h1.horizon


class _Legacy:
    """A third-party reducer of the old keyword protocol (no settings parameter)."""

    name, description, needs = "legacy", "old protocol", "plant"
    got: dict = {}

    def reduce(self, plant, order, *, band=None, **options):
        type(self).got = dict(options, band=band)
        return ct.balred(ct.ss(plant), order)


def test_an_old_protocol_plugin_still_runs_with_its_options():
    h3 = cases.get("H3")
    out = call_reducer(_Legacy(), h3.plant, 3, h3.band(), {"tol": 1.0})
    assert out.nstates == 3 and _Legacy.got == {"tol": 1.0, "band": h3.band()}


def test_no_plugin_imports_another_and_the_core_imports_no_method_family():
    root = Path(__file__).resolve().parents[1]
    plugin_import = re.compile(r"^\s*(from|import) (morbench_reducers|\.)", re.M)
    for f in (root / "reducers").glob("*.py"):
        text = f.read_text(encoding="utf-8")
        assert not plugin_import.search(text), f.name
        assert "morbench.diagnosis" not in text, f.name  # (ast-checked: test_import_rules.py)
    for f in (root / "morbench").rglob("*.py"):
        assert "import morbench_reducers" not in f.read_text(encoding="utf-8"), f.name
        assert "from morbench_reducers" not in f.read_text(encoding="utf-8"), f.name
    assert ".mft" not in (root / "morbench" / "reduction" / "cases.py").read_text(encoding="utf-8")


def test_settings_and_keyword_options_together_are_refused():
    red = plugins.get_reducer("bt")
    h3 = cases.get("H3")
    with pytest.raises(MorbenchError, match="not both"):
        red.reduce(h3.plant, 3, None, {}, allow_unstable=True)
