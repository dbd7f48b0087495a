import math
import textwrap

import numpy as np
import pytest

from morbench.core.errors import MorbenchError, UnknownNameError
from morbench.core.systems import poles
from morbench.reduction import cases

EXPECTED = {
    # name: (plant order, reduction order, response, published models with their equations)
    "H1": (
        6,
        3,
        "step",
        {"MFFM-low": "3.4", "BR": "3.5", "AWLS-low": "3.6", "MFFM-high": "3.7", "AWLS-high": "3.8"},
    ),
    "H2": (
        6,
        3,
        "step",
        {"MFFM-high": "3.10", "BR": "3.11", "AWLS-low": "3.12", "AWLS-high": "3.13"},
    ),
    "H3": (6, 3, "step", {"FFPade": "3.15", "BR": "3.16", "AWLS": "3.17"}),
    "H4": (6, 3, "step", {"FFPade": "3.19", "BR": "3.20", "AWLS": "3.21"}),
    "H5": (6, 4, "step", {"FFPade": "3.23", "BR": "3.24", "AWLS": "3.25"}),
    "H6": (12, 2, "impulse", {"SB": "3.27", "BR": "3.28", "AWLS": "3.29"}),
}

# Thesis settings (Fs Hz, wB/pi, N) and the printed resolving frequency w0/pi.
AWLS = {
    ("H1", "low"): (64, 10, 1024, 0.125),
    ("H1", "high"): (1024, 100, 256, 8),
    ("H2", "low"): (256, 2, 1024, 0.5),
    ("H2", "high"): (1024, 50, 1024, 2),
    ("H3", "default"): (256, 5, 8192, 0.0625),
    ("H4", "default"): (128, 2, 8192, 0.0312),
    ("H5", "default"): (32, 2, 4096, 0.0156),
    ("H6", "default"): (50, 2, 2048, 0.048),
}


def test_the_six_cases_are_there(all_cases):
    assert list(all_cases) == list(EXPECTED)
    for name, (n, r, resp, models) in EXPECTED.items():
        c = all_cases[name]
        assert c.plant_order == n
        assert c.order == r
        assert c.response == resp
        assert {m: p.eq for m, p in c.published.items()} == models
        for m in c.published.values():
            assert m.system.ninputs == 1  # every published model builds


@pytest.mark.parametrize("key", list(AWLS))
def test_awls_settings_and_default_band(key, all_cases):
    case, band = key
    fs, wb_pi, n, w0_pi_printed = AWLS[key]
    s = all_cases[case].awls[band]
    assert (s.fs, s.n_samples) == (fs, n)
    assert s.wb == pytest.approx(wb_pi * math.pi)
    assert s.w0 / math.pi == pytest.approx(w0_pi_printed, abs=1e-3)  # printed truncated
    assert s.M == math.floor(s.wb / s.w0 + 1e-9)
    assert all_cases[case].band(band).edges == pytest.approx((s.w0, s.wb))
    assert all_cases[case].band("default").name in ("low", "default")


def test_h6_thesis_setting_has_degree_two_numerator(all_cases):
    assert all_cases["H6"].awls["default"].num_degree == 2


def test_full_band_covers_all_poles_and_zeros_by_a_decade(all_cases):
    for c in all_cases.values():
        w1, w2 = c.bands["full"]
        freqs = np.abs(np.concatenate([poles(c.plant), c.plant.zeros()]))
        freqs = freqs[freqs > 0]
        assert w1 <= freqs.min() / 10 * (1 + 1e-9), c.name
        assert w2 >= freqs.max() * 10 * (1 - 1e-9), c.name


def test_dc_gains_h1_printed_vs_thesis_plant(all_cases):
    h1 = all_cases["H1"]
    assert float(h1.plants["printed"].dcgain()) == pytest.approx(0.01)
    assert float(h1.plant.dcgain()) == pytest.approx(0.1)
    for name in ("MFFM-low", "BR", "AWLS-low"):  # the low-frequency matches
        assert float(h1.published[name].system.dcgain()) == pytest.approx(0.1, rel=0.02), name
    assert cases.get("H1", plant="printed").plant is h1.plants["printed"]
    for name in ("H3", "H4", "H5"):
        assert float(all_cases[name].plant.dcgain()) == pytest.approx(1.0, rel=1e-4)
        for m in all_cases[name].published.values():
            assert float(m.system.dcgain()) == pytest.approx(1.0, rel=0.13), (name, m.name)


def test_h5_printed_br_digits_are_kept_beside_the_correction(all_cases):
    br = all_cases["H5"].published["BR"]
    assert float(br.printed_system.dcgain()) == pytest.approx(116.8597 / 16.8599)
    assert float(br.system.dcgain()) == pytest.approx(1.0)


def test_unknown_names():
    with pytest.raises(UnknownNameError, match="H1, H2"):
        cases.get("H9")
    with pytest.raises(UnknownNameError, match="thesis, printed"):
        cases.get("H1", plant="other")
    with pytest.raises(UnknownNameError, match="BR"):
        cases.get("H3").model("nope")
    assert cases.get("h3").name == "H3"


def test_adding_a_case_is_adding_a_file(tmp_path, monkeypatch):
    (tmp_path / "T1.toml").write_text(
        textwrap.dedent("""
        name = "T1"
        order = 1
        horizon = 5.0
        default_band = "full"
        [plants.p]
        num = [1]
        den = [1, 3, 2]
        [bands]
        full = [0.01, 100]
        [[published]]
        name = "guess"
        num = [0.5]
        den = [1, 1]
    """)
    )
    monkeypatch.setenv("MORBENCH_CASES", str(tmp_path))
    c = cases.get("T1")
    assert c.order == 1 and c.band().edges == (0.01, 100.0)
    assert "H1" in cases.names() and "T1" in cases.names()


def test_malformed_case_file_is_refused(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text("name = \n")
    with pytest.raises(MorbenchError, match="not valid TOML"):
        cases.load_case(p)
    p.write_text('name = "X"\norder = 1\nhorizon = 1.0\n[plants.a]\nnum=[1]\nden=[1,-1]\n')
    with pytest.raises(MorbenchError, match="unstable"):
        cases.load_case(p)
