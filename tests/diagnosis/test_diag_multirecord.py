"""Several records of one system (``diagnose A.csv B.csv ... --model M``): a hidden input bias
(records made by scipy ``dlsim`` from rest, not our simulator) is named first and makes the
records' parameters agree once estimated; refusals through the CLI."""

import json

import control as ct
import numpy as np
import pytest
from scipy import signal

from morbench.core.errors import MorbenchError
from morbench.diagnosis import from_arrays
from morbench.diagnosis.multirecord import diagnose_records
from tests.clirun import refused, run

NUM, DEN = [-1.913, -1.82], [1.0, 2.276, 2.558]  # Denery's C-8 short period (eq. 6.3)
DT, N, BIAS, SIGMA = 0.05, 400, 0.03, 0.002
MODEL = {"num": NUM, "den": DEN}


def _records(n_rec=4, bias=BIAS):
    # each record: a seeded random +-0.1 staircase (held 0.5 s, ZOH exact), the trim bias added
    # to the input from rest, white output noise
    sysd = signal.cont2discrete(ct.ssdata(ct.ss(ct.tf(NUM, DEN))), DT, "zoh")
    out = []
    for i in range(n_rec):
        rng = np.random.default_rng([15, i])
        u = 0.1 * np.repeat(rng.choice([-1.0, 1.0], N // 10), 10)
        y = signal.dlsim(sysd, u + bias)[1][:, 0] + SIGMA * rng.standard_normal(N)
        out.append((u, y))
    return out


@pytest.fixture(scope="module")
def biased():
    recs = [from_arrays(u, y, dt=DT, intersample="zoh", source=f"rec{i}")
            for i, (u, y) in enumerate(_records())]
    return diagnose_records(recs, MODEL)


def test_hidden_input_bias_named_first_and_scatter_falls(biased):
    first = biased["candidates"][0]
    assert first["kind"] == "offset"
    assert first["significant_records"] == 4
    # estimated, the bias makes the four records agree: the parameter scatter falls by more
    # than 100x (measured 4.4e-5 of the linear refit's), and by more than any other effect
    assert first["scatter_ratio"] < 1e-2
    assert first["scatter_ratio"] == min(c["scatter_ratio"] for c in biased["candidates"])
    # the input-equivalent bias of every record within 3 % of the truth
    for p in first["params"]:
        assert p["input_equivalent"] == pytest.approx(BIAS, rel=0.03)
    assert biased["verdict"].startswith("offset") and "agree" in biased["verdict"]


def test_unbiased_records_name_no_effect():
    # the same experiments without the bias: nothing improves the joint fit by 10 BIC
    recs = [from_arrays(u, y, dt=DT, intersample="zoh") for u, y in _records(3, bias=0.0)]
    res = diagnose_records(recs, MODEL, kinds=["offset", "delay"])
    assert res["candidates"][0]["delta_bic"] < 10
    assert res["verdict"].startswith("no effect")


def _write(tmp_path, recs):
    paths = []
    for i, (u, y) in enumerate(recs):
        f = tmp_path / f"rec{i}.csv"
        np.savetxt(f, np.column_stack([DT * np.arange(N), u, y]), delimiter=",",
                   header="t,u,y", comments="")
        paths.append(f)
    return paths


def test_cli_several_records(tmp_path, capsys):
    paths = _write(tmp_path, _records(3))
    code, out, _ = run(capsys, "diagnose", *paths, "--model", json.dumps(MODEL), "--json")
    assert code == 0
    res = json.loads(out)
    assert res["n_records"] == 3 and res["candidates"][0]["kind"] == "offset"
    assert res["candidates"][0]["scatter_ratio"] < 1e-2


def test_refusals(tmp_path, capsys):
    paths = _write(tmp_path, _records(2))
    empty = tmp_path / "empty.csv"
    empty.write_text("t,u,y\n")
    model = json.dumps(MODEL)
    refused(capsys, "diagnose", paths[0], empty, paths[1], "--model", model,
            fragment="record 2 of 3")
    refused(capsys, "diagnose", paths[0], paths[0], "--model", model, fragment="named twice")
    refused(capsys, "diagnose", *paths, fragment="--model")
    refused(capsys, "diagnose", *paths, "--model", model, "--add", "offset",
            fragment="--add works on one record")
    with pytest.raises(MorbenchError, match="two or more"):
        diagnose_records([from_arrays(*_records(1)[0], dt=DT)], MODEL)


def test_other_plant_lsim_foh_records():
    # another plant and simulator: (2s + 1)/(s^2 + 0.8 s + 4) by scipy lsim (linear between
    # samples), smooth random inputs (other seeds), the bias hidden on the input from rest
    num, den, dt, n = [2.0, 1.0], [1.0, 0.8, 4.0], 0.02, 1000
    t = dt * np.arange(n)
    recs = []
    for i in range(3):
        rng = np.random.default_rng([27, i])
        u = signal.lfilter([0.05], [1.0, -0.95], rng.standard_normal(n))
        y = signal.lsim((num, den), u + 0.2, t)[1] + 0.01 * rng.standard_normal(n)
        recs.append(from_arrays(u, y, t=t, intersample="foh"))
    res = diagnose_records(recs, {"num": num, "den": den}, kinds=["offset", "delay", "lag"])
    first = res["candidates"][0]
    assert first["kind"] == "offset" and first["scatter_ratio"] < 0.1
    for p in first["params"]:
        assert p["input_equivalent"] == pytest.approx(0.2, rel=0.05)
