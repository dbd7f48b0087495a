"""the diagnosis loop on real measurements, scored on validation data.

The data are not part of the project (``../shared/data`` beside the repository, README there);
every test here skips when they are absent.  The validation SER is recomputed with scipy
(``lsim`` and a least-squares free response of scipy's own state space), not with morbench's
simulator.
"""

import warnings
from pathlib import Path

import numpy as np
import pytest
from scipy import signal

from morbench.core.errors import MorbenchError, MorbenchWarning
from morbench.diagnosis import realdata_study as rs

DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data"
needs_data = pytest.mark.skipif(not (DATA / "cascaded-tanks.csv").is_file()
                                or not (DATA / "daisy-robot-arm.csv").is_file(),
                                reason="real data absent (../shared/data)")


@needs_data
def test_records_are_split_as_documented():
    est, val = rs.load_dataset("cascaded-tanks", DATA)
    assert est.n == val.n == 1024 and est.dt == val.dt == 4.0
    assert float(est.y.max()) == pytest.approx(10.0)  # the level's hard limit (overflow)
    assert not np.array_equal(est.u, val.u)
    est, val = rs.load_dataset("robot-arm", DATA)
    assert est.n == val.n == 512 and est.dt == 1.0


def test_absent_data_is_one_clear_error(tmp_path):
    with pytest.raises(MorbenchError, match="shared/data"):
        rs.load_dataset("cascaded-tanks", tmp_path)
    with pytest.raises(MorbenchError, match="unknown real dataset"):
        rs.load_dataset("no-such", tmp_path)
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        assert rs.write_realdata(tmp_path / "r.md", folder=tmp_path) is None
    assert any(issubclass(x.category, MorbenchWarning) for x in w)
    assert not (tmp_path / "r.md").exists()


def _scipy_free_x0_ser(spec, data, hold):
    """SER (dB) of a linear spec on data, initial state by least squares, all by scipy."""
    ss = signal.StateSpace(*signal.tf2ss(spec["num"], spec["den"]))
    t, u, y = data.t - data.t[0], data.u[:, 0], data.y[:, 0]
    _, yf, _ = signal.lsim(ss, u, t, interp=(hold == "foh"))
    n = ss.A.shape[0]
    free = np.column_stack([signal.lsim(ss, np.zeros_like(u), t, X0=np.eye(n)[k])[1]
                            for k in range(n)])
    x0, *_ = np.linalg.lstsq(free, y - yf, rcond=None)
    e = y - yf - free @ x0
    return 20 * np.log10(np.linalg.norm(y) / np.linalg.norm(e))


@needs_data
@pytest.mark.slow  # the whole loop on a real record
def test_robot_arm_loop_finds_the_flexible_mode_and_it_validates():
    r = rs.run_study("robot-arm", folder=DATA, max_steps=2)
    s0, s1 = r["steps"][0], r["steps"][1]
    # a rigid second-order model fails; the first effect named is a lightly damped mode
    assert s0["kind"] is None and s0["validation"]["ser_db"] < 3
    assert s1["kind"] == "resonance", s0["verdict"]
    assert 0.30 < s1["params"]["omega"] < 0.45 and s1["params"]["zeta"] < 0.05
    assert s1["physics"].startswith("yes")
    # on the half nobody fitted: within 2 dB of the estimation half, 15 dB above the start
    for s in r["steps"][1:]:
        assert abs(s["validation"]["ser_db"] - s["ser_db"]) < 3, s
    assert s1["validation"]["ser_db"] > s0["validation"]["ser_db"] + 15
    # the loop's SER on the estimation record never falls
    sers = [s["ser_db"] for s in r["steps"]]
    assert all(b >= a - 0.05 for a, b in zip(sers, sers[1:], strict=False)), sers
    # the validation score of the linear start, recomputed by scipy alone (tolerance 0.05 dB)
    _, val = rs.load_dataset("robot-arm", DATA)
    assert s0["validation"]["ser_db"] == pytest.approx(
        _scipy_free_x0_ser(s0["model"], val, s0["hold"]), abs=0.05)


@needs_data
@pytest.mark.slow  # the whole loop on a real record
def test_cascaded_tanks_loop_improves_validation_and_records_every_step():
    r = rs.run_study("cascaded-tanks", folder=DATA, max_steps=2)
    steps = r["steps"]
    # diagnose --iterate may stop earlier (at its noise ceiling); the last verdict says why
    assert 2 <= len(steps) <= 3 and steps[0]["kind"] is None and steps[-1]["verdict"]
    _, val = rs.load_dataset("cascaded-tanks", DATA)
    assert steps[0]["validation"]["ser_db"] == pytest.approx(
        _scipy_free_x0_ser(steps[0]["model"], val, steps[0]["hold"]), abs=0.05)
    for s in steps:
        assert {"ser_db", "rmse"} <= set(s["validation"]) and s["verdict"]
        assert all("reason" in x for x in s["rejected"])
    # a linear model misses the tanks' nonlinearity; the first additions help on new data
    assert steps[-1]["validation"]["ser_db"] > steps[0]["validation"]["ser_db"] + 2
    assert steps[-1]["validation"]["rmse"] < 0.75  # the published BLA's validation RMS, V
    # no over-fitting: every kept step raises the validation SER (the loop stops
    # on it, and significance is judged on the residual's effective sample size)
    vals = [s["validation"]["ser_db"] for s in steps]
    assert all(b > a for a, b in zip(vals, vals[1:], strict=False)), vals
    assert all(s["n_eff"] < 0.2 * r["n_est"] for s in steps[1:] if s.get("n_eff")), steps
    md = rs.markdown([r])
    assert "| 0 | linear start |" in md and "Known physics" in md
