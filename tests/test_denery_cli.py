"""``morbench scatter``: several records of one system; the refusals."""

import json

import numpy as np
from clirun import refused, run

from morbench.studies import denery_study as d


def _write(path, t, u, y):
    cols = [t, u] + ([y] if y.ndim == 1 else list(y.T))
    names = ["t", "u"] + (["y"] if y.ndim == 1 else [f"y{i + 1}" for i in range(y.shape[1])])
    np.savetxt(path, np.column_stack(cols), delimiter=",", header=",".join(names), comments="")
    return path


def _records(tmp_path, n=5):
    laws = {"x1(0)": 0.0, "x2(0)": 0.0, "bias": 0.01, "noise": 0.002}
    return [_write(tmp_path / f"m{i}.csv", t, u, y)
            for i, (t, u, y, _, _) in enumerate(d.maneuver_records(n, seed=5, laws=laws))]


def test_scatter_names_the_hidden_input_bias_first(capsys, tmp_path):
    files = _records(tmp_path)
    code, out, err = run(capsys, "scatter", *files, "--order", "2", "--json")
    assert code == 0, err
    rows = json.loads(out)
    assert rows[0]["effect"] in ("input-bias", "initial-state+input-bias")
    none = next(r for r in rows if r["effect"] == "none")
    assert rows[0]["scatter"] < 0.05 * none["scatter"]


def test_structure_that_does_not_match_the_channels_is_refused(capsys, tmp_path):
    t = np.arange(0, 5, 0.05)
    u = np.sin(t)
    y = np.column_stack([np.cos(t), np.sin(2 * t)])
    a = _write(tmp_path / "a.csv", t, u, y)
    b = _write(tmp_path / "b.csv", t, u, y)
    refused(capsys, "scatter", a, b, "--order", "2", "--structure", "2",
            fragment="has 1 outputs but the data have 2 output channels")


def test_switch_below_zero_is_refused(capsys, tmp_path):
    files = _records(tmp_path, 2)
    refused(capsys, "scatter", *files, "--order", "2", "--switch", "-1",
            fragment="--switch must be >= 0")


def test_an_empty_record_among_several_is_refused(capsys, tmp_path):
    files = _records(tmp_path, 2)
    empty = tmp_path / "empty.csv"
    empty.write_text("t,u,y\n")
    refused(capsys, "scatter", files[0], empty, files[1], "--order", "2",
            fragment="empty.csv' has a header but no data rows")
