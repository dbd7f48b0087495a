"""LS/WLS/AWLS-MFT estimators (Algorithms 1-3) and input validation."""

from __future__ import annotations

import numpy as np
import pytest
from mftsim import simulate

from morbench.core.errors import MorbenchError
from morbench.core.mft.estimate import MFTResult, mft_estimate, mirror_unstable

METHODS = ("ls", "wls", "awls")


@pytest.fixture(scope="module")
def second_order():
    t = np.arange(257) / 25.6
    uf = lambda s: np.sin(s**2 / 5)  # noqa: E731 - thesis input, §2.4
    return t, uf(t), simulate([5.0], [1.0, 3.0, 8.0], t, uf)


@pytest.fixture(scope="module")
def fourth_order():
    t = np.linspace(0, 20, 2001)
    uf = lambda s: np.sin(0.3 * s**1.5) + 0.5 * np.cos(2.1 * s)  # noqa: E731
    num, den = [2.0, 1.0, 3.0], [1.0, 2.0, 6.0, 5.0, 4.0]
    return t, uf(t), simulate(num, den, t, uf), np.array(num), np.array(den)


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("exact", [False, True])
def test_noise_free_second_order(second_order, method, exact):
    t, u, y = second_order
    r = mft_estimate(
        t, u, y, 2, method=method, num_degree=0, wb=2 * np.pi * 0.4, exact_weights=exact
    )
    assert r.M == 4 and r.w0 == pytest.approx(2 * np.pi / 10)
    assert np.allclose(r.den, [1, 3, 8], rtol=1e-6) and np.allclose(r.num, [5], rtol=1e-6)
    assert r.converged and r.dof == 2 * 5 - 3


@pytest.mark.parametrize("method", METHODS)
def test_noise_free_fourth_order(fourth_order, method):
    t, u, y, num, den = fourth_order
    r = mft_estimate(t, u, y, 4, method=method, num_degree=2, M=20, stable=True)
    assert np.max(np.abs(r.den - den) / np.abs(den)) < 1e-6
    assert np.max(np.abs(r.num - num) / np.abs(num)) < 1e-6


def test_non_strictly_proper_and_higher_mod_order():
    t = np.linspace(0, 12, 1201)
    uf = lambda s: np.sin(0.5 * s**1.4) + 0.3 * np.sin(3.1 * s)  # noqa: E731
    num, den = [1.5, 2.0, 3.0], [1.0, 3.0, 8.0]
    y = simulate(num, den, t, uf)
    r = mft_estimate(t, uf(t), y, 2, method="awls", num_degree=2, mod_order=3, M=12)
    assert np.allclose(r.num, num, rtol=1e-6) and np.allclose(r.den, den, rtol=1e-6)
    assert r.mod_order == 3


def test_high_order_large_M_stays_conditioned():
    # order 10 with M = 200: exact recovery needs the column scaling
    rng = np.random.default_rng(0)
    poles = np.concatenate(
        [
            -0.3 * np.arange(1, 6) + 1j * np.arange(1, 6),
            -0.3 * np.arange(1, 6) - 1j * np.arange(1, 6),
        ]
    )
    den = np.real(np.poly(poles))
    num = np.real(np.poly(-np.arange(1, 5.0))) * 3.0
    t = np.linspace(0, 100, 20001)
    # band-limited multisine input (smooth), known in closed form
    w = 2 * np.pi / 100 * np.arange(1, 300)
    ph = rng.uniform(0, 2 * np.pi, w.size)
    uf = lambda s: np.sin(np.multiply.outer(np.atleast_1d(s), w) + ph).sum(-1) / 10  # noqa: E731
    ufun = lambda s: uf(s) if np.ndim(s) else float(uf(s)[0])  # noqa: E731
    y = simulate(num, den, t, ufun)
    r = mft_estimate(t, ufun(t), y, 10, method="ls", num_degree=4, M=200)
    assert np.max(np.abs(r.den - den) / np.abs(den)) < 1e-8
    assert np.max(np.abs(r.num - num) / np.abs(num)) < 1e-8
    # AWLS runs through the 'auto' whitening (banded Cholesky fails here: cond(W_e) ~ 1e36)
    r = mft_estimate(t, ufun(t), y, 10, method="awls", num_degree=4, M=200)
    assert np.max(np.abs(r.den - den) / np.abs(den)) < 1e-4


