"""The printed thesis numbers reproduced live (Shen 1993, chapter 3)."""

import pytest

from morbench.core.score import ser_f
from morbench.core.systems import is_stable
from morbench.reduction import cases
from morbench.reduction.evidence import br_reproduction

DEN_TOL = 1e-3  # relative, every printed denominator coefficient
NUM_TOL = 2e-3  # relative, every printed numerator coefficient


@pytest.mark.parametrize("name", ["H1", "H2", "H3", "H4", "H5", "H6"])
def test_bt_matchdc_reproduces_the_printed_br_model(name):
    ev = br_reproduction(cases.get(name))
    assert ev["den_rel_max"] < DEN_TOL, ev
    assert ev["num_rel_max"] < NUM_TOL, ev


@pytest.mark.parametrize("name", ["H1", "H2", "H3", "H4", "H5"])
def test_printed_numerators_lack_the_s_to_the_r_coefficient(name):
    ev = br_reproduction(cases.get(name))
    assert ev["dropped"] is not None and abs(ev["dropped"]) > 1e-3


def test_h6_br_keeps_its_feedthrough_coefficient():
    ev = br_reproduction(cases.get("H6"))
    assert ev["dropped"] is None
    assert ev["num_computed"][0] == pytest.approx(-266.884, rel=NUM_TOL)


def test_h1_printed_plant_does_not_reproduce_eq_3_5():
    ev = br_reproduction(cases.get("H1"), plant="printed")
    assert ev["den_rel_max"] > 0.5


def test_h5_printed_constant_is_an_ocr_slip():
    ev = br_reproduction(cases.get("H5"))
    assert ev["num_rel_max"] < NUM_TOL
    assert ev["num_rel_printed_max"] > 0.8  # 116.8597 against 16.8599


def test_h2_thesis_ser_numbers_over_its_graphic_range():
    # Shen §3.3, Example 2: AWLS-low leads B-R "numerically (18.11/15.91)".
    h2 = cases.get("H2")
    band = h2.band("full")
    assert ser_f(h2.plant, h2.published["AWLS-low"].system, band) == pytest.approx(18.11, abs=0.02)
    assert ser_f(h2.plant, h2.published["BR"].system, band) == pytest.approx(15.91, abs=0.02)


def test_h4_printed_ffpade_is_unstable_and_the_others_are_not():
    for c in (cases.get(n) for n in cases.names()):
        for m in c.published.values():
            assert is_stable(m.system) == ((c.name, m.name) != ("H4", "FFPade")), (c.name, m.name)
