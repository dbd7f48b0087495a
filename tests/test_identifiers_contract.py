"""The identifier contract: registry refusals and the parameter convention."""

import control as ct
import numpy as np
import pytest

from morbench.core.errors import MorbenchError
from morbench.identification.registry import get_identifier, param_names, tf_params


def test_unknown_identifier_is_refused_with_the_list():
    with pytest.raises(MorbenchError, match="unknown identifier 'nope'"):
        get_identifier("nope")


def test_param_convention_is_ascending_and_monic():
    # 2 y'' + 6 y' + 16 y = 10 u  ->  a0 = 8, a1 = 3, b0 = 5 (Shen section 2.4)
    theta = tf_params(ct.tf([10.0], [2.0, 6.0, 16.0]))
    np.testing.assert_allclose(theta, [8.0, 3.0, 5.0])
    assert param_names(2, 0) == ["a0", "a1", "b0"]
