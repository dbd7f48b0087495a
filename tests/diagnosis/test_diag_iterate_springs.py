"""diagnose --iterate on a three-state spring: cubic stiffness read through a sensor lag, plus
an output offset (``iterate_cases.cubic_sensor``: solve_ivp, DOP853 rtol 1e-10, interval by
interval; 1 % white noise).  The must-show: the loop finds all three, in any order,
each parameter within 5 % of truth, and ends within 1 dB of the true noise ceiling (the SER of
the true model on the noisy record).  1000 samples, so that it runs in seconds with the compiled
exponential integrator (results/diagnosis_iterate.md has the 3000-sample record)."""

import pytest

from morbench.diagnosis import iterate
from morbench.diagnosis.iterate_cases import cubic_sensor, true_ceiling_db


@pytest.mark.filterwarnings("ignore::scipy.signal.BadCoefficients")
def test_cubic_sensor_lag_offset_all_found_within_1db():
    data, model, truth = cubic_sensor(n=1000)
    res = iterate(data, model)
    final = {e["kind"]: e["params"] for e in res["model"]["effects"]}
    assert sorted(final) == sorted(truth), (res["steps"], res.get("pruned"))
    for kind, params in truth.items():
        for name, value in params.items():
            assert final[kind][name] == pytest.approx(value, rel=0.05), (kind, final)
    last = res.get("final") or res["steps"][-1]
    true = true_ceiling_db(cubic_sensor, n=1000)
    assert abs(last["ser_db"] - true) <= 1.0, (last["ser_db"], true)
    assert abs(last["noise_ceiling_db"] - true) <= 1.0, (last["noise_ceiling_db"], true)
