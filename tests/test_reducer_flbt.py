"""Frequency-limited balanced truncation: limits, Gramian formula, band selection."""

import math

import control as ct
import numpy as np
import pytest
import scipy.linalg as sla
from morbench_reducers.flbt import (
    FrequencyLimitedBT,
    FrequencyLimitedBTMatchDC,
    balanced_realization,
    band_s_matrix,
    fl_gramians,
    flbt_reduce,
)

from morbench.core.errors import MorbenchError
from morbench.core.score import ser_f
from morbench.core.systems import is_stable
from morbench.reduction import cases

NAMES = ["H1", "H2", "H3", "H4", "H5", "H6"]


def _rel_hinf(g, h):
    """||g - h||_inf / ||g||_inf (both stable)."""
    return float(ct.linfnorm(ct.ss(g) - ct.ss(h))[0] / ct.linfnorm(ct.ss(g))[0])


@pytest.mark.parametrize("name", NAMES)
def test_full_band_is_ordinary_balanced_truncation(name):
    c = cases.get(name)
    s = ct.ss(c.plant)
    bt = ct.balred(s, c.order, method="truncate")
    br = ct.balred(s, c.order, method="matchdc")
    assert _rel_hinf(bt, flbt_reduce(c.plant, c.order, 0.0, math.inf)) < 1e-11
    assert _rel_hinf(br, flbt_reduce(c.plant, c.order, 0.0, math.inf, matchdc=True)) < 1e-11
    # finite edges far outside the dynamics: the O(w1 + 1/w2) difference only
    assert _rel_hinf(bt, flbt_reduce(c.plant, c.order, 1e-9, 1e9)) < 1e-6


@pytest.mark.parametrize("name", NAMES)
def test_band_gramians_match_gawronski_juang_and_quadrature(name):
    c = cases.get(name)
    bal, _ = balanced_realization(ct.ss(c.plant))
    a, b, cc = bal.A, bal.B, bal.C
    n = a.shape[0]
    w1, w2 = c.band("default").edges
    eye = np.eye(n)
    # S(w) as printed by Gawronski and Juang (principal logm of (A + jwI)(A - jwI)^-1)
    for w in (w1, w2):
        gj = (1j / (2 * math.pi)) * sla.logm(np.linalg.solve(a - 1j * w * eye, a + 1j * w * eye))
        np.testing.assert_allclose(band_s_matrix(a, w), gj.real, atol=1e-9)
        assert np.abs(gj.imag).max() < 1e-9
    p, q = fl_gramians(a, b, cc, w1, w2)
    # definition: (1/2pi) * 2 * Re int_{w1}^{w2} (jv - A)^-1 B B^T (jv - A)^-H dv, Gauss-Legendre
    # on a log scale (the band spans up to two decades)
    x, wt = np.polynomial.legendre.leggauss(400)
    u = 0.5 * (math.log(w2) - math.log(w1)) * (x + 1) + math.log(w1)
    nus, dnu = np.exp(u), np.exp(u) * 0.5 * (math.log(w2) - math.log(w1)) * wt
    pq = np.zeros((n, n))
    qq = np.zeros((n, n))
    for nu, dw in zip(nus, dnu, strict=True):
        r = np.linalg.solve(1j * nu * eye - a, b)
        lft = np.linalg.solve((1j * nu * eye - a).T, cc.T)
        pq += dw * (r @ r.conj().T).real / math.pi
        qq += dw * (lft @ lft.conj().T).real / math.pi
    np.testing.assert_allclose(p, pq, atol=1e-7 * np.abs(p).max())
    np.testing.assert_allclose(q, qq, atol=1e-7 * np.abs(q).max())
    # the same P solves A X + X A^T + S B B^T + B B^T S^T = 0 (S commutes with A)
    s = band_s_matrix(a, w2) - band_s_matrix(a, w1)
    np.testing.assert_allclose(s @ a, a @ s, atol=1e-9 * np.abs(a).max())
    x_b = s @ b @ b.T + b @ b.T @ s.T
    np.testing.assert_allclose(
        sla.solve_continuous_lyapunov(a, -x_b), p, atol=1e-8 * np.abs(p).max()
    )
    # PSD Gramian from an indefinite right-hand side
    assert np.linalg.eigvalsh(p).min() > -1e-10 * np.linalg.eigvalsh(p).max()
    lam = np.linalg.eigvalsh(x_b)
    assert lam.min() < 0 < lam.max()


