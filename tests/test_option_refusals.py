"""Every declared identifier option with a wrong value, through ``morbench fit`` and
``morbench identify``: exit 2, one line naming the option, no traceback, no "internal error";
and the smaller silent cases of a hostile user's probes, each a test that failed before.

The option sweep is built from the identifiers' own ``option_spec`` (a new option is swept
too); the records are made with scipy (``lsim``), not with morbench's simulator.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import control as ct
import numpy as np
import pytest
from clirun import refused, run
from scipy import signal

import morbench
from morbench.core.errors import MorbenchError
from morbench.core.plugins import Option
from morbench.core.signals import simulate
from morbench.diagnosis.effects import parse_adds
from morbench.identification.registry import available_identifiers, get_identifier

DEMOS = Path(morbench.__file__).resolve().parents[1] / "cases" / "demos"
CLEAN = DEMOS / "clean.csv"
ACT, ACT_MODEL = DEMOS / "f18_actuator.csv", DEMOS / "f18_actuator.model.json"
CASE = "shen24-x0zero"


def wrong_option_values(opt: Option) -> list[str]:
    """``-o`` values (JSON text, as typed) that ``opt`` must refuse."""
    if opt.kind == "bool":
        return ['"maybe"', "1"]
    if opt.kind == "str":
        return ['"bogus"', "5"] if opt.choices else ["5"]
    out = ['"abc"', "[1]"]
    if opt.kind == "int":
        out.append("2.5")
    if opt.lo is not None:
        out.append(repr(opt.lo if opt.lo_strict else opt.lo - 1))
    if opt.hi is not None:
        out.append(repr(opt.hi * 10 + 1))
    return out


def _option_probes() -> list:
    out = []
    for name in sorted(available_identifiers()):
        spec = getattr(get_identifier(name), "option_spec", None) or {}
        for key, opt in sorted(spec.items()):
            if opt.kind == "any":  # objects (start models, weights): the identifier's checks
                continue
            out += [pytest.param(name, key, v, id=f"{name}-{key}={v}")
                    for v in wrong_option_values(opt)]
    return out


OPTION_PROBES = _option_probes()


def test_the_option_sweep_covers_the_identifiers():
    names = {p.values[0] for p in OPTION_PROBES}
    assert {"awls", "ls", "wls", "oe", "srivc", "awls-mimo", "combined"} <= names
    assert len(OPTION_PROBES) > 100


@pytest.mark.parametrize("name, key, value", OPTION_PROBES)
def test_fit_refuses_a_wrong_identifier_option(capsys, name, key, value):
    err = refused(capsys, "fit", CLEAN, "--order", 2, "--method", name, "-o", f"{key}={value}",
                  fragment=key)
    assert "internal error" not in err


@pytest.mark.parametrize("name, key, value", OPTION_PROBES)
def test_identify_refuses_a_wrong_identifier_option(capsys, name, key, value):
    err = refused(capsys, "identify", "--case", CASE, "--identifier", name, "--runs", 2,
                  "--nsr", 10, "-o", f"{name}.{key}={value}", fragment=key)
    assert "internal error" not in err and "reducer" not in err


# --- options accepted without a word before ---------------------------------------------------

@pytest.mark.parametrize("argv, fragment", [
    (["-o", "intersample=bogus"], "intersample"),  # was TypeError: multiple values
    (["-o", "intersample=foh", "--intersample", "zoh"], "give the hold once"),
    (["--method", "oe", "-o", "max_nfev=0"], "max_nfev must be an integer >= 1"),
    (["--method", "oe", "-o", "max_nfev=1000000"], "<= 100000"),  # the declared bound
    (["--nu", "-1"], "this data has one output: drop --nu"),
    (["--nu", "2"], "this data has one output: drop --nu"),
])
def test_fit_option_refusals(capsys, argv, fragment):
    err = refused(capsys, "fit", CLEAN, "--order", 2, *argv, fragment=fragment)
    assert "internal error" not in err


def test_fit_awls_mimo_on_one_output_prints_its_model(capsys):
    code, out, err = run(capsys, "fit", CLEAN, "--order", 2, "--method", "awls-mimo",
                         "--intersample", "foh")  # awls reads the input as smooth: FOH only
    assert code == 0, err  # was KeyError 'wb' when printing
    assert out.startswith("num [") and "SER" in out


@pytest.mark.parametrize("name", ["x.csv", "x.CSV", "x.txt"])
def test_fit_save_refuses_a_data_file_name(capsys, tmp_path, name):
    err = refused(capsys, "fit", CLEAN, "--order", 2, "--save", tmp_path / name,
                  fragment="written as JSON")
    assert "x.json" in err
    assert not (tmp_path / name).exists()


@pytest.mark.parametrize("option", ["bogus.x=1", "awls.fb=0.4"])
def test_identify_refuses_options_for_an_identifier_it_does_not_run(capsys, option):
    refused(capsys, "identify", "--case", CASE, "--identifier", "ls", "--runs", 2, "--nsr", 10,
            "-o", option, fragment=option.split(".")[0])


def _two_outputs(tmp_path, scale2: float) -> Path:
    rng = np.random.default_rng(0)
    t = np.arange(400) * 0.05
    u = rng.standard_normal(t.size)
    y1 = signal.lsim(([2.0], [1.0, 3.0, 2.0]), u, t)[1]
    y2 = signal.lsim(([1.0], [1.0, 3.0, 2.0]), u, t)[1] * scale2
    p = tmp_path / "two.csv"
    np.savetxt(p, np.column_stack([t, u, y1, y2]), delimiter=",", header="t,u,y1,y2",
               comments="", fmt="%.17g")
    return p


def test_fit_with_an_output_at_1e_301_is_refused_like_one_output(capsys, tmp_path):
    # was "SER y2 nan dB" and exit 0
    refused(capsys, "fit", _two_outputs(tmp_path, 1e-301), "--order", 2,
            fragment="the output y (column 2) varies by")


def test_simulate_at_dt_1e_12_matches_scipy():
    """The fitted model of a 1e-12 s record (poles ~1e12 rad/s, numerator ~1e24): simulate()
    returned zeros (the time scaling left a 5e-25 numerator the realization dropped)."""
    num, den = [1.3622e9, 1.99187e24], [1.0, 2.98768e12, 1.99267e24]
    t = np.arange(400) * 5e-14
    u = np.sin(1e12 * t) + 0.3 * np.sin(3.1e12 * t)
    # the companion form written out (scipy's tf normalization warns on these coefficients)
    A = np.array([[0.0, 1.0], [-den[2], -den[1]]])
    B, C, D = np.array([[0.0], [1.0]]), np.array([[num[1], num[0]]]), np.zeros((1, 1))
    ref_foh = signal.lsim((A, B, C, D), u, t, interp=True)[1]
    ref_zoh = signal.dlsim(signal.cont2discrete((A, B, C, D), t[1], method="zoh"), u)[1][:, 0]
    for method, ref in (("foh", ref_foh), ("zoh", ref_zoh)):
        y = simulate(ct.tf(num, den), t, u, method=method)
        # tolerance: both are exact discretizations; 1e-9 of the peak covers their rounding
        np.testing.assert_allclose(y, ref, rtol=0, atol=1e-9 * np.max(np.abs(ref)))


def test_fit_at_dt_1e_12_reports_the_model_ser(capsys, tmp_path):
    """The same record at dt = 1 ms and at 1e-12 s (time axis scaled): the SER from rest is
    the same number, not "0.00 dB" (the model itself was already right)."""
    rng = np.random.default_rng(1)
    t = np.arange(600) * 1e-3
    u = np.repeat(rng.standard_normal(60), 10)
    y = signal.lsim(([2.0e6], [1.0, 2.0e3, 2.0e6]), u, t, interp=False)[1]
    y = y + 1e-3 * np.std(y) * rng.standard_normal(t.size)
    sers = []
    for scale in (1.0, 1e-9):
        p = tmp_path / f"r{scale:g}.csv"
        np.savetxt(p, np.column_stack([t * scale, u, y]), delimiter=",", header="t,u,y",
                   comments="", fmt="%.17g")
        code, out, err = run(capsys, "fit", p, "--order", 2, "--method", "oe",
                             "--intersample", "zoh", "--json")
        assert code == 0, err
        sers.append(json.loads(out)["ser_from_rest_db"])
    assert sers[0] > 40
    assert math.isclose(sers[0], sers[1], abs_tol=0.1), sers


# --- diagnose ---------------------------------------------------------------------------------

def test_max_steps_without_iterate_is_refused(capsys):
    refused(capsys, "diagnose", ACT, "--model", ACT_MODEL, "--max-steps", 3,
            fragment="--max-steps limits the steps of --iterate")


@pytest.mark.parametrize("add, fragment", [
    ("lag=pole:1,pole:2", "given twice"),
    ("lag=pole:-1", "must be > 0"),
    ("resonance=omega:-3", "'omega' must be > 0"),
    ("lag=pole:nan", "finite"),
])
def test_add_refusals(add, fragment):
    with pytest.raises(MorbenchError, match=fragment):
        parse_adds([add])


def test_add_values_start_only_the_parameters_given():
    # was "effect 'resonance' needs parameter 'zeta'"
    assert parse_adds(["resonance=omega:3"]) == [("resonance", {"omega": 3.0})]
    assert parse_adds(["resonance=zeta:0.05,omega:3"]) == [
        ("resonance", {"zeta": 0.05, "omega": 3.0})]


def test_add_with_some_values_runs_through_the_cli(capsys, tmp_path):
    code, out, err = run(capsys, "diagnose", ACT, "--model", ACT_MODEL, "--add",
                         "resonance=omega:3", "--json")
    assert code == 0, err
    assert json.loads(out)["added"] == ["resonance"]


@pytest.mark.parametrize("command", ["compare", "diagnose"])
def test_a_true_false_effect_parameter_is_refused(capsys, command):
    spec = '{"num":[1],"den":[1,1],"effects":[{"kind":"lag","params":{"pole":true}}]}'
    refused(capsys, command, ACT, "--model", spec, fragment="'pole' must be a number, got True")


@pytest.mark.parametrize("argv, fragment", [
    (["compare", ACT, "--model",
      '{"num":[1],"den":[1,1],"effects":[{"kind":"lag","params":{"pole":4,"pole":5}}]}'],
     "key 'pole' is given twice"),
    (["compare", ACT, "--model", '{"num":[1],"den":[1,1],"den":[1,2]}'], "key 'den' is given"),
    (["fit", CLEAN, "--order", 2, "-o", "fb=1", "-o", "fb=2"], "option fb is given twice"),
    (["identify", "--case", CASE, "--identifier", "awls", "--runs", 2, "-o", "awls.fb=1",
      "-o", "awls.fb=2"], "option awls.fb is given twice"),
])
def test_a_key_given_twice_is_refused(capsys, argv, fragment):
    # json and the option parser kept the last value without a word
    refused(capsys, *argv, fragment=fragment)
