"""Optimal Hankel-norm approximation: Glover's bounds on every plant, repeated values."""

import control as ct
import numpy as np
import pytest
from morbench_reducers.hankel import HankelNormApproximation, hankel_reduce

import morbench
from morbench.core.errors import MorbenchError
from morbench.core.score import hankel_bound, hinf_error
from morbench.core.systems import is_stable
from morbench.reduction import cases

NAMES = ["H1", "H2", "H3", "H4", "H5", "H6"]


def _balanced_siso(sig, b, signs, kappa):
    """A balanced SISO realization with Gramians diag(sig) (repeated values allowed).

    Off-diagonal entries solve the two Lyapunov equations entrywise; inside a block of equal
    sigma only the symmetric part is fixed, the skew part ``kappa`` keeps it minimal.
    """
    n = len(sig)
    c = signs * b
    a = np.zeros((n, n))
    for i in range(n):
        a[i, i] = -b[i] ** 2 / (2 * sig[i])
        for j in range(i + 1, n):
            if sig[i] == sig[j]:
                sym = -b[i] * b[j] / sig[i]
                a[i, j], a[j, i] = sym / 2 + kappa / 2, sym / 2 - kappa / 2
            else:
                m = [[sig[j], sig[i]], [sig[i], sig[j]]]
                a[i, j], a[j, i] = np.linalg.solve(m, [-b[i] * b[j], -c[i] * c[j]])
    return ct.ss(a, b[:, None], c[None, :], 0.0)


@pytest.mark.parametrize("name", NAMES)
def test_glover_bounds_on_every_plant(name):
    c = cases.get(name)
    r = c.order
    red, info = hankel_reduce(c.plant, r, full_output=True)
    assert red.nstates == r and is_stable(red)
    hsv = np.asarray(ct.hsvd(ct.ss(c.plant)))
    sigma = hankel_bound(c.plant, r)
    err = hinf_error(c.plant, red)
    tail = hsv[r:].sum()
    assert sigma * (1 - 1e-9) <= err <= tail * (1 + 1e-9)
    # tighter: sigma_{r+1} + the distinct tail beyond it (Glover 1984, Thm 9.7)
    assert err <= info["hsv"][r] + info["hsv"][r + 1 :].sum() + 1e-9 * hsv[0]
    # the Hankel-norm error is exactly sigma_{r+1}: the largest HSV of G - Gr
    e_hsv = np.asarray(ct.hsvd(ct.ss(c.plant) - red))
    assert e_hsv[0] == pytest.approx(info["hsv"][r], rel=1e-7)
    assert abs(info["hsv"][r] - sigma) <= 1e-7 * hsv[0]
    # G - G^ (with the anti-stable part) is all-pass with gain sigma_{r+1}
    w = np.logspace(-3, 5, 300)
    gain = np.abs(np.asarray((ct.ss(c.plant) - info["dilation"])(1j * w))).ravel()
    np.testing.assert_allclose(gain, info["hsv"][r], rtol=1e-9)


@pytest.mark.parametrize("name", NAMES)
def test_without_d_term_hankel_error_is_the_same(name):
    c = cases.get(name)
    full = hankel_reduce(c.plant, c.order)
    bare = hankel_reduce(c.plant, c.order, feedthrough="none")
    np.testing.assert_allclose(bare.A, full.A)
    e = np.asarray(ct.hsvd(ct.ss(c.plant) - bare))[0]
    assert e == pytest.approx(hankel_bound(c.plant, c.order), rel=1e-6)


