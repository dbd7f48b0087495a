"""Identifiers from a separately installed package, found through the entry point."""

import json
import subprocess
import sys
from pathlib import Path

import pytest
from clirun import install_fixture, morbench_subprocess

FIXTURE = Path(__file__).resolve().parents[1] / "fixtures" / "thirdparty_ident"


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    env = install_fixture(FIXTURE, tmp_path_factory.mktemp("site"))
    return env | {"OMP_NUM_THREADS": "1"}


_morbench = morbench_subprocess


def test_third_party_identifiers_are_listed_and_run_beside_the_builtin(installed):
    proc = _morbench(installed, "identifiers", "--json")
    assert proc.returncode == 0, proc.stderr
    names = {r["name"] for r in json.loads(proc.stdout)}
    assert {"eqerr", "broken", "awls", "oe"} <= names
    proc = _morbench(installed, "identify", "--case", "shen24-x0zero", "--identifier",
                     "eqerr,broken,wls", "--nsr", "12.7", "--runs", "4", "--json")
    assert proc.returncode == 0, proc.stderr
    rows = {(r["identifier"], r["param"]): r for r in json.loads(proc.stdout)}
    # finite-difference equation error is biased (measured a0 ~ 7.6 at 12.7 % NSR) but runs
    assert rows[("eqerr", "a0")]["runs"] == 4 and rows[("eqerr", "a0")]["mean"] is not None
    # the broken plugin is four failed runs with its reason; the grid went on
    b = rows[("broken", "a0")]
    assert b["runs"] == 0 and b["failed"] == 4 and "broken on purpose" in b["failure"]
    assert rows[("wls", "b0")]["runs"] == 4


def test_third_party_identifier_through_fit(installed):
    code = ("import numpy as np, morbench; t = np.arange(2560) / 256.0; u = np.sin(t**2 / 5); "
            "import control as ct; y = ct.forced_response(ct.tf([5], [1, 3, 8]), t, u).outputs; "
            "m = morbench.fit(t, u, y, 2, 'eqerr', num_degree=0); "
            "print(m.info.params.round(1).tolist())")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=False, env=installed)
    assert proc.returncode == 0, proc.stderr
    a0, a1, b0 = json.loads(proc.stdout)
    assert abs(a0 - 8) < 0.5 and abs(a1 - 3) < 0.3 and abs(b0 - 5) < 0.3


def test_without_the_package_the_identifier_is_unknown():
    proc = morbench_subprocess(None, "identify", "--identifier", "eqerr")
    assert proc.returncode == 2 and "unknown identifier 'eqerr'" in proc.stderr
