"""AWLS/WLS/LS-MFT as reducers and as ``morbench.fit`` (Shen ch. 2-3)."""

import math

import control as ct
import numpy as np
import pytest

import morbench
from morbench.core.errors import MorbenchError
from morbench.core.mft.reduction import MFTSettings, fit_frequency_samples
from morbench.core.plugins import get_reducer
from morbench.core.score import ser_f
from morbench.core.signals import simulate
from morbench.core.systems import coefficients, is_stable
from morbench.reduction import cases

AWLS = get_reducer("awls")


def _published_awls(case, band):
    return next(m for m in case.published.values()
                if m.name.startswith("AWLS") and m.band in (None, band))


def test_plugins_registered():
    for name in ("awls", "wls", "ls"):
        r = get_reducer(name)
        assert r.name == name and r.needs == "plant" and r.uses_band


@pytest.mark.parametrize("band, fs, n, wb", [("low", 64, 1024, 10 * math.pi),
                                             ("high", 1024, 256, 100 * math.pi)])
def test_band_selects_the_thesis_settings(band, fs, n, wb):
    h1 = cases.get("H1")
    m = AWLS.reduce(h1.plant, 3, band=h1.band(band), case=h1)
    assert (m.info["fs"], m.info["n_samples"]) == (fs, n)
    assert m.info["wb"] == pytest.approx(wb)
    assert m.info["M"] == h1.awls[band].M
    assert m.info["origin"].startswith("thesis")


# Case-bands where the default run (Gaussian excitation, seed 0) meets the published AWLS model
# within 0.5 dB.  H3/H4/H5 fall short by 2.7/1.1/1.0 dB; see results/awls_chapter3.md for the
# spread over excitation realizations and docs/awls.md for the account.
MEETS = [("H1", "low"), ("H1", "high"), ("H2", "low"), ("H2", "high"), ("H6", "default")]
SHORT = {("H3", "default"): 3.0, ("H4", "default"): 1.5, ("H5", "default"): 1.5}


@pytest.mark.parametrize("name, band", MEETS + list(SHORT))
def test_live_awls_against_the_published_model(name, band):
    case = cases.get(name)
    b = case.band(band)
    model = AWLS.reduce(case.plant, case.order, band=b, case=case)
    assert is_stable(model)
    live = ser_f(case.plant, model, b)
    published = ser_f(case.plant, _published_awls(case, band).system, b)
    assert live >= published - SHORT.get((name, band), 0.5)


def test_same_seed_same_model_other_seed_other_model():
    h4 = cases.get("H4")
    a = coefficients(AWLS.reduce(h4.plant, 3, band=h4.band(), case=h4))
    b = coefficients(AWLS.reduce(h4.plant, 3, band=h4.band(), case=h4))
    c = coefficients(AWLS.reduce(h4.plant, 3, band=h4.band(), case=h4, seed=1))
    np.testing.assert_array_equal(a[1], b[1])
    assert not np.allclose(a[1], c[1])


@pytest.mark.parametrize("name, band", MEETS + list(SHORT))
def test_bode_data_path_reproduces_the_io_path(name, band):
    # Shen §3.4: results from Bode diagrams were "almost identical".  Same multisine, simulated
    # (I/O path) or built from H(j k w0) alone (Bode path): SER_f within 0.5 dB.
    case = cases.get(name)
    b = case.band(band)
    io = AWLS.reduce(case.plant, case.order, band=b, case=case, excitation="multisine")
    bode = AWLS.reduce(case.plant, case.order, band=b, case=case, excitation="multisine",
                       source="freq")
    assert ser_f(case.plant, bode, b) == pytest.approx(ser_f(case.plant, io, b), abs=0.5)


def test_user_frequency_samples_match_the_exact_bode_path():
    h5 = cases.get("H5")
    a = h5.awls["default"]
    s = MFTSettings(a.fs, a.n_samples, a.wb)
    w = np.logspace(-2, 1, 400)
    h = np.asarray(h5.plant(1j * w)).reshape(-1)
    model, res = fit_frequency_samples(w, h, 4, s)
    exact = AWLS.reduce(h5.plant, 4, band=h5.band(), case=h5, excitation="multisine",
                        source="freq")
    band = h5.band()
    assert ser_f(h5.plant, model, band) == pytest.approx(ser_f(h5.plant, exact, band), abs=0.3)
    assert res.M == s.M
    with pytest.raises(MorbenchError, match="samples cover"):
        fit_frequency_samples(w[w > 0.1], h[w > 0.1], 4, s)
    with pytest.raises(MorbenchError, match="increasing"):
        fit_frequency_samples(w[::-1], h[::-1], 4, s)


def test_explicit_settings_and_derived_band_settings():
    h3 = cases.get("H3")
    m = AWLS.reduce(h3.plant, 3, band=h3.band(), case=h3, n_samples=4096)
    assert m.info["n_samples"] == 4096 and m.info["origin"].endswith("with options")
    m = AWLS.reduce(h3.plant, 3, band=morbench.parse_band("0.5:20"))
    assert m.info["origin"] == "derived from band"
    assert m.info["w0"] == pytest.approx(0.5) and m.info["wb"] == 20


@pytest.mark.parametrize("kwargs, fragment", [
    ({"typo": 1}, "takes no option"),
    ({"excitation": "chirp"}, "excitation must be"),
    ({"source": "csv"}, "source must be"),
])
def test_bad_options(kwargs, fragment):
    h3 = cases.get("H3")
    with pytest.raises(MorbenchError, match=fragment):
        AWLS.reduce(h3.plant, 3, band=h3.band(), case=h3, **kwargs)


def test_order_out_of_range_and_no_band():
    h3 = cases.get("H3")
    with pytest.raises(MorbenchError, match="between 1 and 5"):
        AWLS.reduce(h3.plant, 6, band=h3.band(), case=h3)
    with pytest.raises(MorbenchError, match="pass a band"):
        AWLS.reduce(h3.plant, 3)


def test_fit_recovers_a_noise_free_system():
    g = ct.tf([5], [1, 3, 8])
    t = np.linspace(0, 10, 1025)
    u = np.sin(t**2 / 5)
    y = simulate(g, t, u)
    for method in ("ls", "wls", "awls"):
        m = morbench.fit(t, u, y, 2, method, num_degree=0, fb=0.8)
        num, den = coefficients(m)
        np.testing.assert_allclose(den, [1, 3, 8], rtol=2e-3)
        np.testing.assert_allclose(num, [5], rtol=2e-3)
        assert m.info.M == 8 and m.info.method == method


def test_fit_bad_requests():
    t = np.linspace(0, 10, 101)
    u = np.sin(t)
    with pytest.raises(MorbenchError, match="at most one"):
        morbench.fit(t, u, u, 2, fb=0.4, M=4)
    with pytest.raises(MorbenchError, match="NaN"):
        morbench.fit(t, u, np.full_like(u, np.nan), 2)
    with pytest.raises(MorbenchError):
        morbench.fit(t, u, u[:-1], 2)
    with pytest.raises(MorbenchError, match="fb must be a number > 0"):
        morbench.fit(t, u, u, 2, fb=-1)
