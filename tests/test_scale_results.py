"""The scale family tables (morbench/studies/scale_results.py): a row for every reducer, refusals
with
their reason, peers without pyMOR, byte-identical tables, times apart."""

import math

import numpy as np
import pandas as pd
import pytest
from morbench_cases.scale import heat_rod, mass_spring_chain

import morbench
from morbench.core.bands import Band
from morbench.core.plants import SparsePlant
from morbench.core.score import frequency_grid, ser_f
from morbench.reduction.pymor_bridge import PYMOR_AVAILABLE
from morbench.studies.scale_results import (
    PYMOR_MISSING,
    ScalePlant,
    family,
    table_stem,
    write_scale,
)

STEM = table_stem()  # scale.* without pyMOR, scale_pymor.* with it
REDUCERS = ["awls", "flbt", "hankel", "bt", "loewner", "timefit"]


def _small():
    def rod():
        return SparsePlant(*heat_rod(300), max_dense_mb=0.1)  # a dense copy is 0.72 MB

    def chain():
        e, a, b, c, d = mass_spring_chain(60)
        return SparsePlant(a, b, c, d, e, max_dense_mb=0.1)

    return [ScalePlant("rod-300", "heat rod", rod, 6, Band(0.01, 1.0, "band")),
            ScalePlant("chain-120", "mass-spring chain", chain, 6, Band(0.3, 3.0, "band"))]


@pytest.fixture(scope="module")
def tables(tmp_path_factory):
    a, b = tmp_path_factory.mktemp("a"), tmp_path_factory.mktemp("b")
    write_scale(a, members=_small(), reducers=REDUCERS)
    write_scale(b, members=_small(), reducers=REDUCERS)
    return a, b


def test_every_reducer_and_peer_has_a_row_per_plant(tables):
    df = pd.read_csv(tables[0] / f"{STEM}.csv")
    assert len(df) == 2 * (len(REDUCERS) + 2)
    for plant in ("rod-300", "chain-120"):
        sub = df[df["plant"] == plant]
        assert set(sub["model"]) == set(REDUCERS) | {"pyMOR BTReductor",
                                                      "pyMOR IRKAReductor (tol 1e-4)"}


def test_densifying_methods_are_refused_with_the_reason(tables):
    df = pd.read_csv(tables[0] / f"{STEM}.csv").set_index(["plant", "model"])
    for m in ("hankel", "timefit"):
        note = df.loc[("rod-300", m), "note"]
        assert note.startswith("failed:") and "MB limit" in note and "dense" in note
        assert math.isnan(df.loc[("rod-300", m), "ser_f_db"])
    if not PYMOR_AVAILABLE:  # bt densifies without pyMOR's low-rank BT; the peers say why
        assert "MB limit" in df.loc[("rod-300", "bt"), "note"]
        assert df.loc[("rod-300", "pyMOR BTReductor"), "note"] == f"failed: {PYMOR_MISSING}"
        assert "pip install morbench[peers]" in PYMOR_MISSING


def test_scores_are_those_of_the_dense_tools(tables):
    """SER_f and the Hankel bound in the table against the dense plant's (python-control,
    SLICOT), recomputed here on a plant small enough to densify."""
    df = pd.read_csv(tables[0] / f"{STEM}.csv").set_index(["plant", "model"])
    rod = SparsePlant(*heat_rod(300))
    model = morbench.reduce(rod, 6, "flbt", band=(0.01, 1.0))
    dense = rod.to_statespace()
    row = df.loc[("rod-300", "flbt")]
    assert row["ser_f_db"] == pytest.approx(ser_f(dense, model, (0.01, 1.0)), abs=0.01)
    assert row["hankel_bound"] == pytest.approx(morbench.score.hankel_bound(dense, 6), rel=1e-5)
    assert row["hinf_error"] == pytest.approx(morbench.score.hinf_error(dense, model), rel=1e-4)
    assert row["stable"] and row["ser_f_db"] > 120  # flbt: 158.9 dB at 2e3..5e4 states
    assert df.loc[("rod-300", "awls"), "ser_f_db"] > 115  # 123.4-123.8 dB measured
    assert np.all(frequency_grid((0.01, 1.0)).size == 100)


def test_tables_are_byte_identical_and_times_are_apart(tables):
    a, b = tables
    for name in (f"{STEM}.csv", f"{STEM}.md"):
        assert (a / name).read_bytes() == (b / name).read_bytes(), name
    assert "time" not in pd.read_csv(a / f"{STEM}.csv").columns
    t = pd.read_csv(a / f"{STEM}_timings.csv")
    assert len(t) == 2 * (len(REDUCERS) + 2) and (t["time_s"] >= 0).all()
    md = (a / f"{STEM}.md").read_text()
    assert "## rod-300" in md and "## chain-120" in md


def test_a_plugin_that_raises_anything_is_a_failed_row(tmp_path, monkeypatch):
    import morbench_reducers.awls as awls

    def boom(self, *a, **k):
        raise KeyError("a bug in the plugin")

    monkeypatch.setattr(awls.AWLSReducer, "reduce", boom)
    write_scale(tmp_path, members=_small()[:1], reducers=["awls", "flbt"], peers=False)
    df = pd.read_csv(tmp_path / f"{STEM}.csv").set_index("model")
    assert df.loc["awls", "note"] == "failed: KeyError: 'a bug in the plugin'"
    assert df.loc["flbt", "stable"]


def test_the_family_is_the_issue_s():
    f = family()
    assert [m.name for m in f] == ["heat-rod-2000", "heat-rod-10000", "heat-rod-50000",
                                   "heat-rod-100000", "mass-spring-2000"]
    assert all(m.build is not None and m.order > 0 for m in f)


def test_each_environment_writes_its_own_files():
    assert STEM == ("scale_pymor" if PYMOR_AVAILABLE else "scale")
