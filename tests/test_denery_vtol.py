"""Denery section 6.2: the nonlinear VTOL model identified by the combined algorithm."""

import numpy as np

from morbench.studies import vtol


def test_noise_free_derivative_method_and_output_error_recover_the_truth():
    de = vtol.multistep(201, 0.05)
    y0 = vtol.simulate(vtol._vec(vtol.TRUTH), de, 0.05)[0]
    res = vtol.identify(y0, de, 0.05, oe_passes=2)
    truth = vtol._vec(vtol.TRUTH)
    scale = np.maximum(np.abs(truth), 1e-3)  # M_0 = 0: absolute below 1e-3
    for est in (res["history"][0], res["history"][-1]):
        assert np.max(np.abs(est - truth) / scale) < 1e-6


def test_equation_error_is_biased_and_output_error_is_not():
    df = vtol.study()
    z_oe = (df["output error 5"] - df["simulated value"]) / df["estimated std"]
    z_ee = (df["equation error"] - df["simulated value"]) / df["estimated std"]
    assert np.all(np.abs(z_oe) < 3.0), z_oe.tolist()  # every derivative within 3 std
    assert np.sum(np.abs(z_ee) > 3.0) >= 8, z_ee.tolist()  # the derivative method is not
