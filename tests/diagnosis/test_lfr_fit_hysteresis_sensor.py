"""The grey-box fitter on Bouc-Wen hysteresis seen through a sensor lag (a record made by
solve_ivp; the case, the start and the assertions are ``test_lfr_fit.py``'s).

Its own file so that ``pytest -n 2 --dist loadfile`` runs it beside, not after, the Bouc-Wen
case without the lag: each takes minutes.
"""

from __future__ import annotations

import pytest
from test_lfr_fit import SENSOR_CASE, SLOW, check


@pytest.mark.slow
def test_fit_recovers_bouc_wen_through_a_sensor_lag():
    assert SENSOR_CASE in SLOW
    check(SENSOR_CASE)
