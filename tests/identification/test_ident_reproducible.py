"""The same command gives byte-identical identification tables : run times live
in a timings file of their own, and the records do not depend on the executor."""

import pandas as pd
import pytest

from morbench.cli import main
from morbench.core.limits import available_cores
from morbench.identification.results import write_ident_results

CASE = "shen24-x0random"  # random X0 and noise: every draw of the seeding is exercised


def _files(folder):
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())
            if p.suffix in (".md", ".csv") and p.name != "ident_timings.csv"}


def test_results_files_are_byte_identical_across_runs_and_workers(tmp_path):
    kw = dict(figures=False, runs=3, levels=[25.7], cases=[CASE])
    write_ident_results(tmp_path / "a", workers=1, **kw)
    write_ident_results(tmp_path / "b", workers=1, **kw)  # the same command again
    write_ident_results(tmp_path / "c", workers=2, **kw)
    a, b, c = (_files(tmp_path / x) for x in "abc")
    assert set(a) == {f"ident_{CASE}.md", f"ident_{CASE}.csv"}
    assert a == b == c
    assert "ms_per_fit" not in a[f"ident_{CASE}.md"].decode()
    tim = pd.read_csv(tmp_path / "a" / "ident_timings.csv")
    assert set(tim.columns) >= {"case", "identifier", "settings", "level", "ms_per_fit"}
    assert (tim["ms_per_fit"] > 0).all() and set(tim["identifier"]) >= {"awls", "oe"}


@pytest.mark.parametrize("workers", ["1", "2"])
def test_identify_cli_tables_are_byte_identical(capsys, tmp_path, workers):
    if int(workers) > available_cores():  # --workers above the cores is refused
        pytest.skip(f"--workers {workers} needs {workers} cores")
    argv = ["identify", "--case", CASE, "--identifier", "wls,awls", "--nsr", "25.7",
            "--runs", "4", "--quiet"]
    outs = []
    for k, w in enumerate(("1", workers)):
        csv, tim = tmp_path / f"t{k}.csv", tmp_path / f"time{k}.csv"
        assert main([*argv, "--workers", w, "--out", str(csv), "--timings", str(tim)]) == 0
        outs.append((capsys.readouterr().out, csv.read_bytes()))
        assert "ms_per_fit" in tim.read_text() and "ms_per_fit" not in outs[-1][0]
    assert outs[0] == outs[1]
