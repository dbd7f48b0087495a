"""Algorithms 6 and 7 (morbench.core.mft.constrained): noise-free recovery of the NASA models, the
SISO special case against Algorithm 2 (estimate.py, an independent code path), data generated
another way, and the refusals."""

import control as ct
import numpy as np
import pytest
from f18util import relerr
from scipy import signal

from morbench.core.errors import MorbenchError
from morbench.core.mft.constrained import constrained_awls
from morbench.core.mft.estimate import mft_estimate


@pytest.mark.parametrize("nu", [0.1, 1.0])
def test_algorithm6_noise_free_longitudinal(longitudinal, nu):
    # §5.2: delta_h -> (alpha, q), n = 2, M = 9; the printed A.3-A.4 to 1e-4 relative
    # (measured: ~1e-7 denominator, ~3e-7 numerators)
    c, df = longitudinal
    r = constrained_awls(df.t, df["delta_h"], df[["alpha", "q"]], 2, M=9, nu=nu)
    assert r.converged
    assert relerr(np.roots(r.den), np.roots(c.published_den())) < 1e-4
    assert relerr(r.den, c.published_den()) < 1e-4
    assert relerr(r.num, c.published_num()) < 1e-4
    H = r.to_tf()
    assert (H.noutputs, H.ninputs) == (2, 1)
    for k in range(2):  # one common denominator in every entry
        assert np.allclose(H.den[k][0], r.den)


@pytest.mark.parametrize("outputs", [["beta", "p", "r", "phi"], ["beta", "p", "r"]])
def test_algorithm7_noise_free_lateral(lateral, outputs):
    # §5.3: (delta_a, delta_r) -> 2I4O / 2I3O, n = 4, M = 10; B.3-B.5 to 1e-4 relative
    c, df = lateral
    r = constrained_awls(df.t, df[c.inputs], df[outputs], 4, M=10, nu=1.0)
    assert r.converged
    assert relerr(np.sort_complex(np.roots(r.den)), np.sort_complex(np.roots(c.published_den()))
                  ) < 1e-4
    assert relerr(r.num, c.published_num(outputs)) < 1e-4
    # per channel too (each numerator relative to its own size)
    for k in range(len(outputs)):
        for j in range(2):
            ref = c.published_num(outputs)[k, j]
            assert np.max(np.abs(r.num[k, j] - ref)) < 1e-4 * np.max(np.abs(ref)) + 1e-8


def test_single_output_equals_algorithm2():
    # p = m = 1: Algorithm 6 reduces to Algorithm 2; estimate.py is a separate implementation
    t = np.linspace(0, 20, 1001)
    rng = np.random.default_rng(3)
    u = signal.lfilter(*signal.butter(2, 0.05), rng.standard_normal(t.size))
    y = signal.lsim(([2.0, 1.0], [1.0, 0.8, 2.0]), u, t)[1] + 0.01 * rng.standard_normal(t.size)
    a = constrained_awls(t, u, y, 2, M=15, tol=1e-12, max_iter=200)
    b = mft_estimate(t, u, y, 2, method="awls", M=15, tol=1e-12, max_iter=200)
    assert np.allclose(a.den, b.den, rtol=1e-7) and np.allclose(a.num[0, 0], b.num, rtol=1e-7)


def test_data_from_state_space_with_zoh_excitation():
    # another generator: B.1's state-space model (not the printed polynomials), a random-phase
    # multisine (not the pilot inputs), exact ZOH-free continuous simulation on a fine grid
    from morbench.identification.f18.case import load_case

    c = load_case("f18-lateral")
    sys = c.state_space()
    tf_ = np.arange(0, 20.48, 0.001)
    rng = np.random.default_rng(7)
    w = np.linspace(0.2, 3.0, 12)
    U = np.stack([np.sin(np.outer(tf_, w) + rng.uniform(0, 6.3, w.size)).sum(1) * 0.01
                  for _ in range(2)], axis=1)
    _, Y, _ = signal.lsim((sys.A, sys.B, sys.C, sys.D), U, tf_)
    t, U, Y = tf_[::20], U[::20], Y[::20]
    r = constrained_awls(t, U, Y, 4, M=12)
    assert relerr(r.den, np.poly(sys.A)) < 1e-4
    H = ct.ss2tf(sys)
    # beta / delta_r numerator over the common denominator, from B.1 exactly
    num = np.asarray(H.num[0][1], float) / np.asarray(H.den[0][1], float)[0]
    q = np.polydiv(np.poly(sys.A), np.asarray(H.den[0][1], float) / H.den[0][1][0])[0]
    assert relerr(r.num[0, 1][-np.polymul(num, q).size:], np.polymul(num, q)) < 1e-4


