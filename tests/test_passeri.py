"""Passeri's identifier: the printed F-105B canonical matrices, noise-free recovery, the
sequential update against the batch sums, the bias compensation, the table metric."""

import numpy as np
import pytest
import scipy.signal as sig

from morbench.core.errors import MorbenchError
from morbench.identification.passeri import PasseriSetup, SequentialPasseri, decade_error, estimate
from morbench.identification.registry import get_identifier
from morbench.studies import passeri_study as ps


def test_longitudinal_canonical_matches_eq_4_7():
    F, G, H = ps.longitudinal()
    printed_F = [[17.38291, 0.9741944, 0.05229372, -41.34906],
                 [-255.3931, -0.1074018, 0.7622623, 250.1421],
                 [-0.0256427, 3.135588e-4, -2.122424e-3, 1.039389]]
    np.testing.assert_allclose(F[1:], printed_F, rtol=2e-6)
    # G of (4.7); its g31 = -293.7646 (4.5 prints -293.9646: an OCR/typing slip, see docs)
    np.testing.assert_allclose(G[:, 0], [-1.133112, 46.14477, -293.7646, -1.148994], rtol=2e-6)


def test_lateral_canonical_matches_eq_4_12():
    F, G, H = ps.lateral()
    printed_F = [[0.1802022, 1.0148, 0.001268955, -0.2352869],
                 [0.1416865, -0.0611112, 0.9926234, 0.1836178],
                 [-0.2762777, 1.624717, 0.1921763, 1.071259]]
    np.testing.assert_allclose(F[1:], printed_F, rtol=1e-5, atol=1e-7)
    printed_G = [[0.6551825, 0.1850717], [-0.03037358, -0.1942935], [0.2932957, 0.181791],
                 [0.2319299, -0.5567527]]
    np.testing.assert_allclose(G, printed_G, rtol=2e-6)


@pytest.mark.parametrize("system", ["longitudinal", "lateral"])
def test_noise_free_identification_in_one_iteration(system):
    F, G, H = ps.longitudinal() if system == "longitudinal" else ps.lateral()
    n, r = G.shape
    setup = PasseriSetup.make(n, 3, r)
    rng = np.random.default_rng(4)
    u = rng.standard_normal((setup.first_samples + 9, r))
    x, Y = np.zeros(n), []
    for k in range(u.shape[0]):
        Y.append(H @ x)
        x = F @ x + G @ u[k]
    est = estimate(setup, np.array(Y), u, [1, 10])
    for Fh, Gh in est.values():  # "only one iteration is necessary" (section 4.2)
        np.testing.assert_allclose(Fh, F, rtol=1e-6, atol=1e-9 * np.abs(F).max())
        np.testing.assert_allclose(Gh, G, rtol=1e-6)
    seq = SequentialPasseri(setup)
    outs = [o for k in range(u.shape[0]) if (o := seq.update(Y[k], u[k])) is not None]
    assert len(outs) == 10 and seq.iteration == 10
    np.testing.assert_allclose(outs[-1][0], est[10][0], atol=1e-9)
    np.testing.assert_allclose(outs[0][1], est[1][1], atol=1e-9)


def test_plugin_recovers_c8_from_zoh_data_to_1e6():
    dt = 0.05
    t = np.arange(0.0, 10.0 + dt / 2, dt)
    u = 0.1 * np.random.default_rng(0).standard_normal(t.size)
    d = sig.cont2discrete(sig.tf2ss([-1.913, -1.82], [1.0, 2.276, 2.558]), dt, "zoh")
    _, y, _ = sig.dlsim((*d[:4], dt), u)
    r = get_identifier("passeri").identify(t, u, y.ravel(), 2)
    np.testing.assert_allclose(r.params, [2.558, 2.276, -1.82, -1.913], rtol=1e-6)


def test_bias_compensation_removes_the_least_squares_bias():
    # SISO, 10 dB noise on both input and output, long record: plain LS is biased, (3.38) not
    F, G, H = ps.longitudinal()
    rng = np.random.default_rng(7)
    z, w, R, Q = ps.simulate(F, G, H, 20000, 10.0, rng)
    plain = estimate(PasseriSetup.make(4, 3, 1), z, w, [19000])[19000]
    comp = estimate(PasseriSetup.make(4, 3, 1, R=R, Q=Q), z, w, [19000])[19000]
    names, truth = ps._free(F, G, 3)
    e_plain = np.median(decade_error(truth, ps._free(*plain, 3)[1]))
    e_comp = np.median(decade_error(truth, ps._free(*comp, 3)[1]))
    assert e_comp < 0.3 * e_plain


def test_decade_metric_reproduces_table_4_3():
    # f21 = 17.38291, estimate 48.73559 -> 0.3135268; f42 = 3.135588e-4, -2.934971e-3 -> 2.62141
    np.testing.assert_allclose(decade_error([17.38291, 3.135588e-4], [48.73559, -2.934971e-3]),
                               [0.3135268, 2.6214122], rtol=1e-5)


def test_printed_tables_are_complete():
    p = ps.printed_tables()
    assert len(p) == (16 * 3 + 20 * 3) * 5
    assert set(p["iteration"]) == set(ps.CHECKPOINTS)


def test_refusals():
    setup = PasseriSetup.make(4, 3, 1)
    with pytest.raises(MorbenchError, match="the data have 2 outputs and 1 inputs"):
        estimate(setup, np.zeros((50, 2)), np.zeros((50, 1)), [1])
    with pytest.raises(MorbenchError, match="needs 8 samples"):
        estimate(setup, np.zeros((5, 3)), np.zeros((5, 1)), [1])
    with pytest.raises(MorbenchError, match="output_noise_var has 2 entries"):
        PasseriSetup.make(4, 3, 1, R=[1.0, 2.0])
    t = np.arange(5) * 0.1
    with pytest.raises(MorbenchError, match="needs at least"):
        get_identifier("passeri").identify(t, np.ones(5), np.ones(5), 3)
