"""diagnose on long records: candidates ranked on a bounded window of the largest
input variance, the winner refitted on the whole record, the rule said in the output.

The data come from ``scipy.signal.lsim`` (linear interpolation of the input, i.e. FOH) with
the delay as an exact integer shift of the input, not from morbench's simulator.  The limits
are lowered (``WHOLE_LIMIT`` 3000, ``RANK_SAMPLES`` 2000) so that the path runs in seconds;
benchmarks/test_bench_longrecord.py runs it at 10^6 samples.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from clirun import run
from scipy import signal

from morbench.diagnosis import diagnose, from_arrays, longrecord

NUM, DEN = [-1.5358, -0.2435], [1, 0.5095, 0.3579]
DT, SHIFT = 0.05, 3  # delay 0.15 s, an exact shift under FOH


def _record(n: int, quiet_until: int):
    rng = np.random.default_rng(1616)
    b, a = signal.butter(4, 0.25)
    u = signal.lfilter(b, a, rng.standard_normal(n + 200))[200:]
    u[:quiet_until] *= 0.5  # the first part is excited less: not the ranking window
    t = np.arange(n) * DT
    shifted = np.r_[np.zeros(SHIFT), u[:-SHIFT]]
    y = signal.lsim((NUM, DEN), shifted, t)[1]
    return t, u, y + 0.02 * np.std(y) * rng.standard_normal(n)


@pytest.fixture
def small_limits(monkeypatch):
    monkeypatch.setattr(longrecord, "WHOLE_LIMIT", 3000)
    monkeypatch.setattr(longrecord, "RANK_SAMPLES", 2000)


def test_short_records_are_diagnosed_whole():
    t, u, y = _record(4000, 0)
    assert longrecord.ranking_window(from_arrays(u, y, t=t)) is None  # 4000 <= 100,000
    assert longrecord.ranking_window(from_arrays(u, y, t=t), limit=2000, whole=3000) is not None


def test_window_of_largest_input_variance(small_limits):
    t, u, y = _record(7000, 4000)
    w = longrecord.ranking_window(from_arrays(u, y, t=t))
    assert w[1] - w[0] == 2000 and w[0] >= 4000  # windows [0,2000), [2000,4000) are quieter
    assert w in ((4000, 6000), (5000, 7000))


def test_long_record_ranks_on_the_window_and_refits_the_winner_on_all(small_limits):
    t, u, y = _record(7000, 4000)
    data = from_arrays(u, y, t=t, intersample="foh")
    res = diagnose(data, {"num": NUM, "den": DEN}, kinds=["delay", "lag", "offset"])
    lr = res["long_record"]
    assert res["data"]["n_samples"] == 7000 and res["data"]["n_samples_ranked"] == 2000
    assert res["candidates"][0]["kind"] == "delay" and res["candidates"][0]["significant"]
    assert lr["winner"].startswith("+delay")
    whole = lr["whole_record"]
    tau = whole["model"]["effects"][0]["params"]["tau"]
    assert abs(tau - SHIFT * DT) < 0.1 * DT  # within a tenth of a sample of the lsim shift
    np.testing.assert_allclose(whole["model"]["den"], DEN, rtol=0.03)
    assert whole["ser_db"] > 25 and whole["ser_db"] > whole["given_ser_db_from_rest"] + 5
    assert "candidates ranked on samples" in lr["rule"] and "7,000 samples" in lr["rule"]
    assert all(b["ser_db"] is not None for b in whole["bands"])


def test_cli_says_the_rule_and_saves_the_whole_record_model(small_limits, capsys, tmp_path):
    t, u, y = _record(7000, 4000)
    csv = tmp_path / "long.csv"
    np.savetxt(csv, np.c_[t, u, y], delimiter=",", header="t,u,y", comments="")
    save = tmp_path / "after.json"
    model = json.dumps({"num": NUM, "den": DEN})
    code, out, err = run(capsys, "diagnose", csv, "--model", model, "--intersample", "foh",
                         "--add", "delay", "--save", save)
    assert code == 0, err
    assert "long record: 7,000 samples; candidates ranked on samples" in out
    assert "the model after --add" in out
    spec = json.loads(save.read_text())
    assert abs(spec["effects"][0]["params"]["tau"] - SHIFT * DT) < 0.1 * DT


def test_report_page_says_the_long_record_rule(small_limits, tmp_path):
    from morbench.report.html import write_diagnosis_page

    t, u, y = _record(7000, 4000)
    res = diagnose(from_arrays(u, y, t=t, intersample="foh"), {"num": NUM, "den": DEN},
                   kinds=["delay"])
    page = write_diagnosis_page(dict(res), tmp_path / "rep")
    text = page.read_text() if page.is_file() else (page / "index.html").read_text()
    assert "Long record." in text and "candidates ranked on samples" in text