def test_stability_constraint_algorithm3():
    # the true system y' - 0.5 y = u is unstable, so the unconstrained estimate is too
    t = np.linspace(0, 6, 601)
    uf = lambda s: np.sin(2 * s) + 0.5 * np.cos(0.7 * s)  # noqa: E731
    y = simulate([1.0], [1.0, -0.5], t, uf)
    free = mft_estimate(t, uf(t), y, 1, method="awls", M=6)
    assert np.roots(free.den).real.max() > 0.4
    for method in METHODS:
        con = mft_estimate(t, uf(t), y, 1, method=method, M=6, stable=True)
        assert np.all(np.roots(con.den).real < 0), method
        assert con.den[1] == pytest.approx(0.5, rel=1e-6)  # pole mirrored +0.5 -> -0.5
        assert con.stability_constraint


def test_mirror_unstable():
    den = np.real(np.poly([0.2 + 2j, 0.2 - 2j, -1.0]))
    out = mirror_unstable(den)
    assert np.allclose(
        np.sort_complex(np.roots(out)), np.sort_complex([-0.2 + 2j, -0.2 - 2j, -1.0])
    )
    assert np.all(
        np.roots(mirror_unstable([1.0, 0.0, 4.0])).real < 0
    )  # roots on the imaginary axis


def test_noisy_awls_history_and_chi_square(second_order):
    t, u, y0 = second_order
    rng = np.random.default_rng(11)
    sig = 0.127 * np.linalg.norm(y0) / np.sqrt(t.size)
    costs, pvals = [], []
    for _ in range(60):
        y = y0 + sig * rng.standard_normal(t.size)
        r = mft_estimate(t, u, y, 2, num_degree=0, M=8, exact_weights=True, noise_var=sig**2)
        assert r.converged and r.iterations >= 1 and len(r.history) == r.iterations + 1
        th, J = r.history[-1]
        assert np.allclose(th, r.theta) and J == pytest.approx(r.cost)
        costs.append(r.cost)
        pvals.append(r.chi2_pvalue)
    dof = 2 * 9 - 3
    # Lemma 1: J ~ chi2(dof) approximately (mean dof, sd of the mean sqrt(2 dof / 60) ~ 0.7)
    assert abs(np.mean(costs) - dof) < 0.2 * dof
    assert 0.2 < np.mean(pvals) < 0.8


def test_result_to_tf(second_order):
    t, u, y = second_order
    r = mft_estimate(t, u, y, 2, num_degree=0, M=4)
    assert isinstance(r, MFTResult)
    G = r.to_tf()
    assert float(np.real(G.dcgain())) == pytest.approx(5 / 8, rel=1e-6)
    assert np.isnan(r.chi2_pvalue)
    with pytest.raises(AttributeError):
        r.method = "ls"  # frozen


def _bad_cases(t, u, y):
    yn = y.copy()
    yn[3] = np.nan
    tn = t.copy()
    tn[5] += 1e-3
    return [
        dict(y=yn),
        dict(u=u[:-1]),
        dict(t=tn),
        dict(t=t[::-1].copy()),
        dict(t=t[:3], u=u[:3], y=y[:3]),
        dict(order=0),
        dict(order=1.5),
        dict(num_degree=3),
        dict(num_degree=-1),
        dict(mod_order=1),
        dict(M=0),
        dict(M=200),  # beyond the Nyquist index
        dict(M=4, wb=2.0),
        dict(M=None),
        dict(method="pem"),
        dict(noise="colored"),
        dict(w0=1.2345),
        dict(variance_ratio=-1.0),
        dict(max_iter=0),
        dict(tol=0.0),
        dict(noise_var=-1.0),
        dict(u=np.zeros_like(u)),
        dict(y=np.ones((2, 3))),
        dict(y=["a"] * len(y)),
        dict(quadrature="simpson"),
    ]


def test_bad_inputs_raise_morbench_error(second_order):
    t, u, y = second_order
    for case in _bad_cases(t, u, y):
        kw = dict(t=t, u=u, y=y, order=2, num_degree=0, M=4)
        kw.update(case)
        if kw.get("M") is None and "wb" not in case:
            kw.pop("M")
        with pytest.raises(MorbenchError):
            mft_estimate(kw.pop("t"), kw.pop("u"), kw.pop("y"), kw.pop("order"), **kw)
