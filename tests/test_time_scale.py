"""Time-scale invariance (``fit`` on a record with dt = 1e6 s reported SER -7.67 dB
for a model ``compare`` scored at 18 dB).  The same system on a time axis stretched by c,
``G(s c)``, driven by the same samples, gives the same output samples; checked against
``scipy.signal.lsim`` of the unstretched system."""

from __future__ import annotations

import json

import control as ct
import numpy as np
import pytest
from clirun import run
from scipy import signal

from morbench.core.signals import simulate

NUM, DEN = np.array([-1.5358, -0.2435]), np.array([1.0, 0.5095, 0.3579])


def _stretched(c: float) -> ct.TransferFunction:
    """G(s c): coefficient of s^k times c^k."""
    return ct.tf(NUM * c ** np.arange(NUM.size - 1, -1, -1),
                 DEN * c ** np.arange(DEN.size - 1, -1, -1))


@pytest.mark.parametrize("c", [1e-9, 1e-4, 1.0, 1e4, 5e7, 1e12])
@pytest.mark.parametrize("hold", ["zoh", "foh"])
def test_simulate_does_not_depend_on_the_time_unit(c, hold):
    rng = np.random.default_rng(3)
    u = rng.standard_normal(2000)
    t = np.arange(u.size) * 0.05
    ref = signal.lsim((NUM, DEN), u, t)[1]  # linear interpolation of u (FOH, causal)
    base = simulate(ct.tf(NUM, DEN), t, u, method=hold)
    if hold == "foh":  # python-control's triangle hold starts from another state than
        # lsim's (a transient decaying as exp(-0.25 t)); past it they agree
        np.testing.assert_allclose(base[1500:], ref[1500:], rtol=0, atol=1e-6)
    y = simulate(_stretched(c), t * c, u, method=hold)
    np.testing.assert_allclose(y, base, rtol=0, atol=1e-8 * np.max(np.abs(base)))

def test_fit_ser_is_the_same_in_any_time_unit(capsys, tmp_path):
    rng = np.random.default_rng(4)
    u = signal.lfilter(*signal.butter(4, 0.4), rng.standard_normal(3000))
    t = np.arange(u.size) * 0.02
    y = signal.lsim((NUM, DEN), u, t)[1] + 0.01 * rng.standard_normal(u.size)
    sers = []
    for c in (1.0, 5e7):
        p = tmp_path / f"d{c:g}.csv"
        np.savetxt(p, np.c_[t * c, u, y], delimiter=",", header="t,u,y", comments="",
                   fmt="%.17g")
        code, out, err = run(capsys, "fit", p, "--order", "2", "--json")
        assert code == 0, err
        sers.append(json.loads(out)["ser_db"])
    assert sers[0] > 25
    assert sers[1] == pytest.approx(sers[0], abs=0.01)
