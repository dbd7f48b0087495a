"""The identification case files agree with the study modules that use them."""

import numpy as np
import pytest

from morbench.core.errors import MorbenchError
from morbench.identification.cases import get, load_study
from morbench.studies import denery_study, passeri_study


def test_c8_case_is_eq_6_3_and_the_study_truth():
    c = load_study("c8")
    th = c["truth"]["theta"]
    np.testing.assert_allclose([th["b1"], th["b0"], -th["a1"], -th["a0"]],
                               denery_study.TRUTH_DENERY)
    assert c["experiment"]["maneuvers"]["bias_std"] == denery_study.MANEUVER_LAWS["bias"]


def test_f105b_long_case_rebuilds_the_study_truth():
    c = load_study("f105b-long")
    from morbench.core.canonical import passeri_canonical
    F, G = passeri_study._discretize(c["A"], c["B"], c["sample_interval"])
    Fc, Gc, _ = passeri_canonical(F, G, np.eye(3, 4))
    F0, G0, _ = passeri_study.longitudinal()
    np.testing.assert_allclose(Fc, F0, atol=1e-9)
    np.testing.assert_allclose(Gc, G0, atol=1e-9)
    assert c["checkpoints"] == list(passeri_study.CHECKPOINTS)


def test_unknown_case_is_refused():
    with pytest.raises(MorbenchError, match="unknown identification case 'x'"):
        load_study("x")


def test_benchmark_cases_hold_the_study_truths():
    # the same experiments as identification-benchmark cases, read by the one loader
    import scipy.linalg as sla

    c8 = get("c8")
    np.testing.assert_allclose(c8.den, [1.0, 2.276, 2.558])
    np.testing.assert_allclose(c8.num[0][0], [-1.913, -1.82])
    a = np.exp(-0.05 / 0.2)  # the AR(1) of the printed 0.2 s correlation time, unit variance
    np.testing.assert_allclose(c8.noise.filter_den, [1.0, -a], rtol=1e-7)
    np.testing.assert_allclose(c8.noise.filter_num, [np.sqrt(1 - a * a)], rtol=1e-7)
    man = get("c8-maneuvers")
    np.testing.assert_allclose(man.ss[0], denery_study.C8["F"])
    for name, builder, T in (("f105b-long", passeri_study.longitudinal, 0.783),
                             ("f105b-lat", passeri_study.lateral, 0.318)):
        c = get(name)
        A, B = c.ss[0], c.ss[1]
        assert c.dt == pytest.approx(T, rel=1e-12)
        F, G, _ = builder()
        # the same continuous system: the canonical discrete F of the study has its spectrum
        np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(sla.expm(A * T))),
                                   np.sort_complex(np.linalg.eigvals(F)), rtol=1e-6)
        assert B.shape[1] == G.shape[1]
