"""`morbench fit`: identification from a CSV file, and its refusals."""

import json

import control as ct
import numpy as np
import pytest
from clirun import run

from morbench.core.signals import simulate


@pytest.fixture
def data_csv(tmp_path):
    t = np.linspace(0, 10, 1025)
    u = np.sin(t**2 / 5)
    y = simulate(ct.tf([5], [1, 3, 8]), t, u)
    p = tmp_path / "d.csv"
    np.savetxt(p, np.column_stack([t, u, y]), delimiter=",", header="t,u,y", comments="")
    return p, t, u, y


def test_fit_prints_the_model_and_its_ser(capsys, data_csv):
    p, *_ = data_csv
    code, out, _ = run(capsys, "fit", p, "--order", 2, "--num-degree", 0, "--fb", 0.8, "--json")
    assert code == 0
    r = json.loads(out)
    np.testing.assert_allclose(r["den"], [1, 3, 8], rtol=2e-3)
    np.testing.assert_allclose(r["num"], [5], rtol=2e-3)
    assert r["M"] == 8 and r["iterations"] >= 1 and r["ser_db"] > 40


def test_fit_with_dt_and_no_time_column(capsys, data_csv, tmp_path):
    _, t, u, y = data_csv
    p = tmp_path / "uy.csv"
    np.savetxt(p, np.column_stack([u, y]), delimiter=",", header="u,y", comments="")
    code, out, _ = run(capsys, "fit", p, "--order", 2, "--num-degree", 0, "--dt", t[1] - t[0],
                       "--json")
    assert code == 0 and json.loads(out)["den"][2] == pytest.approx(8, rel=5e-3)


@pytest.mark.parametrize("mutate, args, fragment", [
    (lambda t, u, y: (np.r_[t[:10], t[10:] + 0.001], u, y), [], "uniform"),
    (lambda t, u, y: (t[:3], u[:3], y[:3]), [], "sample"),
    (lambda t, u, y: (t, u, np.r_[y[:-1], np.nan]), [], ""),
    (lambda t, u, y: (t, u, y), ["--M", "0"], "M"),
    (lambda t, u, y: (t, u, y), ["--order", "0"], ""),
])
def test_fit_refusals_exit_2_with_one_line(capsys, tmp_path, data_csv, mutate, args, fragment):
    _, t, u, y = data_csv
    t, u, y = mutate(t, u, y)
    p = tmp_path / "bad.csv"
    np.savetxt(p, np.column_stack([t, u, y]), delimiter=",", header="t,u,y", comments="")
    argv = ["fit", p, *(args or []), *([] if "--order" in args else ["--order", 2])]
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and fragment in err


def test_fit_mismatched_lengths_and_missing_file(capsys, tmp_path):
    p = tmp_path / "short.csv"
    p.write_text("t,u,y\n0,1,2\n0.1,1\n0.2,1,2\n")
    code, _, err = run(capsys, "fit", p, "--order", 2)
    assert code == 2 and len(err.strip().splitlines()) == 1
    code, _, err = run(capsys, "fit", tmp_path / "nope.csv", "--order", 2)
    assert code == 2 and len(err.strip().splitlines()) == 1