def test_repeated_sigma_r_plus_1_is_handled():
    sig = np.array([2.0, 1.0, 1.0, 0.5])
    g = _balanced_siso(sig, np.array([1.0, 0.7, 1.2, 0.4]), np.array([1, 1, 1, -1.0]), 0.8)
    np.testing.assert_allclose(ct.hsvd(g), sig, rtol=1e-9)
    red, info = hankel_reduce(g, 1, full_output=True)
    assert info["multiplicity"] == 2
    assert red.nstates == 1 and is_stable(red)
    assert np.asarray(ct.hsvd(g - red))[0] == pytest.approx(1.0, rel=1e-9)
    err = hinf_error(g, red)
    assert 1.0 - 1e-9 <= err <= 1.0 + 0.5 + 1e-9  # sigma_2 + sigma_4 (distinct tail)
    w = np.logspace(-3, 3, 200)
    gain = np.abs(np.asarray((g - info["dilation"])(1j * w))).ravel()
    np.testing.assert_allclose(gain, 1.0, rtol=1e-9)
    # order 3 (sigma_4 simple) works from a transfer function too
    red3 = hankel_reduce(ct.tf(g), 3)
    assert hinf_error(g, red3) <= 0.5 * (1 + 1e-9)


def test_order_splitting_a_repeated_value_is_refused():
    sig = np.array([2.0, 1.0, 1.0, 0.5])
    g = _balanced_siso(sig, np.array([1.0, 0.7, 1.2, 0.4]), np.array([1, 1, 1, -1.0]), 0.8)
    with pytest.raises(MorbenchError, match="splits a repeated Hankel singular.*order 1 or 3"):
        hankel_reduce(g, 2)


def test_metadata_and_bad_input():
    r = HankelNormApproximation()
    assert r.name == "hankel" and r.needs == "plant" and not r.uses_band and r.description
    h3 = cases.get("H3")
    with pytest.raises(MorbenchError, match="between 1 and 5"):
        r.reduce(h3.plant, 0)
    with pytest.raises(MorbenchError, match="takes no option"):
        r.reduce(h3.plant, 3, typo=1)
    with pytest.raises(MorbenchError, match="feedthrough must be"):
        r.reduce(h3.plant, 3, feedthrough="maybe")
    with pytest.raises(MorbenchError, match="unstable"):
        r.reduce(ct.tf([1, 2], [1, 1, -2, 1]), 2)
    red = r.reduce(h3.plant, 3, band=h3.band("default"), case=h3)  # band-blind: ignored
    assert red.nstates == 3


# --- the H-inf error is checked against the method's own bounds -----------


def _rss(n, seed):
    np.random.seed(1000 * n + seed)  # noqa: NPY002 - control.rss draws from the global RNG
    return ct.rss(n, 1, 1)


@pytest.mark.parametrize("n, r", [(10, 3), (20, 5), (40, 8), (60, 10)])
def test_random_plants_meet_the_bounds_without_fallback(n, r):
    import warnings

    from morbench.core.errors import MorbenchWarning

    for seed in range(2):
        plant = _rss(n, seed)
        with warnings.catch_warnings():
            warnings.filterwarnings("error", ".*outside its guaranteed", MorbenchWarning)
            res = morbench.reduce(plant, r, "hankel", return_result=True)
        lo, hi = res.bounds["hinf_lower"], res.bounds["hinf_upper"]
        err = ct.linfnorm(ct.ss(plant) - res.model)[0]
        assert lo * (1 - 1e-6) <= err <= hi * (1 + 1e-6), (n, seed, err, lo, hi)
        assert "fallback" not in res.info


def test_a_model_outside_its_bound_falls_back_to_bt_with_a_warning():
    from morbench_reducers.hankel import checked_against_bound

    from morbench.core.balanced import hankel_singular_values
    from morbench.core.errors import MorbenchWarning

    h3 = morbench.cases.get("H3")
    hsv = hankel_singular_values(h3.plant)
    wrong = ct.ss(ct.tf([50.0], [1.0, 1.0]))  # H-inf error far above the bound
    with pytest.warns(MorbenchWarning, match="outside its guaranteed bounds"):
        res = checked_against_bound(h3.plant, 1, wrong, hsv, 1, "glover")
    bt = ct.balred(ct.ss(h3.plant), 1, method="truncate")
    np.testing.assert_allclose(res.model.dcgain(), bt.dcgain(), rtol=1e-10)
    assert res.info["fallback"].startswith("balanced truncation")
    assert res.bounds["hinf_upper"] == pytest.approx(2 * hsv[1:].sum())
