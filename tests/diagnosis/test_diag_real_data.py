"""The DaISy robot arm (../shared/data, not committed): skipped when absent."""

from pathlib import Path

import pytest

from morbench.diagnosis import compare, diagnose, load_csv

ARM = Path(__file__).resolve().parents[3] / "shared" / "data" / "daisy-robot-arm.csv"


@pytest.mark.skipif(not ARM.is_file(), reason="shared DaISy data not present")
def test_robot_arm_rigid_model_fails_in_narrow_bands():
    d = load_csv(ARM, dt=1.0)  # sampling interval unknown: dt = 1 s, frequencies in rad/sample
    model = {"num": [0.1], "den": [1.0, 0.5, 0.1]}
    r = compare(d, model)
    assert r["ser_db"] < 10
    res = diagnose(d, model, kinds=["resonance", "delay", "lag", "offset"])
    assert res["candidates"][0]["applicable"]
