"""Noise and nonlinear distortion told apart in ``compare``.

Data are made without morbench's simulator (:mod:`morbench.diagnosis.distortion_cases`): the
Duffing oscillator with ``scipy.integrate.solve_ivp`` (input linear between samples), linear
systems with ``scipy.signal.lsim`` (FOH) and a periodic multisine with ``scipy.signal.dlsim`` in
steady state.  Noise is white Gaussian of a known power, so the true noise ceiling is known.
"""

import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy import signal

from morbench.core.errors import MorbenchError
from morbench.diagnosis import compare, fit, from_arrays, load_model
from morbench.diagnosis.distortion import check_periods, detect_period, realizations_levels
from morbench.diagnosis.distortion_cases import (
    DT,
    LINEAR,
    PLANT3,
    duffing_data,
    linear_data,
    periodic_data,
)

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from clirun import refused, run  # noqa: E402


@pytest.fixture(scope="module")
def duffing():
    u, y = duffing_data(0.3)
    data = from_arrays(u, y, dt=DT, intersample="foh")
    return data, compare(data, LINEAR).summary


def test_duffing_noise_ceiling_is_the_true_snr(duffing):
    _, s = duffing
    assert s["noise_ceiling_method"] == "nonlinear"
    assert abs(s["noise_ceiling_db"] - 40.0) < 3.0, s["noise_ceiling_db"]
    # the distortion is well above the noise, and the verdict says so
    assert s["limited_by"] == "nonlinear distortion"
    assert s["distortion_over_noise_db"] > 10.0
    assert s["levels_verdict"].startswith("Nonlinear distortion, not noise, limits")
    assert s["bla_ceiling_db"] < s["noise_ceiling_db"] - 10.0


def test_duffing_best_linear_ceiling_is_what_a_linear_fit_reaches(duffing):
    data, s = duffing
    # an independent linear fit: output-error, 2nd and 4th order, under the data's hold
    sers = []
    for den in ([1.0, 1.2, 4.0], [1.0, 3.0, 7.0, 6.0, 4.0]):
        base = load_model({"num": [0.0] * (len(den) - 2) + [4.0], "den": den})
        r = fit(data.u[:, 0], data.y[:, 0], DT, base, hold="foh")
        sers.append(10 * math.log10(np.sum((data.y - data.y.mean()) ** 2) / r.rss))
    best_fit = max(sers)
    # the BLA ceiling is what linear models reach: within 1 dB of the better fit either way
    # (the FIR floor is scaled by N/(N - taps) = 3000/2625 for its 375 taps, 0.58 dB; the
    # fits' in-sample RSS is not)
    assert abs(best_fit - s["bla_ceiling_db"]) < 1.0, (sers, s["bla_ceiling_db"])


def test_duffing_bands_carry_the_three_levels(duffing):
    _, s = duffing
    rows = [b for b in s["bands"] if b["bla_ceiling_db"] is not None]
    assert rows
    for b in rows:
        assert b["noise_ceiling_db"] >= b["bla_ceiling_db"] - 1e-9
        assert b["limited_by"] in ("noise", "nonlinear distortion")
    assert any(b["limited_by"] == "nonlinear distortion" for b in rows)


@pytest.mark.parametrize("seed", [3, 4])
def test_linear_system_reports_no_distortion(seed):
    """A 3rd-order linear plant simulated by lsim (FOH), 30 dB SNR: no distortion within 1 dB."""
    u, y = linear_data(seed=seed)
    num, den = PLANT3
    s = compare(from_arrays(u, y, dt=DT, intersample="foh"), {"num": num, "den": den}).summary
    assert s["distortion_over_noise_db"] < 1.0
    assert s["limited_by"] == "noise"
    assert abs(s["noise_ceiling_db"] - 30.0) < 1.5
    assert s["levels_verdict"].startswith(("Noise limits the model",
                                           "No nonlinear distortion found"))
    for b in s["bands"]:
        if b["distortion_over_noise_db"] is not None:
            assert b["distortion_over_noise_db"] < 1.0, b


