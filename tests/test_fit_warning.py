"""``fit`` warns when its model is worse than predicting zero (``ls``/``wls``
returned "stable" models at negative SER with no word).  Real data: DaISy 96-009, the flexible
robot arm (/work/shared/data; the sampling interval 0.1 s is an assumption, README)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from clirun import run

ARM = Path(__file__).resolve().parents[2] / "shared" / "data" / "daisy-robot-arm.csv"


@pytest.mark.skipif(not ARM.is_file(), reason=f"real data absent ({ARM})")
def test_negative_ser_is_warned_and_a_good_fit_is_not(capsys):
    code, out, err = run(capsys, "fit", ARM, "--dt", "0.1", "--order", "2", "--method", "ls",
                         "--json")
    assert code == 0, err
    res = json.loads(out)
    assert res["stable"] and res["ser_db"] < 0  # -3.8 dB when written
    assert err.startswith("morbench: warning: the model's SER is") and "worse than predicting" \
        " zero" in err and len(err.strip().splitlines()) == 1
    code, out, err = run(capsys, "fit", ARM, "--dt", "0.1", "--order", "2", "--method", "awls",
                         "--json")
    assert code == 0 and err == ""
    assert json.loads(out)["ser_db"] > 10 and "warning" not in json.loads(out)
