import control as ct
import numpy as np
import pytest

from morbench.core.errors import MorbenchError
from morbench.core.systems import (
    check_plant,
    coefficients,
    is_stable,
    system_from_spec,
    tf_from_spec,
)


def test_descending_ascending_and_factors_agree():
    a = tf_from_spec({"num": [2, 1], "den": [1, 3, 2]})
    b = tf_from_spec({"num": [1, 2], "den": [2, 3, 1], "ascending": True})
    c = tf_from_spec({"num_factors": [[2, 1]], "den_factors": [[1, 1], [1, 2]]})
    for s in (b, c):
        np.testing.assert_allclose(coefficients(s)[0], coefficients(a)[0])
        np.testing.assert_allclose(coefficients(s)[1], coefficients(a)[1])


def test_denominator_made_monic_and_feedthrough_added():
    s = tf_from_spec({"num": [2], "den": [2, 4], "feedthrough": 3.0})
    num, den = coefficients(s)
    np.testing.assert_allclose(den, [1, 2])
    np.testing.assert_allclose(num, [3, 7])  # 1/(s+2) + 3 = (3s + 7)/(s+2)


@pytest.mark.parametrize(
    "spec, fragment",
    [
        ({"den": [1, 1]}, "needs 'num'"),
        ({"num": [1], "den": [1, float("nan")]}, "NaN or inf"),
        ({"num": ["a"], "den": [1, 1]}, "list of numbers"),
        ({"num": [1], "den": [0, 0]}, "denominator is zero"),
        ([1, 2], "must be an object"),
        ({"num": [1], "num_factors": [[1]], "den": [1, 1]}, "both"),
    ],
)
def test_bad_specs_are_refused_with_a_named_problem(spec, fragment):
    with pytest.raises(MorbenchError, match=fragment):
        tf_from_spec(spec)


def test_state_space_spec():
    s = system_from_spec({"A": [[-1]], "B": [[1]], "C": [[2]], "D": [[0]]})
    assert isinstance(s, ct.StateSpace)
    assert float(s.dcgain()) == pytest.approx(2.0)
    with pytest.raises(MorbenchError, match="missing"):
        system_from_spec({"A": [[-1]], "B": [[1]]})


def test_check_plant_refuses_unstable_improper_and_mimo():
    with pytest.raises(MorbenchError, match="unstable"):
        check_plant(ct.tf([1], [1, -1]))
    with pytest.raises(MorbenchError, match="SISO"):
        check_plant(ct.rss(3, 2, 1))
    with pytest.raises(MorbenchError, match="continuous-time"):
        check_plant(ct.tf([1], [1, 0.5], dt=0.1))
    assert is_stable(ct.tf([1], [1, 2, 1]))
    assert not is_stable(ct.tf([1], [1, 0, 1]))  # poles on the axis are not stable
