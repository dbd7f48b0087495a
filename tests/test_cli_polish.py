"""MORBENCH_CASES entries, sweep options per mode, and the diagnose --add significance warning."""

import json
import os
from pathlib import Path

import pytest
from clirun import refused, run

import morbench
from morbench.core.errors import MorbenchError
from morbench.reduction import cases

DEMOS = Path(morbench.__file__).resolve().parents[1] / "cases" / "demos"
DATA = DEMOS / "f18_actuator.csv"
MODEL = DEMOS / "f18_actuator.model.json"



# --- MORBENCH_CASES -------------------------------------------------------------------------
def test_missing_cases_folder_is_refused(capsys, monkeypatch, tmp_path):
    missing = tmp_path / "nope"
    monkeypatch.setenv("MORBENCH_CASES", str(missing))
    with pytest.raises(MorbenchError, match="does not exist; fix the path or unset"):
        cases.names()
    err = refused(capsys, "cases", fragment=f"MORBENCH_CASES entry '{missing}'")
    assert "unset MORBENCH_CASES" in err
    refused(capsys, "score", "--case", "H2", "--model", "published:BR", fragment=str(missing))


def test_cases_entry_that_is_a_file_is_refused(capsys, monkeypatch, tmp_path):
    f = tmp_path / "H7.toml"
    f.write_text("")
    monkeypatch.setenv("MORBENCH_CASES", str(f))
    refused(capsys, "cases", fragment="is not a directory")


def test_empty_cases_entries_stay_allowed(capsys, monkeypatch, tmp_path):
    monkeypatch.setenv("MORBENCH_CASES", str(tmp_path) + os.pathsep)
    code, out, err = run(capsys, "cases", "--json")
    assert code == 0, err
    assert "H1" in {c["name"] for c in json.loads(out)}
    monkeypatch.setenv("MORBENCH_CASES", os.pathsep)
    assert "H1" in cases.names()


# --- sweep: each mode's options are refused in the other ------------------------------------
@pytest.mark.parametrize("args, fragment", [
    (["--study", "shen-ch2", "--case", "H3"], "--case does not apply to --study"),
    (["--study", "shen-ch2", "--nsr", "0,5", "--seeds", "3"], "--nsr, --seeds do not apply"),
    (["--case", "H3", "--reducer", "bt", "--runs", "5"], "--runs applies only to --study"),
    (["--case", "H3", "--reducer", "bt", "--seed", "1", "--exact-weights"],
     "--seed, --exact-weights apply only to --study"),
])
def test_sweep_refuses_options_of_the_other_mode(capsys, args, fragment):
    refused(capsys, "sweep", *args, fragment=fragment)


def test_sweep_defaults_still_apply(capsys):
    code, out, err = run(capsys, "sweep", "--case", "H3", "--reducer", "bt", "--seeds", "2",
                         "--json", "--quiet", "--workers", "1")
    assert code == 0, err
    rows = json.loads(out)
    assert [(r["nsr_percent"], r["runs"]) for r in rows] == [(0.0, 2)]


# --- diagnose --add: warn when the data do not support the effect ---------------------------
def test_add_without_support_warns_but_succeeds(capsys):
    code, out, err = run(capsys, "diagnose", DATA, "--model", MODEL, "--add", "offset", "--json")
    assert code == 0, err
    r = json.loads(out)
    assert r["after"]["significant"] is False
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    assert lines[0].startswith("morbench: warning: adding offset improved SER by only")
    assert lines[0].endswith("the data do not support it")


def test_add_beaten_by_a_higher_order_linear_model_warns(capsys):
    code, out, err = run(capsys, "diagnose", DATA, "--model", MODEL, "--add", "resonance")
    assert code == 0, err
    assert "after:" in out
    assert len(err.strip().splitlines()) == 1
    assert "one order higher fits better" in err and "do not support it" in err


def test_supported_add_is_silent(capsys):
    code, out, err = run(capsys, "diagnose", DATA, "--model", MODEL, "--add", "lag", "--json")
    assert code == 0, err
    assert json.loads(out)["after"]["significant"] is True
    assert err == ""
