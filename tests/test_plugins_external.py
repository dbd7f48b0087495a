"""A reducer from a separately installed package, found through the entry point."""

import json
from pathlib import Path

import pytest
from clirun import install_fixture, morbench_subprocess

FIXTURE = Path(__file__).parent / "fixtures" / "thirdparty"


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    return install_fixture(FIXTURE, tmp_path_factory.mktemp("site"))


_morbench = morbench_subprocess


def test_third_party_reducer_is_listed_and_runs(installed):
    proc = _morbench(installed, "reducers", "--json")
    assert proc.returncode == 0, proc.stderr
    names = {r["name"]: r for r in json.loads(proc.stdout)}
    assert "modal" in names and names["modal"]["available"]
    proc = _morbench(installed, "run", "--case", "H3", "--reducer", "modal", "--band", "default",
                     "--json")
    assert proc.returncode == 0, proc.stderr
    (row,) = json.loads(proc.stdout)
    assert row["reducer"] == "modal" and row["order"] == 3
    assert row["dc_gain_error"] < 1e-9  # its DC correction
    assert row["ser_f_db"] > 3.0


def test_without_the_package_the_reducer_is_unknown():
    proc = morbench_subprocess(None, "run", "--case", "H3", "--reducer", "modal")
    assert proc.returncode == 2
    assert "unknown reducer 'modal'" in proc.stderr
