"""Tried as a new user would: DaISy's ball and beam (dt 0.1 s) through the CLI.

fit order 3 (unstable) -> fit order 3 --stable --save -> compare -> diagnose.  The issue's
"offset 660 +/- 17.8" on data with |y| < 0.18 is reproduced here; the fixed rule (an effect
implausible against the data's range, or trading off against the initial state, is not
significant) is asserted when it is present, else the test is an expected failure naming it.
Skips when ../shared/data is absent.
"""

import json
from pathlib import Path

import numpy as np
import pytest
from clirun import run

DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "daisy-ball-and-beam.csv"
pytestmark = pytest.mark.skipif(not DATA.is_file(), reason="real data absent (../shared/data)")


def _json(capsys, *argv):
    code, out, err = run(capsys, *argv, "--json")
    assert code == 0, err
    return json.loads(out)


def test_ball_and_beam_as_a_new_user(capsys, tmp_path):
    y = np.loadtxt(DATA, delimiter=",", skiprows=1)[:, 1]
    plain = _json(capsys, "fit", DATA, "--dt", 0.1, "--order", 3)
    assert not plain["stable"] and plain["ser_free_x0_db"] is None  # compare would refuse it
    m = tmp_path / "bb3.json"
    f = _json(capsys, "fit", DATA, "--dt", 0.1, "--order", 3, "--stable", "--save", m)
    assert f["stable"]
    c = _json(capsys, "compare", DATA, "--dt", 0.1, "--model", m)
    assert c["ser_db"] == pytest.approx(f["ser_free_x0_db"], abs=1e-9)
    d = _json(capsys, "diagnose", DATA, "--dt", 0.1, "--model", m)
    off = next(x for x in d["candidates"] if x["kind"] == "offset")
    implausible = abs(off["params"]["output"]) > 10 * float(np.max(np.abs(y)))
    if off["significant"] and implausible:  # the behaviour the issue filed
        assert float(np.max(np.abs(y))) < 0.18
        assert off["params"]["output"] == pytest.approx(660, rel=0.05)
        pytest.xfail(f"offset {off['params']['output']:.0f} named significant on "
                     "data with |y| < 0.18 (docs/realdata.md)")
    assert not (off["significant"] and implausible), off
    if implausible:
        assert "implausible" in off["evidence"] or "initial state" in off["evidence"], off
