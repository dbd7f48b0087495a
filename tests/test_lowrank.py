"""Low-rank Gramians of sparse plants (morbench/core/lowrank.py), flbt and the scores on sparse
plants, checked against the dense SLICOT / logm path on plants small enough to densify."""

import math

import numpy as np
import pytest
from morbench_cases.scale import heat_rod, mass_spring_chain
from morbench_reducers.flbt import flbt_reduce

import morbench
from morbench.core.balanced import hankel_singular_values
from morbench.core.errors import MorbenchError
from morbench.core.lowrank import lowrank_gramians, lowrank_hsv
from morbench.core.plants import FrequencyResponsePlant, SparsePlant
from morbench.core.score import frequency_response, hankel_bound, hinf_error, sampled_hinf_error


def _rod(n=200):
    return SparsePlant(*heat_rod(n))


def _chain(masses=60):
    e, a, b, c, d = mass_spring_chain(masses)
    return SparsePlant(a, b, c, d, e)


@pytest.mark.parametrize("make", [_rod, _chain], ids=["heat-rod", "mass-spring"])
def test_lowrank_hsv_match_dense_sb03od(make):
    plant = make()
    hs = lowrank_hsv(plant)
    hd = hankel_singular_values(plant.to_statespace())
    # the 12 largest, to 1e-9 of sigma_1 (measured: <= 6e-12 on both plants)
    np.testing.assert_allclose(hs[:12], hd[:12], rtol=0, atol=1e-9 * hd[0])
    # and each of the first 6 to 1e-8 relative (measured <= 2e-11)
    np.testing.assert_allclose(hs[:6], hd[:6], rtol=1e-8)


def test_band_gramian_is_the_gawronski_juang_one():
    """The quadrature factor of the band Gramian against S P + P S^T (the dense closed form)."""
    from morbench_reducers.flbt import fl_gramians

    plant = _rod(80)
    g = lowrank_gramians(plant, 0.01, 1.0)
    ss = plant.to_statespace()
    p, _ = fl_gramians(np.asarray(ss.A), np.asarray(ss.B), np.asarray(ss.C), 0.01, 1.0)
    np.testing.assert_allclose(g.zc @ g.zc.T, p, rtol=0, atol=1e-8 * np.abs(p).max())


@pytest.mark.parametrize("make,band,order", [(_rod, (0.01, 1.0), 6), (_chain, (0.3, 3.0), 8)],
                         ids=["heat-rod", "mass-spring"])
def test_sparse_flbt_equals_dense_flbt(make, band, order):
    plant = make()
    sparse = morbench.reduce(plant, order, "flbt", band=band, return_result=True)
    dense = flbt_reduce(plant.to_statespace(), order, *band)
    w = np.geomspace(band[0], band[1], 60)
    h0 = plant(1j * w)
    err_s = np.abs(frequency_response(sparse.model, w) - h0)
    err_d = np.abs(frequency_response(dense, w) - h0)
    # the same model: in-band responses agree to 1e-6 of the plant's peak, and the errors to
    # 1 % (both are tiny, so this compares rounding-level and truncated directions)
    assert np.max(np.abs(frequency_response(sparse.model, w) - frequency_response(dense, w))) \
        <= 1e-6 * np.abs(h0).max()
    assert np.linalg.norm(err_s) <= 1.01 * np.linalg.norm(err_d) + 1e-14 * np.linalg.norm(h0)
    assert sparse.info["quadrature_nodes"] > 0


def test_flbt_on_a_sparse_plant_never_densifies():
    plant = SparsePlant(*heat_rod(20_000), max_dense_mb=1.0)  # a dense copy would be 3.2 GB
    m = morbench.reduce(plant, 6, "flbt", band=(0.01, 1.0))
    assert m.nstates == 6
    with pytest.raises(MorbenchError, match="memory|MB"):
        morbench.reduce(plant, 6, "flbt-matchdc", band=(0.01, 1.0))
    with pytest.raises(MorbenchError, match="MB"):
        morbench.reduce(plant, 6, "flbt", band=(0.01, 1.0), gramians="modified")


def test_scores_on_a_sparse_plant_match_the_dense_scores():
    plant = _rod(150)
    model = morbench.reduce(plant, 4, "flbt", band=(0.01, 1.0))
    dense = plant.to_statespace()
    # H-inf: the refined sampled peak against SLICOT AB13DD (a lower bound, within 1e-6)
    exact = hinf_error(dense, model)
    sampled = hinf_error(plant, model)
    assert sampled <= exact * (1 + 1e-9)
    assert sampled == pytest.approx(exact, rel=1e-6)
    assert hankel_bound(plant, 4) == pytest.approx(hankel_bound(dense, 4), rel=1e-8)


def test_sampled_hinf_finds_a_sharp_resonance_between_grid_points():
    import control as ct

    plant = ct.tf([1.0], [1.0, 0.002, 1.0])  # peak 500 at w = 1, half-width 1e-3
    model = ct.tf([0.0], [1.0])
    w = np.geomspace(0.1, 10, 101)  # w = 1 is a node; shift the grid off it
    w = w * 1.0007
    assert sampled_hinf_error(plant, model, w) == pytest.approx(500.0, rel=1e-5)
    assert np.abs(frequency_response(plant, w)).max() < 450  # the grid alone misses it


def test_response_only_plant_has_no_hankel_bound():
    plant = FrequencyResponsePlant(lambda w: 1.0 / (1j * w + 1.0), nstates=5)
    with pytest.raises(MorbenchError, match="frequency-response"):
        hankel_bound(plant, 1)
    assert math.isinf(hinf_error(plant, __import__("control").tf([1.0], [1.0, -1.0])))


@pytest.mark.parametrize("make", [_rod, _chain], ids=["heat-rod", "mass-spring"])
def test_sparse_taylor_coefficients_and_ffpade_without_densifying(make):
    from morbench_reducers.ffpade import taylor_coefficients

    plant = make()
    dense = plant.to_statespace()
    a, b, c = (np.asarray(m) for m in (dense.A, dense.B, dense.C))
    ref, v = [], np.linalg.solve(a, b)  # dense: c_i = -C A^-(i+1) B (+ D at i = 0)
    for _ in range(4):
        ref.append(-(c @ v).item())
        v = np.linalg.solve(a, v)
    np.testing.assert_allclose(plant.taylor_coefficients(4), ref, rtol=1e-8)
    band = (0.01, 1.0) if make is _rod else (0.3, 3.0)
    big = SparsePlant(plant.A, plant.B, plant.C, plant.D, plant.E, max_dense_mb=0.0)
    model = morbench.reduce(big, 4, "ffpade", band=band)  # refused if it densified
    # FF-Pade's defining property: the model keeps the plant's first two time moments
    np.testing.assert_allclose(taylor_coefficients(model, 2), ref[:2], rtol=1e-6)
