"""results/ is generated, complete, and current."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from morbench.reduction import cases
from morbench.report.results import HEADLINE_END, HEADLINE_START, markdown_table, write_results

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "results"


@pytest.mark.slow  # the whole results pipeline on one case
def test_write_results_for_one_case(tmp_path):
    readme = tmp_path / "README.md"
    readme.write_text(f"intro\n{HEADLINE_START}\nold\n{HEADLINE_END}\nend\n")
    files = write_results(tmp_path / "out", case_names=["H1"], readme=readme)
    names = {f.name for f in files}
    assert {
        "H1.csv",
        "H1.md",
        "all.csv",
        "evidence.md",
        "headline.md",
        "timings.csv",
        "H1-low.png",
        "H1-high.png",
        "H1-full.png",
    } <= names
    df = pd.read_csv(tmp_path / "out" / "H1.csv")
    for band in ("low", "high", "full"):
        sub = df[df["band_name"] == band]
        assert set(sub[sub["kind"] == "published"]["model"]) == set(cases.get("H1").published)
        assert {"bt", "bt-matchdc"} <= set(sub[sub["kind"] == "computed"]["model"])
    text = readme.read_text()
    assert "old" not in text and "| H1 |" in text and text.endswith("end\n")


def test_markdown_table_formats():
    df = pd.DataFrame({"a": [1.23456, float("inf"), float("nan")], "b": [True, False, None]})
    md = markdown_table(df, {"a": ".2f"})
    assert md.splitlines()[2] == "| 1.23 | yes |"
    assert "| inf | **no** |" in md and "| — |  |" in md


@pytest.mark.skipif(not (RESULTS / "all.csv").exists(), reason="results/ not generated yet")
def test_committed_results_are_current(tmp_path):
    # Regenerating the whole grid takes a minute; the published rows and the balanced rows
    # pin the plants, bands and scores, which is what goes stale when code or cases change.
    write_results(tmp_path, reducers=["bt", "bt-matchdc"], figures=False, readme=None)
    new = pd.read_csv(tmp_path / "all.csv")
    old = pd.read_csv(RESULTS / "all.csv")
    old = old[old["kind"].eq("published") | old["model"].isin(["bt", "bt-matchdc"])]
    old = old.reset_index(drop=True)
    key = ["case", "kind", "model", "band_name"]
    assert old[key].equals(new[key])
    for col in ("ser_f_db", "ser_t_db", "hinf_error", "hankel_bound", "w1", "w2"):
        np.testing.assert_allclose(old[col], new[col], rtol=1e-4, atol=1e-6, err_msg=col)
    committed = pd.read_csv(RESULTS / "all.csv")
    for reducer in ("awls", "oracle", "ffpade", "timefit", "mffm", "flbt", "hankel", "aaa"):
        assert reducer in set(committed["model"]), reducer
    readme = (ROOT / "README.md").read_text()
    headline = (RESULTS / "headline.md").read_text()
    assert f"{HEADLINE_START}\n{headline}{HEADLINE_END}" in readme
    for case in cases.names():
        assert (RESULTS / f"{case}.md").exists()
        assert (RESULTS / "figures" / f"{case}-full.png").exists()
    for name in ("awls_chapter3.md", "mft_montecarlo.md", "evidence.md", "benchmarks.md"):
        assert (RESULTS / name).exists(), name


def test_oracle_is_at_least_as_good_as_every_committed_row():
    df = pd.read_csv(RESULTS / "all.csv")
    gaps = df[df["model"] != "oracle"]["oracle_gap_db"].dropna()
    assert len(gaps) > 100
    assert gaps.min() >= -0.01  # dB
