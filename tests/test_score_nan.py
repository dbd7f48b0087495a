"""A score that comes out NaN is an error naming it, never a number in a table."""

import math

import control as ct
import pytest

from morbench.core import score
from morbench.core.errors import MorbenchError
from morbench.reduction import cases


def test_a_nan_score_is_refused_with_its_name(monkeypatch):
    h3 = cases.get("H3")
    ok = score.score_model(h3.plant, h3.published["BR"].system, band="0.1:10", order=3)
    assert all(not (isinstance(v, float) and math.isnan(v)) for v in ok.values())
    monkeypatch.setattr(score, "ser_f", lambda *a, **k: math.nan)
    with pytest.raises(MorbenchError, match=r"score\(s\) ser_f_db came out NaN"):
        score.score_model(h3.plant, h3.published["BR"].system, band="0.1:10", order=3)


def test_inf_stays_a_value():
    h6 = cases.get("H6")
    unstable = ct.tf([1.0], [1.0, -1.0])
    out = score.score_model(h6.plant, unstable, band="0.1:10", order=2)
    assert out["hinf_error"] == math.inf and out["stable"] is False
