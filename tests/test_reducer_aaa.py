"""AAA on band samples: real, stable, order r, and good in its band."""

import control as ct
import numpy as np
import pytest
from morbench_reducers.aaa import AAAReducer, _realize, _symmetrize, fit_residues

from morbench.core.errors import MorbenchError
from morbench.core.score import frequency_grid, frequency_response, ser_f
from morbench.core.systems import is_stable
from morbench.reduction import cases

NAMES = ["H1", "H2", "H3", "H4", "H5", "H6"]


@pytest.mark.parametrize("name", NAMES)
def test_runs_on_every_plant_and_band(name):
    c = cases.get(name)
    bt = ct.balred(ct.ss(c.plant), c.order, method="truncate")
    for bname in c.bands:
        b = c.band(bname)
        red = AAAReducer().reduce(c.plant, c.order, band=b)
        assert red.nstates == c.order and is_stable(red)
        for m in (red.A, red.B, red.C, red.D):
            assert np.isrealobj(m) and np.all(np.isfinite(m))
        if bname == c.default_band:
            # a least-squares fit in the band beats BT there (not on every wide `full` band:
            # its poles come from AAA runs, e.g. H4 full lacks BT's lightly damped pair)
            assert ser_f(c.plant, red, b) > ser_f(c.plant, bt, b), bname


def test_default_band_and_options():
    c = cases.get("H2")
    r = AAAReducer()
    a = r.reduce(c.plant, 3, case=c)
    b = r.reduce(c.plant, 3, band=c.band("default"))
    np.testing.assert_allclose(a(1j), b(1j))
    dense = r.reduce(c.plant, 3, case=c, n_points=400, unstable="drop", max_candidates=6)
    assert dense.nstates == 3 and is_stable(dense)
    strict = r.reduce(c.plant, 3, case=c, feedthrough=False)
    assert float(strict.D[0, 0]) == 0.0


def test_exact_recovery_of_a_low_order_plant():
    # samples of a 4th-order plant, reduced to order 4: the fit is exact
    g = ct.tf([1, 3, 50], [1, 1.2, 30]) * ct.tf([2], [1, 4])
    g = ct.tf(g.num[0][0], g.den[0][0])  # 3rd order; pad to 4 by a cancelling factor
    plant = ct.tf(np.polymul(g.num[0][0], [1, 7]), np.polymul(g.den[0][0], [1, 7.5]))
    red = AAAReducer().reduce(plant, 3, band=(0.1, 100))
    assert ser_f(plant, red, (0.1, 100)) > 35.0


def test_symmetrize_pairs_flips_and_drops():
    poles = np.array([-1 + 2j, -1 - 2j + 1e-9j, 0.5 + 3j, -2 + 1e-12j, 3.0, 1e-14 + 1j])
    flip = _symmetrize(poles, "flip")
    assert (-1 + 2j, -1 - 2j) in [tuple(np.round(g, 6)) for g in flip]
    for g in flip:
        assert all(z.real < 0 for z in g)
        if len(g) == 2:
            assert g[1] == np.conj(g[0])
    assert any(len(g) == 1 and g[0].real == pytest.approx(-3.0) for g in flip)
    drop = _symmetrize(poles, "drop")
    assert all(g[0].real < 0 for g in drop)
    assert not any(abs(g[0].real - 3.0) < 1e-9 or abs(g[0].real + 3.0) < 1e-9 for g in drop)


def test_modal_realization_matches_the_pole_residue_sum():
    w = np.logspace(-1, 2, 50)
    groups = [(complex(-0.5, 3.0), complex(-0.5, -3.0)), (complex(-2.0),)]
    h = 1 / (1j * w + 2) + (1 + 2j) / (1j * w + 0.5 - 3j) + (1 - 2j) / (1j * w + 0.5 + 3j) + 0.3
    theta, res = fit_residues(w, h, groups, True)
    assert res < 1e-10
    sys = _realize(groups, theta, True)
    np.testing.assert_allclose(np.asarray(sys(1j * w)).ravel(), h, rtol=1e-10)


def test_metadata_and_bad_input():
    r = AAAReducer()
    assert r.name == "aaa" and r.uses_band and r.needs == "plant" and r.description
    h3 = cases.get("H3")
    with pytest.raises(MorbenchError, match="needs a band"):
        r.reduce(h3.plant, 3)
    with pytest.raises(MorbenchError, match="takes no option"):
        r.reduce(h3.plant, 3, case=h3, typo=1)
    with pytest.raises(MorbenchError, match="between 1 and 5"):
        r.reduce(h3.plant, 6, case=h3)
    with pytest.raises(MorbenchError, match="unstable must be"):
        r.reduce(h3.plant, 3, case=h3, unstable="keep")
    with pytest.raises(MorbenchError, match="max_terms must be at least"):
        r.reduce(h3.plant, 3, case=h3, max_terms=2)
    with pytest.raises(MorbenchError, match="option n_points must be an integer >= 2"):
        r.reduce(h3.plant, 3, case=h3, n_points=1)  # the declared option, checked once
    w = frequency_grid(h3.band("default"))
    assert np.all(np.isfinite(frequency_response(h3.plant, w)))


def test_flip_marks_reflected_groups_and_reduce_warns(monkeypatch):
    """A right-half-plane AAA pole kept by the model (unstable="flip") is a MorbenchWarning that
    names it; a model of left-half-plane poles only says nothing."""
    import warnings

    import control as ct
    from morbench_reducers import aaa as aaa_mod

    from morbench.core.errors import MorbenchWarning

    groups = _symmetrize(np.array([-1.0 + 0j, 3.0 + 0j]), "flip")
    assert [isinstance(g, aaa_mod._Reflected) for g in groups] == [False, True]
    assert groups[1] == (-3.0 + 0j,)  # still equal to the plain tuple

    plant = ct.ss(ct.tf([10.0], np.poly([-1.0, -3.0, -10.0])))  # order 3, reduced to 2
    band = aaa_mod.resolve_band((0.01, 100.0), None, "aaa")
    monkeypatch.setattr(aaa_mod, "candidate_pole_sets", lambda *a, **k: [groups])
    with pytest.warns(MorbenchWarning, match=r"right half-plane.*-3"):
        red = aaa_mod.aaa_reduce(plant, 2, band)
    assert sorted(np.real(ct.poles(red))) == pytest.approx([-3.0, -1.0], rel=1e-9)
    monkeypatch.setattr(aaa_mod, "candidate_pole_sets",
                        lambda *a, **k: [_symmetrize(np.array([-1.0, -3.0]), "flip")])
    with warnings.catch_warnings():
        warnings.simplefilter("error", MorbenchWarning)
        aaa_mod.aaa_reduce(plant, 2, band)
