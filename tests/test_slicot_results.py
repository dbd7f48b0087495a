"""results/slicot.md and .csv: every reducer a row, deterministic bytes (on building, small)."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from morbench.core.mimo_score import hankel_singular_values_mimo
from morbench.reduction.matrixcase import data_folder, get_matrix_case
from morbench.report.slicot import (
    SLICOT_FIELDS,
    SLICOT_HEADLINE_END,
    SLICOT_HEADLINE_START,
    write_slicot,
)
from morbench.report.slicot_figures import figure_name

ROOT = Path(__file__).resolve().parents[1]

REDUCERS = ["bt", "flbt", "hankel", "awls"]


@pytest.fixture(scope="module")
def building():
    c = get_matrix_case("building")
    if not c.available:
        pytest.skip(f"the SLICOT files are not in {data_folder()} (set MORBENCH_SHARED_DATA)")
    return c


@pytest.mark.slow  # the collection's table written twice, in this process and on two
def test_the_same_command_writes_the_same_bytes(building, tmp_path):
    a = write_slicot(tmp_path / "a", cases=("building",), reducers=REDUCERS)
    b = write_slicot(tmp_path / "b", cases=("building",), reducers=REDUCERS, workers=2)
    assert [p.name for p in a] == ["slicot.md", "slicot.csv"]
    for pa, pb in zip(a, b, strict=True):
        assert pa.read_bytes() == pb.read_bytes(), pa.name
    for r in building.orders:
        name = f"figures/{figure_name('building', r)}"
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes()


def test_every_reducer_and_order_has_a_row_and_bt_lies_in_its_bounds(building, tmp_path):
    md, csv = write_slicot(tmp_path, cases=("building",), reducers=REDUCERS)
    df = pd.read_csv(csv, dtype=str, keep_default_na=False)
    assert list(df.columns) == SLICOT_FIELDS
    for r in building.orders:
        got = df[df["order"] == str(r)]
        assert set(got["reducer"]) == set(REDUCERS)
        # flbt is band-aware: one model per band, each scored in its band
        assert sorted(got[got["reducer"] == "flbt"]["band"]) == ["dominant", "full"]
        bt = got[got["reducer"] == "bt"].iloc[0]
        hsv = hankel_singular_values_mimo(building.load().statespace())
        ratio = float(bt["hinf_over_sigma"])  # sigma_{r+1} <= error <= 2 sum_{k>r} sigma_k
        assert 1.0 <= ratio <= 2 * hsv[r:].sum() / hsv[r] * 1.001
        assert float(bt["ser_full_db"]) > 0 and float(bt["ser_dominant_db"]) > 0
        # awls (SISO only) runs on a 1 x 1 case: one model per band, and no stable order-r
        # model beats the Hankel bound sigma_{r+1} (AB13DD's tolerance 1e-10, margin 1e-6)
        awls = got[got["reducer"] == "awls"]
        assert sorted(awls["band"]) == ["dominant", "full"]
        assert all(v == "inf" or float(v) >= 1 - 1e-6 for v in awls["hinf_over_sigma"]), awls
    text = md.read_text(encoding="utf-8")
    assert text.startswith("# The SLICOT model-reduction collection") and "## Headline" in text
    assert "## Descriptor plants" in text and np.isfinite(ratio)
    assert "not run in this table" not in text


def test_the_sigma_plots_are_written_and_linked(building, tmp_path):
    md, _ = write_slicot(tmp_path, cases=("building",), reducers=["bt", "flbt"])
    text = md.read_text(encoding="utf-8")
    links = re.findall(r"\]\((figures/[^)]+\.png)\)", text)
    assert links == [f"figures/{figure_name('building', r)}" for r in building.orders]
    for link in links:
        png = (tmp_path / link).read_bytes()
        assert png.startswith(b"\x89PNG\r\n\x1a\n") and len(png) > 10_000, link


def test_the_headline_names_the_least_error_of_each_order(building, tmp_path):
    md, csv = write_slicot(tmp_path, cases=("building",), reducers=["bt", "hankel"],
                           figures=False)
    df = pd.read_csv(csv, dtype=str, keep_default_na=False)
    headline = [line for line in md.read_text().splitlines() if line.startswith("| building |")]
    cells = [c.strip() for c in headline[0].strip("|").split("|")]
    assert cells[:4] == ["building", "48", "1 x 1", "5 / 10 / 20"]
    for r, best in zip(building.orders, cells[4].split(" / "), strict=True):
        got = df[df["order"] == str(r)]
        least = got.loc[got["hinf_error"].astype(float).idxmin()]
        assert best == f"{least['hinf_over_sigma']} {least['reducer']}"
    assert cells[5] == " / ".join(df[df["reducer"] == "bt"]["hinf_over_sigma"])


def test_the_readme_shows_the_committed_headline():
    """The README's second table is the one results/slicot.md was written with."""
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    block = readme.split(SLICOT_HEADLINE_START)[1].split(SLICOT_HEADLINE_END)[0].strip()
    if not block:
        pytest.skip("the README's collection headline is empty: results/slicot.md has not been "
                    "regenerated since it was added (make results-peers)")
    assert block.startswith("| case | n | p x m | r |") and block.count("\n") >= 2
    assert block in (ROOT / "results" / "slicot.md").read_text(encoding="utf-8")
