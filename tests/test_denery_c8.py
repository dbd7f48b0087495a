"""Denery's C-8 studies (section 6.1): the equation-error bias and its removal, the input
reading of figure 13, the eight-maneuver scatter of figures 14-16 and the multi-record effect
ranking.  Seeded; tolerances stated per assertion."""

import numpy as np
import pytest

from morbench.core.errors import MorbenchError
from morbench.studies import denery_study as d


@pytest.fixture(scope="module")
def six():
    return d.six_runs(mc_pairs=10)


def test_equation_error_is_biased_and_the_combined_algorithm_is_not(six):
    mc = six.montecarlo.set_index(["method", "param"])
    for p in ("b0", "a1", "a0"):  # figure 5: a definite bias (here > 3 standard errors)
        assert abs(mc.loc[("equation error", p), "bias/std_error"]) > 3
    for p in ("b1", "b0", "a1", "a0"):  # figure 6: removed (within 2.5 standard errors)
        assert abs(mc.loc[("combined", p), "bias/std_error"]) < 2.5


def test_equation_error_settles_by_the_second_iteration(six):
    it = six.iterations[six.iterations["method"] == "equation error"].set_index("iteration")
    cols = list(d.DENERY_NAMES)
    step2 = np.abs(it.loc[3, cols].to_numpy() - it.loc[2, cols].to_numpy())
    step1 = np.abs(it.loc[2, cols].to_numpy() - it.loc[1, cols].to_numpy())
    assert np.all(step2 <= step1 + 1e-12) and np.max(step2) < 0.05


def test_figure_13_reading_shifts_have_the_printed_directions():
    tab = d.input_readings().set_index("u_bar(t_j) read as")
    avg = tab.iloc[1][list(d.DENERY_NAMES)].to_numpy(float)
    zoh = tab.iloc[0][list(d.DENERY_NAMES)].to_numpy(float)
    nxt = tab.iloc[2][list(d.DENERY_NAMES)].to_numpy(float)
    printed = {"avg": [-1.968, -0.589, -1.982, -1.556], "zoh": [-2.091, -0.290, -2.131, -1.255],
               "next": [-1.832, -0.941, -1.881, -1.909]}
    np.testing.assert_array_equal(np.sign(zoh - avg),
                                  np.sign(np.subtract(printed["zoh"], printed["avg"])))
    np.testing.assert_array_equal(np.sign(nxt - avg),
                                  np.sign(np.subtract(printed["next"], printed["avg"])))
    # the average reading of continuous data is near the truth: O(dt^2), here < 1 %
    np.testing.assert_allclose(avg, d.TRUTH_DENERY, rtol=1e-2)


def test_hidden_input_bias_is_named_first_and_the_scatter_falls():
    laws = {"x1(0)": 0.0, "x2(0)": 0.0, "bias": 0.01, "noise": 0.002}
    recs = [r[:3] for r in d.maneuver_records(6, seed=99, laws=laws)]
    tab = d.effect_scatter(recs, effects={"none": {}, "initial-state": {"estimate_x0": True},
                                          "input-bias": {"estimate_bias": True}})
    assert tab.iloc[0]["effect"] == "input-bias"
    assert tab.iloc[0]["scatter / none"] < 0.01  # scatter falls by > 100x
    assert tab.iloc[0]["residual / none"] < 1.0


def test_effect_scatter_refuses_empty_and_single_records():
    t, u, y = d.c8_record(2.0)
    with pytest.raises(MorbenchError, match="record 2 is empty"):
        d.effect_scatter([(t, u, y), (t[:0], u[:0], y[:0])])
    with pytest.raises(MorbenchError, match="at least two records"):
        d.effect_scatter([(t, u, y)])