def test_periodic_noise_from_period_to_period_variance():
    u, y, snr = periodic_data()
    assert detect_period(u) == 512
    data = from_arrays(u, y, dt=DT, intersample="zoh")
    for periods in (None, 6):
        s = compare(data, LINEAR, periods=periods).summary
        assert s["noise_ceiling_method"] == "periodic"
        assert s["period"] == 512 and s["periods_used"] == 5  # first dropped as transient
        assert abs(s["noise_ceiling_db"] - snr) < 0.5, (s["noise_ceiling_db"], snr)
        assert "period-to-period variance" in s["noise_ceiling_description"]
        assert s["distortion_over_noise_db"] < 1.0


def test_periodic_nonlinear_distortion_is_told_from_noise():
    u, y, snr = periodic_data(nonlinear=0.1)
    s = compare(from_arrays(u, y, dt=DT, intersample="zoh"), LINEAR).summary
    assert s["noise_ceiling_method"] == "periodic"
    assert abs(s["noise_ceiling_db"] - snr) < 1.0
    assert s["limited_by"] == "nonlinear distortion"
    assert s["bla_ceiling_db"] < snr - 6.0


# --- refusals: one line, exit 2 ---------------------------------------------------------------
def test_periods_claim_the_input_does_not_bear_out():
    u, y = duffing_data(0.0, n=1200, seed=2)
    with pytest.raises(MorbenchError, match="not 4-periodic"):
        check_periods(u, 4)
    with pytest.raises(MorbenchError, match="not a multiple of 7"):
        check_periods(u, 7)
    with pytest.raises(MorbenchError, match="at least 2"):
        check_periods(u, 1)


def _csv(tmp_path, u, y, name="d.csv"):
    p = tmp_path / name
    p.write_text("t,u,y\n" + "\n".join(f"{i * DT:.6f},{a:.10g},{b:.10g}"
                                        for i, (a, b) in enumerate(zip(u, y, strict=True))))
    return str(p)


@pytest.mark.parametrize(("n", "args", "fragment"), [
    (1200, ["--periods", "4"], "not 4-periodic"),  # a claim the data do not bear out
    (1200, ["--periods", "x"], "whole number"),
    (1200, ["--noise-method", "magic"], "--noise-method"),
    (300, ["--noise-method", "nonlinear"], "data too short"),  # too short for the method
    (300, ["--periods", "60"], "too short"),
])
def test_cli_refusals(tmp_path, capsys, n, args, fragment):
    u, y = duffing_data(0.0, n=n, seed=2)
    refused(capsys, "compare", _csv(tmp_path, u, y), "--model", json.dumps(LINEAR), *args,
            fragment=fragment)


def _compare_json(tmp_path, capsys, k3, n, seed):
    u, y = duffing_data(k3, n=n, seed=seed)
    code, out, err = run(capsys, "compare", _csv(tmp_path, u, y), "--model", json.dumps(LINEAR),
                         "--json")
    assert code == 0, err
    return json.loads(out)


def test_cli_short_data_fall_back_to_the_linear_floor(tmp_path, capsys):
    # not asked for: the auto method falls back to the best-linear floor and says so
    s = _compare_json(tmp_path, capsys, 0.0, 300, 2)
    assert s["noise_ceiling_method"] == "linear"
    assert s["noise_ceiling_db"] == s["bla_ceiling_db"]


def test_cli_json_and_text_carry_the_three_levels(tmp_path, capsys):
    s = _compare_json(tmp_path, capsys, 0.3, 1500, 5)
    p = str(tmp_path / "d.csv")
    for k in ("noise_ceiling_db", "bla_ceiling_db", "nonlinear_distortion_db",
              "noise_ceiling_method", "limited_by", "levels_verdict"):
        assert s[k] is not None, k
    assert s["noise_ceiling_method"] == "nonlinear"
    assert all("bla_ceiling_db" in b and "nonlinear_distortion_db" in b for b in s["bands"])
    code, out, err = run(capsys, "compare", p, "--model", json.dumps(LINEAR))
    assert code == 0, err
    assert "best-linear ceiling" in out and "(nonlinear)" in out
    assert "Nonlinear distortion, not noise" in out
    assert "(distortion-limited)" in out  # per band, beside its best-linear and noise ceilings