def test_band_gramians_add_over_adjacent_bands():
    c = cases.get("H2")
    bal, _ = balanced_realization(ct.ss(c.plant))
    p13, _ = fl_gramians(bal.A, bal.B, bal.C, 1.0, 100.0)
    p12, _ = fl_gramians(bal.A, bal.B, bal.C, 1.0, 10.0)
    p23, _ = fl_gramians(bal.A, bal.B, bal.C, 10.0, 100.0)
    np.testing.assert_allclose(p12 + p23, p13, atol=1e-12 * np.abs(p13).max())


@pytest.mark.parametrize("name", NAMES)
def test_narrow_bands_beat_plain_bt(name):
    # Half-decade bands at both ends of the default band: FL-BT puts the states where the band
    # is, plain BT spends them on the whole axis.
    c = cases.get(name)
    w0, wb = c.band("default").edges
    bt = ct.balred(ct.ss(c.plant), c.order, method="truncate")
    for band in ((w0, 3 * w0), (wb / 3, wb)):
        fl = FrequencyLimitedBT().reduce(c.plant, c.order, band=band)
        assert fl.nstates == c.order
        assert ser_f(c.plant, fl, band) > ser_f(c.plant, bt, band) + 3.0, band


@pytest.mark.parametrize("name", NAMES)
def test_default_band_scores_and_stability(name):
    c = cases.get(name)
    b = c.band("default")
    fl = FrequencyLimitedBT().reduce(c.plant, c.order, case=c)  # default band from the case
    fl2 = FrequencyLimitedBT().reduce(c.plant, c.order, band=b)
    np.testing.assert_allclose(fl2.A, fl.A)
    assert is_stable(fl)  # the paper's method is stable on every default band of H1..H6
    bt = ct.balred(ct.ss(c.plant), c.order, method="truncate")
    if name != "H5":  # H5's two-decade band: FL-BT's linear-frequency weight favours its top
        assert ser_f(c.plant, fl, b) > ser_f(c.plant, bt, b)


@pytest.mark.parametrize("name", NAMES)
def test_modified_gramians_give_stable_models_in_every_band(name):
    c = cases.get(name)
    for bname in c.bands:
        b = c.band(bname)
        for cls in (FrequencyLimitedBT, FrequencyLimitedBTMatchDC):
            red = cls().reduce(c.plant, c.order, band=b, gramians="modified")
            assert red.nstates == c.order and is_stable(red), (cls.name, bname)


@pytest.mark.parametrize("name", NAMES)
def test_matchdc_matches_the_dc_gain(name):
    c = cases.get(name)
    for gram in ("gj", "modified"):
        red = FrequencyLimitedBTMatchDC().reduce(c.plant, c.order, case=c, gramians=gram)
        assert complex(red(0)).real == pytest.approx(float(c.plant.dcgain()), rel=1e-8)


def test_realization_does_not_matter():
    c = cases.get("H3")
    b = c.band("default")
    s = ct.ss(c.plant)
    t = np.random.default_rng(0).standard_normal((6, 6)) + 3 * np.eye(6)
    s2 = ct.ss(np.linalg.solve(t, s.A @ t), np.linalg.solve(t, s.B), s.C @ t, s.D)
    r1 = flbt_reduce(c.plant, 3, *b.edges)
    r2 = flbt_reduce(s2, 3, *b.edges)
    assert _rel_hinf(r1, r2) < 1e-8


def test_metadata_and_bad_input():
    r = FrequencyLimitedBT()
    assert r.name == "flbt" and r.uses_band and r.needs == "plant" and r.description
    assert FrequencyLimitedBTMatchDC.name == "flbt-matchdc" and FrequencyLimitedBTMatchDC.uses_band
    h3 = cases.get("H3")
    with pytest.raises(MorbenchError, match="needs a band"):
        r.reduce(h3.plant, 3)
    with pytest.raises(MorbenchError, match="between 1 and 5"):
        r.reduce(h3.plant, 6, case=h3)
    with pytest.raises(MorbenchError, match="takes no option"):
        r.reduce(h3.plant, 3, case=h3, typo=1)
    with pytest.raises(MorbenchError, match="gramians must be"):
        r.reduce(h3.plant, 3, case=h3, gramians="nope")
    with pytest.raises(MorbenchError, match="unstable"):
        r.reduce(ct.tf([1, 2], [1, 1, -2, 1]), 2, band=(0.1, 10))
    with pytest.raises(MorbenchError, match="band edges"):
        flbt_reduce(h3.plant, 3, 5.0, 1.0)
    with pytest.raises(MorbenchError, match="0 < w1 < w2"):
        r.reduce(h3.plant, 3, band="10:1")
