"""results/slicot.md and .csv: every reducer a row, deterministic bytes (on building, small)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from morbench.core.mimo_score import hankel_singular_values_mimo
from morbench.reduction.matrixcase import data_folder, get_matrix_case
from morbench.report.slicot import SLICOT_FIELDS, write_slicot

REDUCERS = ["bt", "flbt", "hankel", "awls"]


@pytest.fixture(scope="module")
def building():
    c = get_matrix_case("building")
    if not c.available:
        pytest.skip(f"the SLICOT files are not in {data_folder()} (set MORBENCH_SHARED_DATA)")
    return c


@pytest.mark.slow  # the collection's table written twice
def test_the_same_command_writes_the_same_bytes(building, tmp_path):
    a = write_slicot(tmp_path / "a", cases=("building",), reducers=REDUCERS)
    b = write_slicot(tmp_path / "b", cases=("building",), reducers=REDUCERS)
    assert [p.name for p in a] == ["slicot.md", "slicot.csv"]
    for pa, pb in zip(a, b, strict=True):
        assert pa.read_bytes() == pb.read_bytes(), pa.name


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
        assert got[got["reducer"] == "awls"]["note"].iloc[0].startswith("not run in this table")
    text = md.read_text(encoding="utf-8")
    assert text.startswith("# The SLICOT model-reduction collection") and "## Headline" in text
    assert "## Descriptor plants" in text and np.isfinite(ratio)