# --- several realizations of one multisine: Pintelon and Schoukens' robust BLA ---------------
def _realizations(c, m=6, periods=4):
    return [periodic_data(nonlinear=c, periods=periods, seed=400 + i)[:2] for i in range(m)]


def test_realizations_linear_noise_and_bla_against_the_true_response():
    r = realizations_levels(_realizations(0.0), 4)
    assert r["method"] == "realizations" and r["periods_used"] == 3
    assert abs(r["noise_ceiling_db"] - 40.0) < 0.5
    assert r["distortion_over_noise_db"] < 1.0 and r["limited_by"] == "noise"
    # the BLA of a linear plant is its frequency response: the reported spread covers it
    A, B, C, D, _ = signal.cont2discrete(signal.tf2ss(LINEAR["num"], LINEAR["den"]), DT,
                                         method="zoh")
    zs = np.exp(2j * np.pi * r["lines"] / r["period"])
    g0 = np.array([(C @ np.linalg.solve(z * np.eye(A.shape[0]) - A, B) + D)[0, 0] for z in zs])
    z = np.abs(r["g_bla"] - g0) / r["g_bla_std"]
    assert np.mean(z < 3.0) > 0.95, np.sort(z)[-5:]
    assert np.all(r["g_bla_std"] < 3 * r["g_bla_noise_std"])


def test_realizations_distortion_from_the_spread():
    r = realizations_levels(_realizations(0.1), 4)
    assert abs(r["noise_ceiling_db"] - 40.0) < 0.5
    assert r["limited_by"] == "nonlinear distortion"
    assert r["distortion_over_noise_db"] > 10.0
    # the distortion shows as a realization spread well above the noise alone
    assert np.median(r["g_bla_std"] / r["g_bla_noise_std"]) > 3.0


def test_realizations_refusals():
    recs = _realizations(0.0, m=2)
    with pytest.raises(MorbenchError, match="at least 2 records"):
        realizations_levels(recs[:1], 4)
    u, y = duffing_data(0.0, n=1024, seed=2)
    with pytest.raises(MorbenchError, match="not 4-periodic"):
        realizations_levels([recs[0], (u, y)], 4)


def _csvs(tmp_path, recs):
    paths = []
    for i, (u, y) in enumerate(recs):
        p = tmp_path / f"realization{i}.csv"
        t = DT * np.arange(u.size)
        np.savetxt(p, np.column_stack([t, u, y]), delimiter=",", header="t,u,y", comments="")
        paths.append(str(p))
    return paths


@pytest.mark.parametrize("cubic, limited", [(0.0, "noise"), (0.1, "nonlinear distortion")])
def test_compare_cli_several_realizations_gives_the_robust_bla_levels(
        tmp_path, capsys, cubic, limited):
    """`compare A.csv B.csv ... --periods P`: levels from the realization spread (dlsim data,
    40 dB SNR); noise ceiling within 0.5 dB of the truth, the verdict names the limit."""
    paths = _csvs(tmp_path, _realizations(cubic, m=4))
    code, text, err = run(capsys, "compare", *paths, "--model", json.dumps(LINEAR),
                          "--periods", "4", "--json")
    assert code == 0, err
    out = json.loads(text)
    assert out["noise_ceiling_method"] == "realizations"
    assert out["realizations"]["records"] == 4
    assert abs(out["noise_ceiling_db"] - 40.0) < 0.5
    assert out["limited_by"] == limited
    assert ("Nonlinear distortion, not noise" in out["levels_verdict"]) == (cubic > 0)


def test_compare_cli_several_realizations_refusals(tmp_path, capsys):
    paths = _csvs(tmp_path, _realizations(0.0, m=2))
    refused(capsys, "compare", *paths, "--model", json.dumps(LINEAR),
            fragment="give --periods")
    refused(capsys, "compare", paths[0], paths[0], "--model", json.dumps(LINEAR),
            "--periods", "4", fragment="named twice")
