"""the loop closes without hand edits.

``fit --save`` / ``fit --json`` are read as ``--model``; ``fit`` and ``compare`` report the same
SER for the same model on the same data (both named: from rest, free initial state); and
``fit -> compare -> diagnose -> --add -> compare`` runs as commands on tmp files.  The data are
made with scipy (``lsim`` from a non-zero initial state, an input delay of whole samples), not
with morbench's simulator.
"""

import json

import numpy as np
import pytest
from clirun import refused, run
from scipy import signal

from morbench.diagnosis.model import load_model

DT = 0.05
N = 1600
PLANT = ([2.0], [1.0, 1.2, 1.0])


def _record(tmp_path, name, *, delay_samples=0, x0=(0.0, 0.0), noise=0.01, seed=0):
    """A random-step input held for 4 samples (ZOH), the plant's response by scipy's lsim."""
    rng = np.random.default_rng(seed)
    t = np.arange(N) * DT
    u = np.repeat(rng.standard_normal(N // 4), 4)
    ud = np.r_[np.zeros(delay_samples), u[:N - delay_samples]]
    ss = signal.StateSpace(*signal.tf2ss(*PLANT))
    _, y, _ = signal.lsim(ss, ud, t, X0=np.asarray(x0, float), interp=False)
    y = y + noise * np.std(y) * rng.standard_normal(N)
    p = tmp_path / f"{name}.csv"
    np.savetxt(p, np.column_stack([t, u, y]), delimiter=",", header="t,u,y", comments="",
               fmt="%.10g")
    with open(p, "r+", encoding="utf-8") as fh:  # the data say the input is held
        body = fh.read()
        fh.seek(0)
        fh.write("# intersample: zoh\n" + body)
    return p


def _json(capsys, *argv):
    code, out, err = run(capsys, *argv, "--json")
    assert code == 0, err
    return json.loads(out)


@pytest.fixture
def offstate(tmp_path):
    """Data that start away from rest: the two SERs differ by a lot."""
    return _record(tmp_path, "x0", x0=(3.0, -2.0))


def test_fit_and_compare_report_the_same_ser(capsys, tmp_path, offstate):
    m = tmp_path / "m.json"
    f = _json(capsys, "fit", offstate, "--order", 2, "--num-degree", 0, "--method", "oe",
              "--save", m)
    c_saved = _json(capsys, "compare", offstate, "--model", m)
    (tmp_path / "fit.json").write_text(json.dumps(f), encoding="utf-8")
    c_report = _json(capsys, "compare", offstate, "--model", tmp_path / "fit.json")
    # the same numbers, computed the same way (free initial state, the hold of the data)
    assert f["ser_free_x0_db"] == pytest.approx(c_saved["ser_db"], abs=1e-9)
    assert c_report["ser_db"] == pytest.approx(c_saved["ser_db"], abs=1e-9)
    assert f["ser_free_x0_intersample"] == c_saved["intersample"]["chosen"] == "zoh"
    # from rest the initial state (3, -2) is missed: much worse, and named as such
    assert f["ser_from_rest_db"] == f["ser_db"]
    assert f["ser_from_rest_db"] < f["ser_free_x0_db"] - 10
    assert f["ser_free_x0_db"] > 35  # 1 % noise: about 40 dB
    saved = json.loads(m.read_text(encoding="utf-8"))
    assert saved["num"] == f["num"] and saved["den"] == f["den"]
    assert "from rest" in saved["note"] and "free initial state" in saved["note"]
    code, out, _ = run(capsys, "fit", offstate, "--order", 2, "--num-degree", 0, "--method",
                       "oe")
    assert code == 0 and "from rest" in out and "with a free initial state" in out


def test_score_reads_the_saved_file(capsys, tmp_path, offstate):
    m = tmp_path / "m.json"
    _json(capsys, "fit", offstate, "--order", 2, "--num-degree", 0, "--method", "oe",
          "--save", m)
    code, out, err = run(capsys, "score", "--case", "H2", "--model", m, "--json")
    assert code == 0, err


def test_the_modelling_loop_runs_as_commands(capsys, tmp_path):
    """fit -> compare -> diagnose -> --add -> compare on data with a hidden 0.3 s delay."""
    data = _record(tmp_path, "delayed", delay_samples=6, noise=0.01, seed=3)
    m0, m1 = tmp_path / "linear.json", tmp_path / "delayed.json"
    f = _json(capsys, "fit", data, "--order", 2, "--num-degree", 0, "--method", "oe",
              "--save", m0)
    c0 = _json(capsys, "compare", data, "--model", m0)
    assert c0["ser_db"] == pytest.approx(f["ser_free_x0_db"], abs=1e-9)
    (tmp_path / "fit.json").write_text(json.dumps(f), encoding="utf-8")
    d = _json(capsys, "diagnose", data, "--model", tmp_path / "fit.json")  # fit --json as-is
    top = d["candidates"][0]
    assert top["kind"] == "delay" and top["significant"], d["verdict"]
    d2 = _json(capsys, "diagnose", data, "--model", m0, "--add", "delay", "--save", m1)
    assert d2["saved"] == str(m1)
    c1 = _json(capsys, "compare", data, "--model", m1)
    assert c1["ser_db"] == pytest.approx(d2["after"]["ser_db"], abs=1e-6)
    assert c1["ser_db"] > c0["ser_db"] + 10  # the delay was the missing piece: ~40 dB after
    tau = load_model(str(m1)).effect("delay").params["tau"]
    assert tau == pytest.approx(6 * DT, abs=0.1 * DT)
    # diagnose's JSON output is a --model too: the loop may continue from it
    (tmp_path / "d2.json").write_text(json.dumps(d2), encoding="utf-8")
    c2 = _json(capsys, "compare", data, "--model", tmp_path / "d2.json")
    assert c2["ser_db"] == pytest.approx(c1["ser_db"], abs=1e-9)


def test_an_older_fit_report_without_a_model_key_is_read():
    report = {"data": "d.csv", "method": "oe", "order": 1, "num": [2.0], "den": [1.0, 3.0],
              "params": {"a0": 3.0, "b0": 2.0}, "ser_db": 12.0}
    m = load_model(report)
    assert m.num.tolist() == [2.0] and m.den.tolist() == [1.0, 3.0]
    assert "model" not in report and "params" in report  # the caller's dict is left alone


def test_a_several_output_fit_report_is_refused_by_name():
    from morbench.core.errors import MorbenchError

    report = {"data": "d.csv", "method": "awls (constrained, Shen Algorithm 6)", "order": 2,
              "outputs": ["y1", "y2"], "num": [[[1.0]], [[2.0]]], "den": [1.0, 1.0, 1.0]}
    with pytest.raises(MorbenchError, match="several outputs"):
        load_model(report)


def test_a_spec_typo_is_still_refused():
    from morbench.core.errors import MorbenchError

    with pytest.raises(MorbenchError, match="unknown key"):
        load_model({"num": [1.0], "den": [1.0, 1.0], "efects": []})


def test_unstable_fit_names_why_there_is_no_free_state_ser(capsys, tmp_path):
    from morbench.cli.fit import fit_report

    p = tmp_path / "grow.csv"
    t = np.arange(400) * 0.05
    u = np.sin(t)
    y = np.exp(0.2 * t) * 0.1 + 0.01 * u
    np.savetxt(p, np.column_stack([t, u, y]), delimiter=",", header="t,u,y", comments="")
    r = fit_report(str(p), 1, "ls")
    if r["stable"]:
        pytest.skip("this identifier returned a stable model here")
    assert r["ser_free_x0_db"] is None and "unstable" in r["note"]


@pytest.mark.parametrize("extra, fragment", [
    (["--save", "{tmp}/m.json"], "exists"),
    (["--save", "{tmp}/no/such/m.json"], "does not exist"),
    (["--save", "{data}"], "inputs"),
    (["--save", "{tmp}"], "folder"),
])
def test_save_refusals_are_one_line_exit_2(capsys, tmp_path, offstate, extra, fragment):
    (tmp_path / "m.json").write_text("{}", encoding="utf-8")
    argv = [a.format(tmp=tmp_path, data=offstate) for a in extra]
    before = offstate.read_bytes()
    refused(capsys, "fit", offstate, "--order", 2, *argv, fragment=fragment)
    assert offstate.read_bytes() == before and (tmp_path / "m.json").read_text() == "{}"


def test_save_with_force_replaces_the_file(capsys, tmp_path, offstate):
    m = tmp_path / "m.json"
    m.write_text("{}", encoding="utf-8")
    f = _json(capsys, "fit", offstate, "--order", 2, "--method", "oe", "--save", m, "--force")
    assert json.loads(m.read_text(encoding="utf-8"))["den"] == f["den"]


def test_save_refused_on_several_channels(capsys, tmp_path):
    t = np.arange(200) * 0.1
    rng = np.random.default_rng(1)
    cols = np.column_stack([t, rng.standard_normal(200), rng.standard_normal(200),
                            rng.standard_normal(200)])
    p = tmp_path / "mimo.csv"
    np.savetxt(p, cols, delimiter=",", header="t,u,y1,y2", comments="")
    refused(capsys, "fit", p, "--order", 2, "--save", tmp_path / "m.json", fragment="SISO")
    assert not (tmp_path / "m.json").exists()
