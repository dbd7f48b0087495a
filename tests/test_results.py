"""results/ is generated, complete, and current."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from morbench import cases
from morbench.report import HEADLINE_END, HEADLINE_START, markdown_table, write_results

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "results"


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
    write_results(tmp_path, figures=False, readme=None)
    old = pd.read_csv(RESULTS / "all.csv")
    new = pd.read_csv(tmp_path / "all.csv")
    assert list(old.columns) == list(new.columns)
    assert old[["case", "kind", "model", "band_name"]].equals(
        new[["case", "kind", "model", "band_name"]]
    )
    for col in ("ser_f_db", "ser_t_db", "hinf_error", "hankel_bound"):
        np.testing.assert_allclose(old[col], new[col], rtol=1e-4, atol=1e-6, err_msg=col)
    readme = (ROOT / "README.md").read_text()
    headline = (RESULTS / "headline.md").read_text()
    assert f"{HEADLINE_START}\n{headline}{HEADLINE_END}" in readme
    for case in cases.names():
        assert (RESULTS / f"{case}.md").exists()
        assert (RESULTS / "figures" / f"{case}-full.png").exists()