def test_nu_changes_the_cost_not_the_noise_free_answer(longitudinal):
    c, df = longitudinal
    rng = np.random.default_rng(0)
    Y = df[["alpha", "q"]].to_numpy() + rng.standard_normal((len(df), 2)) * c.unit_sigma() * 3
    a = constrained_awls(df.t, df["delta_h"], Y, 2, M=9, nu=1e-3)
    b = constrained_awls(df.t, df["delta_h"], Y, 2, M=9, nu=1e3)
    assert not np.allclose(a.den, b.den, rtol=1e-6)  # with noise, nu matters
    assert a.nu.tolist() == [1.0, 1e-3]


def test_inner_sweeps_reach_the_same_fixed_point(longitudinal):
    c, df = longitudinal
    rng = np.random.default_rng(1)
    Y = df[["alpha", "q"]].to_numpy() + rng.standard_normal((len(df), 2)) * c.unit_sigma()
    a = constrained_awls(df.t, df["delta_h"], Y, 2, M=9, tol=1e-12, max_iter=50)
    b = constrained_awls(df.t, df["delta_h"], Y, 2, M=9, tol=1e-12, max_iter=500, inner="alternate")
    assert a.converged and b.converged
    assert np.allclose(a.den, b.den, rtol=1e-7)


@pytest.mark.parametrize("kw, frag", [
    ({"nu": -0.1}, "nu must be >= 0"),
    ({"nu": [1, 2, 3]}, "nu must be one number"),
    ({"M": None}, "exactly one of M"),
    ({"order": 0}, "order must be a positive"),
    ({"num_degree": 3}, "num_degree must be"),
    ({"M": 460}, "Nyquist"),
])
def test_refusals(longitudinal, kw, frag):
    c, df = longitudinal
    args = {"order": 2, "M": 9, **kw}
    order = args.pop("order")
    with pytest.raises(MorbenchError, match=frag):
        constrained_awls(df.t, df["delta_h"], df[["alpha", "q"]], order, **args)


def test_channels_of_different_lengths_refused(longitudinal):
    c, df = longitudinal
    with pytest.raises(MorbenchError, match="samples but t has"):
        constrained_awls(df.t, df["delta_h"], df[["alpha", "q"]].iloc[:-5], 2, M=9)


def test_inputs_not_modified(longitudinal):
    c, df = longitudinal
    U = df["delta_h"].to_numpy().copy()
    Y = df[["alpha", "q"]].to_numpy().copy()
    U0, Y0 = U.copy(), Y.copy()
    constrained_awls(df.t, U, Y, 2, M=9)
    assert np.array_equal(U, U0) and np.array_equal(Y, Y0)


def test_covariance_in_theta_order(longitudinal):
    from morbench.identification.registry import get_identifier

    c, df = longitudinal
    rng = np.random.default_rng(2)
    Y = df[["alpha", "q"]].to_numpy() + rng.standard_normal((len(df), 2)) * c.unit_sigma()
    res = get_identifier("awls-mimo").identify(df.t.to_numpy(), df["delta_h"].to_numpy(), Y, 2,
                                               M=9)
    r = constrained_awls(df.t, df["delta_h"], Y, 2, M=9)
    std = res.std()
    # a0 is den[2], a1 den[1]; b0_y1u1 is num[0, 0, 1]
    assert np.isclose(std[0], r.den_std[1]) and np.isclose(std[1], r.den_std[0])
    assert np.isclose(std[2], r.num_std[0, 0, 1]) and np.isclose(std[3], r.num_std[0, 0, 0])
    assert res.param_names[:4] == ["a0", "a1", "b0_y1u1", "b1_y1u1"]


def test_fast_response_equals_python_control_route(lateral):
    from morbench.core.mft.constrained import ser_db

    c, df = lateral
    rng = np.random.default_rng(5)
    Y = df[c.outputs].to_numpy() + rng.standard_normal((len(df), 4)) * c.unit_sigma() * 3
    r = constrained_awls(df.t, df[c.inputs], Y, 4, M=10)
    t, U = df.t.to_numpy(), df[c.inputs].to_numpy()
    assert np.allclose(r.ser_db(t, U, Y), ser_db(r.to_tf(), t, U, Y), atol=1e-6)
