"""The identification case files agree with the study modules that use them."""

import numpy as np
import pytest

from morbench import denery_study, ident_cases, passeri_study
from morbench.errors import MorbenchError


def test_c8_case_is_eq_6_3_and_the_study_truth():
    c = ident_cases.load("c8")
    th = c["truth"]["theta"]
    np.testing.assert_allclose([th["b1"], th["b0"], -th["a1"], -th["a0"]],
                               denery_study.TRUTH_DENERY)
    assert c["experiment"]["maneuvers"]["bias_std"] == denery_study.MANEUVER_LAWS["bias"]


def test_f105b_long_case_rebuilds_the_study_truth():
    c = ident_cases.load("f105b-long")
    from morbench.canonical import passeri_canonical
    F, G = passeri_study._discretize(c["A"], c["B"], c["sample_interval"])
    Fc, Gc, _ = passeri_canonical(F, G, np.eye(3, 4))
    F0, G0, _ = passeri_study.longitudinal()
    np.testing.assert_allclose(Fc, F0, atol=1e-9)
    np.testing.assert_allclose(Gc, G0, atol=1e-9)
    assert c["checkpoints"] == list(passeri_study.CHECKPOINTS)


def test_unknown_case_is_refused():
    with pytest.raises(MorbenchError, match="unknown identification case 'x'"):
        ident_cases.load("x")
