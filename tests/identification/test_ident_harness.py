"""The identification harness and the built-in identifiers, tested against data made another
way (scipy lsim / solve_ivp) and against each other."""

import json

import control as ct
import numpy as np
import pytest
from clirun import refused, run
from scipy import signal

import morbench
from morbench.core.errors import MorbenchError
from morbench.identification.runner import run_case

BUILTIN = ["ls", "wls", "awls", "srivc", "oe"]


@pytest.fixture(scope="module")
def shen_record():
    """Shen's 2.4 record made independently: scipy lsim (FOH) on a 10x finer grid, then
    every 10th sample (256 samples at 25.6 Hz)."""
    tf = np.arange(2560) / 256.0
    _, y, _ = signal.lsim(([5.0], [1.0, 3.0, 8.0]), np.sin(tf**2 / 5), tf, interp=True)
    return tf[::10], np.sin(tf[::10] ** 2 / 5), y[::10]


@pytest.mark.parametrize("method", BUILTIN)
def test_every_identifier_recovers_the_noise_free_system(method, shen_record):
    t, u, y = shen_record
    kw = {} if method in ("ls", "wls", "awls") else {"intersample": "foh"}
    m = morbench.fit(t, u, y, 2, method, num_degree=0, **kw)
    # MFT: quadrature of a 25.6 Hz record; srivc: its prefilters take the sampled output as
    # piecewise linear (measured 7e-4 on a1); oe: midpoint hold of the input
    tol = 5e-3 if method in ("ls", "wls", "awls") else 1.5e-3
    np.testing.assert_allclose(m.info.params, [8.0, 3.0, 5.0], rtol=tol)
    assert m.info.param_names == ["a0", "a1", "b0"] and m.info.converged


def test_oe_assuming_a_held_input_has_the_printed_pem_bias(shen_record):
    # The thesis' PEM (Table 2.2: 8.509, 3.151, 5.320 at NSR 12.7 %, printed as noise-free-like
    # bias of 6 %) is reproduced without noise by output-error ML that takes the smooth input
    # as held between samples (ZOH): 8.52, 3.154, 5.328 (measured); with FOH it is unbiased.
    t, u, y = shen_record
    zoh = morbench.fit(t, u, y, 2, "oe", num_degree=0, intersample="zoh").info.params
    np.testing.assert_allclose(zoh, [8.509, 3.151, 5.320], rtol=3e-3)


def test_fit_uses_the_thesis_index_on_the_section_2_4_record(shen_record):
    # T = N dt = 10 s, w0 = 2 pi / 10, wB = 2 pi 0.4: M = floor(4.0) = 4 (not 3 from (N-1) dt)
    t, u, y = shen_record
    m = morbench.fit(t, u, y, 2, "awls", fb=0.4, num_degree=0)
    assert m.info.M == 4 and m.info.bandwidth_rule == "given"


def test_oe_and_srivc_covariances_are_the_crlb_on_one_record(shen_record):
    # one noisy record: their own std and the bound of the experiment agree within 25 %
    from morbench.identification import cases
    from morbench.identification.experiment import Experiment, crlb

    e = Experiment(cases.get("shen24-x0zero"))
    bound = np.sqrt(np.diag(crlb(e, 0)))
    _, y = e.record(0, np.random.default_rng(3))
    for method in ("oe", "srivc"):
        res = morbench.fit(e.t, e.u[:, 0], y[:, 0], 2, method, num_degree=0,
                           intersample="foh").info
        np.testing.assert_allclose(res.std(), bound, rtol=0.25)


def test_tables_do_not_depend_on_the_executor():
    kw = dict(levels=[25.7], runs=30)
    a = run_case("shen24-x0random", ["wls", "awls"], workers=1, **kw)  # two tasks of runs
    b = run_case("shen24-x0random", ["wls", "awls"], workers=2, **kw)
    cols = [c for c in a.columns if c != "ms_per_fit"]
    assert a[cols].to_csv(index=False) == b[cols].to_csv(index=False)


def test_a_level_draws_the_same_records_whatever_else_is_run():
    one = run_case("shen24-x0zero", ["wls"], levels=[25.7], runs=4)
    two = run_case("shen24-x0zero", ["wls"], levels=[12.7, 25.7], runs=4)
    np.testing.assert_array_equal(one["mean"].to_numpy(),
                                  two[two["level"] == 25.7]["mean"].to_numpy())


def test_awls_defaults_are_near_the_bound_at_12_7_percent():
    # 40 runs (the full 200-run numbers are in results/ident_*.md): MSE/CRLB below 1.4 for
    # every parameter with the public defaults (its Monte Carlo se is about 0.25 here)
    for case in ("shen24-x0zero", "shen24-x0random"):
        df = run_case(case, ["awls"], levels=[12.7], runs=40, settings="default")
        assert (df["mse_over_crlb"] < 1.4).all(), df[["param", "mse_over_crlb"]]
        assert (df["failed"] == 0).all()


