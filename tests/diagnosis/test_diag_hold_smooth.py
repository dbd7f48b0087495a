"""``diagnose``'s ``auto`` with the true model given, on a smooth input.

A third-order plant, exact ZOH data (``scipy.signal.cont2discrete`` + ``dlsim``) or FOH data
(``scipy.signal.lsim``) of a smooth input (white noise through a 4th-order Butterworth at 3 Hz)
at 50 Hz, 30 dB SNR.  The holds differ there by about a half-sample delay: refitted with a free
delay, the two fit alike.  Judged by the one rule (:mod:`morbench.core.hold`) the model as given
decides first; a delay the data do carry is read under the hold whose delay is a whole number
of samples.  Before: ZOH data were read as FOH, the true model scored 25.27 dB and a delay
(and a lag) were flagged on clean data; a 0.08 s delay came out 0.0901 s (the half sample).
"""

import numpy as np
import pytest
from scipy import signal

from morbench.core.score import ser_db
from morbench.diagnosis import diagnose, from_arrays

pytestmark = pytest.mark.filterwarnings("ignore::scipy.signal.BadCoefficients",
                                        "ignore::morbench.core.errors.MorbenchWarning")

DT, N = 0.02, 2000
NUM = list(np.array([-1.5358, -0.2435]) * 3.0)  # F-18 q/delta_h (Shen app. A) x 3/(s + 3)
DEN = list(np.polymul([1.0, 0.5095, 0.3579], [1.0, 3.0]))
MODEL = {"num": NUM, "den": DEN}


def _data(hold, tau=0.0, seed=5):
    rng = np.random.default_rng(seed)
    b, a = signal.butter(4, 3.0 / 25.0)  # 3 Hz of a 25 Hz Nyquist band
    u = signal.lfilter(b, a, rng.standard_normal(N + 200))[200:]
    u = u / np.std(u)
    d = int(round(tau / DT))
    ud = np.r_[np.zeros(d), u[: N - d]]
    if hold == "foh":
        y0 = signal.lsim((NUM, DEN), ud, np.arange(N) * DT, interp=True)[1]
    else:
        y0 = signal.dlsim(signal.cont2discrete((NUM, DEN), DT, "zoh"), ud)[1][:, 0]
    y = y0 + 10 ** (-30 / 20) * np.std(y0) * rng.standard_normal(N)
    return from_arrays(u, y, dt=DT), y, y0


@pytest.fixture(scope="module")
def runs():
    out = {}
    for hold in ("zoh", "foh"):
        for tau in (0.0, 0.08):
            data, y, y0 = _data(hold, tau)
            out[hold, tau] = (diagnose(data, MODEL), ser_db(y, y - y0))
    return out


@pytest.mark.parametrize("hold", ["zoh", "foh"])
def test_the_true_model_flags_nothing_and_scores_its_exact_ser(runs, hold):
    r, exact = runs[hold, 0.0]
    assert r["intersample"]["chosen"] == hold, r["intersample"]
    assert not any(c.get("significant") for c in r["candidates"]), r["verdict"]
    assert abs(r["baseline"]["ser_db"] - exact) < 0.1, (r["baseline"]["ser_db"], exact)


@pytest.mark.parametrize("hold", ["zoh", "foh"])
def test_a_delay_is_estimated_without_the_half_sample(runs, hold):
    r, _ = runs[hold, 0.08]
    assert r["intersample"]["chosen"] == hold, r["intersample"]
    top = r["candidates"][0]
    assert top["kind"] == "delay" and top["significant"], r["verdict"]
    assert abs(top["params"]["tau"] - 0.08) < 0.02 * 0.08, top["params"]
