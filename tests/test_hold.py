"""The one hold module: its check, and the rule for ``auto`` on data the suite did not make
(``scipy.signal.cont2discrete`` + ``dlsim`` for ZOH, ``scipy.signal.lsim`` for FOH)."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest
from scipy import signal

from morbench.core.errors import MorbenchError
from morbench.core.hold import HOLD_TIE, check_hold, judge_hold, judge_model

# the C-8 short-period model: q'' + 2.276 q' + 2.558 q = -1.913 de' - 1.82 de
NUM, DEN = [-1.913, -1.82], [1.0, 2.276, 2.558]
DT = 0.02


def _doublet(T: float = 10.0) -> tuple[np.ndarray, np.ndarray]:
    t = np.arange(0.0, T, DT)
    u = np.where(t < 0.5, 1.0, np.where(t < 1.0, -1.0, 0.0)) * (t >= 0.0)
    return t, u


def _smooth(T: float = 20.0) -> tuple[np.ndarray, np.ndarray]:
    t = np.arange(0.0, T, DT)
    return t, np.sin(0.9 * t) + 0.5 * np.sin(2.3 * t + 0.4)


def zoh_data(t, u):
    d = signal.cont2discrete(signal.tf2ss(NUM, DEN), DT, method="zoh")
    return signal.dlsim(d[:4] + (DT,), u)[1][:, 0]


def foh_data(t, u):
    return signal.lsim((NUM, DEN), u, t, interp=True)[1]


@pytest.mark.parametrize("bad", ["bogus", "ZOH2", 3, "", "average"])
def test_one_check_one_message(bad):
    with pytest.raises(MorbenchError, match=r"choose zoh \(input held between samples\), foh "
                                            r"\(linear between samples\) or auto"):
        check_hold(bad)


def test_check_reads_case_and_none():
    assert check_hold(" FOH ") == "foh"
    assert check_hold(None) == "auto"
    with pytest.raises(MorbenchError, match="or foh"):
        check_hold("auto", auto=False)
    assert check_hold("next", auto=False, extra=("average", "next")) == "next"


def test_the_likelihood_decides_beyond_the_threshold():
    c = judge_hold({"zoh": 1.0, "foh": 2.0}, 1000, np.zeros(1000))
    assert (c.hold, c.alike) == ("zoh", False) and c.log_ratio < -HOLD_TIE


def test_alike_keeps_the_declared_hold_else_the_input_decides():
    rss = {"zoh": 1.0, "foh": 1.0 + 1e-4}  # N ln(.) = 0.1: alike
    rng = np.random.default_rng(0)
    white = rng.standard_normal(1000)
    assert judge_hold(rss, 1000, white, "foh").hold == "foh"
    c = judge_hold(rss, 1000, white)
    assert c.alike and c.hold == "zoh" and "alike" in c.reason
    stairs = np.repeat(rng.standard_normal(100), 10)
    assert judge_hold(rss, 1000, stairs).hold == "zoh"
    _, smooth = _smooth()
    assert judge_hold(rss, smooth.size, smooth).hold == "foh"


@pytest.mark.parametrize("make,want", [(zoh_data, "zoh"), (foh_data, "foh")])
def test_the_true_model_is_judged_under_both_holds(make, want):
    """Noise-free data of the true model: the rule names the hold the data were made with,
    far beyond the threshold (|N ln| > 1000), and the true hold fits to the rounding floor."""
    t, u = _doublet()
    y = make(t, u)
    c, ser = judge_model(ct.tf(NUM, DEN), t, u, y)
    assert c.hold == want and not c.alike and abs(c.log_ratio) > 1000
    assert ser[want] > 200.0 and ser[want] - ser["foh" if want == "zoh" else "zoh"] > 100.0