def test_a_level_the_case_does_not_list_is_run():
    df = run_case("shen24-x0zero", ["ls"], levels=[5.0], runs=3)
    assert set(df["level"]) == {5.0} and np.all(df["crlb"] > 0)


@pytest.mark.parametrize("kwargs, fragment", [
    (dict(identifiers=["nope"]), "unknown identifier 'nope'"),
    (dict(runs=0), "--runs must be an integer >= 2"),
    (dict(levels=[1e4]), "out of range"),
    (dict(levels=[-1]), "out of range"),
    (dict(order=3), "order 2; order 3 does not match"),
    (dict(settings="bogus"), "settings"),
    (dict(options={"awls": {"fb": -1}}), "option fb"),
])
def test_bad_requests_are_refused(kwargs, fragment):
    kw = dict(identifiers=["awls"], runs=3) | kwargs
    with pytest.raises(MorbenchError, match=fragment):
        run_case("shen24-x0zero", **kw)


@pytest.mark.parametrize("argv, fragment", [
    (["--identifier", "nope"], "unknown identifier 'nope'"),
    (["--runs", "0"], "--runs must be at least 2"),
    (["--nsr", "2000"], "out of range"),
    (["--order", "4"], "does not match"),
    (["--case", "nope"], "unknown identification case"),
    (["-o", "fb=0.4"], "IDENTIFIER.KEY=VALUE"),
])
def test_identify_cli_refusals_are_one_line_exit_2(capsys, argv, fragment):
    refused(capsys, "identify", "--case", "shen24-x0zero", "--runs", "3", *argv,
            fragment=fragment)


def test_identify_cli_json_rows(capsys):
    code, out, _ = run(capsys, "identify", "--case", "shen24-x0zero", "--identifier", "wls",
                       "--nsr", "12.7", "--runs", "5", "-o", "wls.fb=0.4", "--json")
    rows = json.loads(out)
    assert code == 0 and [r["param"] for r in rows] == ["a0", "a1", "b0"]
    assert all(r["runs"] == 5 and r["crlb"] > 0 for r in rows)


def test_fit_cli_takes_any_identifier(capsys, tmp_path, shen_record):
    t, u, y = shen_record
    p = tmp_path / "d.csv"
    np.savetxt(p, np.column_stack([t, u, y]), delimiter=",", header="t,u,y", comments="")
    code, out, _ = run(capsys, "fit", p, "--order", "2", "--num-degree", "0", "--method",
                       "srivc", "--json")
    r = json.loads(out)
    assert code == 0 and r["den"] == pytest.approx([1, 3, 8], rel=1e-3) and r["std"] is not None
    code, _, err = run(capsys, "fit", p, "--order", "2", "--method", "oe", "--fb", "0.4")
    assert code == 2 and "modulating bandwidth" in err


def test_fit_rejects_an_unknown_method():
    t = np.linspace(0, 10, 101)
    with pytest.raises(MorbenchError, match="unknown identifier 'nope'"):
        morbench.fit(t, np.sin(t), np.sin(t), 2, "nope")


def test_nothing_the_user_gave_is_modified(shen_record):
    t, u, y = (a.copy() for a in shen_record)
    opts = {"fb": 0.4}
    for method in BUILTIN:
        morbench.fit(t, u, y, 2, method, num_degree=0, **(opts if method == "awls" else {}))
    np.testing.assert_array_equal(y, shen_record[2])
    assert opts == {"fb": 0.4}
    _ = ct  # python-control objects come back


def test_a_mimo_case_runs_its_mimo_identifiers_and_says_why_not_the_others():
    # a SIMO case (one input, two outputs, common denominator): awls-mimo runs; ls and srivc
    # are SISO-only and become rows saying so, not a refusal of the whole grid
    from morbench.identification import cases

    c = cases.from_dict({
        "name": "simo-test",
        "model": {"den": [1, 3, 8], "num": [[[5.0]], [[1.0, 2.0]]], "num_degree": 1},
        "input": {"law": "quadratic_chirp", "rate": 0.2},
        "sampling": {"fs": 25.6, "n_samples": 256, "simulation": "foh"},
        "noise": {"nsr": [5.0]}, "monte_carlo": {"runs": 3, "seed": 0}})
    df = run_case(c, ["ls", "awls-mimo", "srivc"], runs=3)
    na = df[df["identifier"].isin(["ls", "srivc"])]
    assert (na["failed"] == 3).all() and (na["runs"] == 0).all()
    assert na["failure"].str.startswith("not applicable: SISO only").all()
    ok = df[df["identifier"] == "awls-mimo"]
    assert (ok["failed"] == 0).all() and (ok["runs"] == 3).all()
    # 5 % NSR, 3 runs: the common denominator within 10 % (measured bias below 2 %)
    den = ok[ok["param"].isin(["a0", "a1"])]
    np.testing.assert_allclose(den["mean"], [8.0, 3.0], rtol=0.1)
