"""pyMOR peers (irka, vf, loewner): unavailable cleanly without pyMOR, run on H1..H6 with it."""

import importlib.util

import control as ct
import numpy as np
import pytest
from morbench_reducers.pymor_peers import IRKAReducer, LoewnerReducer, VectorFittingReducer

from morbench.core.errors import MorbenchError
from morbench.core.systems import is_stable
from morbench.reduction import cases

NAMES = ["H1", "H2", "H3", "H4", "H5", "H6"]
CLASSES = [IRKAReducer, VectorFittingReducer, LoewnerReducer]
HAVE_PYMOR = importlib.util.find_spec("pymor") is not None


def test_metadata_and_availability_flags():
    names = {cls.name for cls in CLASSES}
    assert names == {"irka", "vf", "loewner"}
    for cls in CLASSES:
        r = cls()
        assert r.needs == "plant" and r.description
        assert isinstance(cls.available, bool) and isinstance(cls.unavailable_reason, str)
        assert cls.available == HAVE_PYMOR
        assert (cls.unavailable_reason == "") == cls.available
    assert not IRKAReducer.uses_band and VectorFittingReducer.uses_band and LoewnerReducer.uses_band


def test_missing_pymor_raises_a_clear_error(monkeypatch):
    # simulate an environment without pyMOR (whether or not it is installed here)
    from morbench.reduction import pymor_bridge

    real_import = pymor_bridge.importlib.import_module

    def fake_import(name, *a, **k):
        if name.startswith("pymor"):
            raise ModuleNotFoundError("No module named 'pymor'")
        return real_import(name, *a, **k)

    monkeypatch.setattr(pymor_bridge.importlib, "import_module", fake_import)
    h3 = cases.get("H3")
    for cls in CLASSES:
        with pytest.raises(MorbenchError, match=r"unavailable.*pip install 'morbench\[peers\]'"):
            cls().reduce(h3.plant, 3, case=h3)


def test_bad_input_is_refused_before_pymor_is_needed():
    h3 = cases.get("H3")
    for cls in CLASSES:
        with pytest.raises(MorbenchError, match="takes no option"):
            cls().reduce(h3.plant, 3, case=h3, typo=1)
        with pytest.raises(MorbenchError, match="between 1 and 5"):
            cls().reduce(h3.plant, 6, case=h3)


@pytest.mark.parametrize("name", NAMES)
def test_peers_run_on_every_plant(name):
    pytest.importorskip("pymor", reason="pyMOR not installed: pip install 'morbench[peers]'")
    c = cases.get(name)
    for cls in CLASSES:
        red = cls().reduce(c.plant, c.order, case=c)
        assert isinstance(red, ct.StateSpace) and red.nstates == c.order, cls.name
        for m in (red.A, red.B, red.C, red.D):
            assert np.isrealobj(m) and np.all(np.isfinite(m))
        if cls is not LoewnerReducer:  # IRKA from BT and pyMOR's VF keep poles in the LHP
            assert is_stable(red), cls.name


def test_irka_is_h2_better_than_bt_where_it_converges():
    pytest.importorskip("pymor", reason="pyMOR not installed: pip install 'morbench[peers]'")
    c = cases.get("H3")
    s = ct.ss(c.plant)
    bt = ct.balred(s, 3, method="truncate")
    ir = IRKAReducer().reduce(c.plant, 3)
    assert ct.norm(s - ir, p=2) <= ct.norm(s - bt, p=2) * (1 + 1e-6)


def test_band_aware_peers_need_a_band():
    pytest.importorskip("pymor", reason="pyMOR not installed: pip install 'morbench[peers]'")
    h3 = cases.get("H3")
    for cls in (VectorFittingReducer, LoewnerReducer):
        with pytest.raises(MorbenchError, match="needs a band"):
            cls().reduce(h3.plant, 3)


def test_with_pymor_every_peer_gives_a_row_on_every_case_and_band():
    pytest.importorskip("pymor", reason="pyMOR not installed: pip install 'morbench[peers]'")
    from morbench.reduction.harness import run_grid

    all_cases = [cases.get(n) for n in NAMES]
    peers = [cls.name for cls in CLASSES]
    rows = run_grid(all_cases, peers, with_published=False, workers=1)
    got = {(r["case"], r["model"], r["band_name"]) for r in rows}
    want = {(c.name, p, b) for c in all_cases for p in peers for b in c.band_names}
    assert got == want
    failed = [r for r in rows if str(r["note"]).startswith("failed")]
    assert all(len(r["note"]) > len("failed: ") for r in failed)  # a failed row says why
    assert not [r for r in failed if "ImportError" in r["note"]]
