"""The SLICOT model-reduction collection as matrix cases, checked against the files' own data.

The reference numbers (``hsv``, ``w``, ``mag``) were computed by the collection's authors, not
by morbench; the tolerances and the reasons for them are in docs/slicot.md.  Tests that read
the files skip when ``../shared/data/mor`` (or ``$MORBENCH_SHARED_DATA/mor``) is absent.
"""

from __future__ import annotations

import json

import control as ct
import numpy as np
import pytest
import scipy.io as sio
import scipy.sparse as sp
from clirun import refused, run

import morbench
from morbench.core.balanced import gramian_factors, project, square_root_projection
from morbench.core.errors import MorbenchError
from morbench.core.mimo_score import (
    h2_error,
    hankel_bounds,
    hankel_singular_values_mimo,
    hinf_error_mimo,
    hinf_peak,
    mimo_response,
    ser_f_channels,
    ser_f_mimo,
)
from morbench.core.plugins import get_reducer
from morbench.core.score import ser_f
from morbench.reduction.matrixcase import (
    all_matrix_cases,
    data_folder,
    get_matrix_case,
    load_matrix_case,
)
from morbench.reduction.mimo_rows import mimo_rows

NAMES = ["building", "pde", "cdplayer", "heat", "iss", "beam", "mna1", "mna5"]
#: the cases with A, B, C and the collection's references (the MNA circuits have neither C nor hsv)
STANDARD = ["building", "pde", "cdplayer", "heat", "iss", "beam"]


def _case(name: str):
    c = get_matrix_case(name)
    if not c.available:
        pytest.skip(f"the SLICOT files are not in {data_folder()} (set MORBENCH_SHARED_DATA)")
    return c


# --- the case format -------------------------------------------------------------------------
def test_the_collection_is_listed_in_order():
    assert list(all_matrix_cases()) == NAMES
    for c in all_matrix_cases().values():
        assert c.default_band in c.bands and c.orders


def test_a_missing_file_is_one_error_naming_the_path_and_the_variable(monkeypatch, tmp_path):
    monkeypatch.setenv("MORBENCH_SHARED_DATA", str(tmp_path))
    c = get_matrix_case("iss")
    assert not c.available
    with pytest.raises(MorbenchError, match="MORBENCH_SHARED_DATA") as e:
        c.load()
    assert str(tmp_path / "mor" / "iss.mat") in str(e.value)


def test_cases_lists_the_collection_and_marks_absent_files(capsys, monkeypatch, tmp_path):
    monkeypatch.setenv("MORBENCH_SHARED_DATA", str(tmp_path))
    code, out, _ = run(capsys, "cases")
    assert code == 0 and "SLICOT collection" in out
    assert all(f"{n}  " in out for n in NAMES) and out.count("[file absent]") == len(NAMES)
    code, out, _ = run(capsys, "cases", "--json")
    rows = {r["name"]: r for r in json.loads(out) if r.get("kind") == "matrix"}
    assert list(rows) == NAMES and not any(r["available"] for r in rows.values())
    assert rows["iss"]["inputs"] == 3 and rows["mna1"]["descriptor"] is True


def test_matrix_market_files_load_like_a_mat_file(monkeypatch, tmp_path):
    rng = np.random.default_rng(24)
    a = sp.random(6, 6, density=0.5, random_state=rng, format="csr") - 4 * sp.identity(6)
    b, c = rng.standard_normal((6, 2)), rng.standard_normal((1, 6))
    (tmp_path / "mor").mkdir()
    for k, m in {"A": a, "B": b, "C": c}.items():
        sio.mmwrite(str(tmp_path / "mor" / f"toy_{k}.mtx"), m)
    toml = tmp_path / "toy.toml"
    toml.write_text('name = "toy"\nstates = 6\ninputs = 2\noutputs = 1\norders = [2]\n'
                    '[files]\nA = "toy_A.mtx"\nB = "toy_B.mtx"\nC = "toy_C.mtx"\n'
                    '[bands]\nfull = [0.1, 10.0]\n', encoding="utf-8")
    monkeypatch.setenv("MORBENCH_SHARED_DATA", str(tmp_path))
    plant = load_matrix_case(toml).load()
    h = plant.frequency_response(np.array([0.5]))[0]
    ref = c @ np.linalg.solve(0.5j * np.eye(6) - a.toarray(), b)
    assert h.shape == (1, 2) and np.allclose(h, ref, rtol=1e-12, atol=0)
    monkeypatch.setattr("morbench.reduction.matrixcase.DENSE_STATES", 0)  # the sparse-LU path
    assert np.allclose(plant.frequency_response(np.array([0.5]))[0], ref, rtol=1e-12, atol=0)


def test_a_descriptor_plant_has_a_response_but_no_dense_form():
    plant = _case("mna1").load()
    assert plant.E is not None and plant.noutputs == plant.ninputs == 9
    h = plant.frequency_response(np.array([1e5]))[0]
    assert np.all(np.isfinite(h)) and np.allclose(h, h.T, rtol=1e-8, atol=0)  # y = B^T x
    with pytest.raises(MorbenchError, match="descriptor system"):
        plant.dense()


def test_a_case_file_that_contradicts_its_matrix_file_is_refused(monkeypatch, tmp_path):
    (tmp_path / "mor").mkdir()
    sio.savemat(str(tmp_path / "mor" / "two.mat"), {"A": -np.eye(2), "B": np.ones((2, 1)),
                                                    "C": np.ones((1, 2))})
    toml = tmp_path / "two.toml"
    toml.write_text('name = "two"\nfile = "two.mat"\nstates = 3\ninputs = 1\noutputs = 1\n'
                    'orders = [1]\n[bands]\nfull = [0.1, 10.0]\n', encoding="utf-8")
    monkeypatch.setenv("MORBENCH_SHARED_DATA", str(tmp_path))
    with pytest.raises(MorbenchError, match="the file has 2 states"):
        load_matrix_case(toml).load()
    toml.write_text(toml.read_text().replace("orders = [1]", "orders = [5]"))
    with pytest.raises(MorbenchError, match="orders must be in 1..2"):
        load_matrix_case(toml)


def test_the_cli_still_refuses_cleanly(capsys, monkeypatch, tmp_path):
    monkeypatch.setenv("MORBENCH_CASES", str(tmp_path / "nowhere"))
    refused(capsys, "cases", fragment="MORBENCH_CASES entry")


# --- the collection's own reference data -----------------------------------------------------
#: Hankel singular values: 1e-8 relative above 1e-9 sigma_1; below (down to 1e-12 sigma_1) the
#: file's digits are at the double-precision floor (docs/slicot.md: morbench's own values move
#: by as much under a change of coordinates), so there 1e-15 sigma_1 absolute.
HSV_RTOL, HSV_SPLIT, HSV_FLOOR = 1e-8, 1e-9, 1e-15


@pytest.mark.parametrize("name", STANDARD)
def test_hankel_singular_values_equal_the_files(name):
    plant = _case(name).load()
    ref = plant.references["hsv"].ravel()
    got = hankel_singular_values_mimo(plant)
    keep = ref > 1e-12 * ref[0]
    top = ref > HSV_SPLIT * ref[0]
    rel = np.abs(got[top] - ref[top]) / ref[top]
    assert rel.max() <= HSV_RTOL, (name, rel.max())
    tail = keep & ~top
    assert np.all(np.abs(got[tail] - ref[tail]) <= HSV_FLOOR * ref[0]), name


@pytest.mark.parametrize("name", STANDARD)
def test_the_frequency_response_equals_the_files_magnitude(name):
    """``w`` in rad/s, ``mag`` = |H_ij(jw)| column-major over the transfer matrix; 1e-6
    relative where the magnitude is above 1e-10 of its peak (heat's curve falls to 2e-20: the
    file's values there are rounding noise), 1e-10 of the peak absolute below."""
    plant = _case(name).load()
    w, mag = plant.references["w"].ravel(), plant.references["mag"]
    h = np.abs(plant.frequency_response(w))  # (nw, p, m)
    got = h.transpose(0, 2, 1).reshape(len(w), -1)  # column-major: k = i + p j
    assert got.shape == mag.shape
    big = mag > 1e-10 * mag.max()
    assert np.max(np.abs(got[big] - mag[big]) / mag[big]) <= 1e-6
    assert np.all(np.abs(got[~big] - mag[~big]) <= 1e-10 * mag.max())


def test_the_magnitude_columns_are_column_major():
    """cdplayer's off-diagonal channels differ by orders of magnitude, so the layout shows."""
    plant = _case("cdplayer").load()
    w, mag = plant.references["w"].ravel(), plant.references["mag"]
    h = np.abs(plant.frequency_response(w))
    assert np.allclose(mag[:, 1], h[:, 1, 0], rtol=1e-6, atol=0)  # column-major: (2, 1)
    assert not np.allclose(mag[:, 1], h[:, 0, 1], rtol=1e-2, atol=0)


# --- balanced truncation against the Hankel bounds, exact H-inf against a grid ---------------
def _bt(a, b, c, d, order):
    lc, lo = gramian_factors(a, b, c)
    t, w, _ = square_root_projection(lc, lo, order, "Gramians")
    return ct.ss(*project(a, b, c, d, t, w, residualize=False))


@pytest.mark.parametrize("name", STANDARD)
def test_bt_error_lies_between_the_hankel_bounds_and_matches_a_grid(name):
    case = _case(name)
    plant = case.load()
    g = plant.statespace()
    hsv = hankel_singular_values_mimo(g)
    for r in case.orders:
        red = _bt(*plant.dense(), r)
        err, wpeak = hinf_peak(g - red)
        lower, upper = hankel_bounds(hsv, r)
        assert lower * (1 - 1e-9) <= err <= upper * (1 + 1e-9), (name, r, err, lower, upper)
        # a dense grid around the peak (and w = 0) reaches the exact value within 1 %, and no
        # grid point of the whole band exceeds it by more than 1e-5 relative (pde at r = 6: the
        # error is 3.6e-8 of the plant's norm, and its evaluation's rounding is 2e-6 of it)
        lo = max(wpeak / 3, 1e-6)
        w = np.r_[0.0, np.geomspace(lo, max(3 * wpeak, 10 * lo), 300),
                  wpeak * np.linspace(0.97, 1.03, 301)]
        wide = np.geomspace(*case.bands["full"], 150)
        e = g - red
        smax = [np.linalg.svd(h, compute_uv=False)[0] for h in mimo_response(e, np.r_[w, wide])]
        assert max(smax[: len(w)]) >= 0.99 * err, (name, r, max(smax), err)
        assert max(smax) <= err * (1 + 1e-5), (name, r, max(smax), err)


# --- each MIMO score against python-control on a random stable 2 x 3 system -------------------
@pytest.fixture
def random_pair():
    np.random.seed(2024)  # noqa: NPY002 - control.rss draws from the global RNG
    g = ct.rss(8, 2, 3)
    gr = ct.balred(g, 3, method="truncate")
    return g, gr


def test_hinf_error_against_python_control(random_pair):
    g, gr = random_pair
    err = hinf_error_mimo(g, gr)
    assert err == pytest.approx(ct.norm(g - gr, "inf"), rel=1e-9)
    w = np.geomspace(1e-3, 1e3, 4001)
    h = np.moveaxis(np.asarray((g - gr)(1j * w)), -1, 0)
    grid = max(np.linalg.svd(x, compute_uv=False)[0] for x in h)
    assert grid <= err * (1 + 1e-9) and grid >= 0.99 * err
    unstable = ct.ss(np.array([[1.0]]), np.ones((1, 3)), np.ones((2, 1)), np.zeros((2, 3)))
    assert hinf_error_mimo(g, unstable) == np.inf


def test_h2_error_against_python_control(random_pair):
    g, gr = random_pair
    gr0 = ct.ss(gr.A, gr.B, gr.C, g.D)  # same feedthrough: the error is in H2
    assert h2_error(g, gr0) == pytest.approx(ct.norm(g - gr0, 2), rel=1e-9)
    if np.any(g.D != gr.D):
        assert h2_error(g, gr) == np.inf


def test_band_ser_against_python_control(random_pair):
    g, gr = random_pair
    band = (0.1, 100.0)
    w = np.logspace(-1, 2, 100)
    h0 = ct.frequency_response(g, w).complex  # (p, m, nw), python-control's own evaluation
    hr = ct.frequency_response(gr, w).complex
    expect = 20 * np.log10(np.linalg.norm(h0) / np.linalg.norm(h0 - hr))
    assert ser_f_mimo(g, gr, band) == pytest.approx(expect, abs=1e-9)
    per = ser_f_channels(g, gr, band)
    assert per.shape == (2, 3)
    for i in range(2):
        for j in range(3):
            siso = ser_f(ct.ss(g.A, g.B[:, [j]], g.C[[i]], g.D[i, j]),
                         ct.ss(gr.A, gr.B[:, [j]], gr.C[[i]], gr.D[i, j]), band)
            assert per[i, j] == pytest.approx(siso, abs=1e-9)
            e = 20 * np.log10(np.linalg.norm(h0[i, j]) / np.linalg.norm(h0[i, j] - hr[i, j]))
            assert per[i, j] == pytest.approx(e, abs=1e-9)


def test_hankel_bounds_against_python_control(random_pair):
    g, _ = random_pair
    hsv = hankel_singular_values_mimo(g)
    assert np.allclose(hsv, ct.hsvd(g), rtol=1e-8, atol=0)
    for r in (1, 3, 5):
        lower, upper = hankel_bounds(hsv, r)
        assert lower == hsv[r] and upper == pytest.approx(2 * hsv[r:].sum(), rel=1e-15)
        err = ct.norm(g - ct.balred(g, r, method="truncate"), "inf")
        assert lower * (1 - 1e-9) <= err <= upper * (1 + 1e-9)
    with pytest.raises(MorbenchError, match="order must be in"):
        hankel_bounds(hsv, 8)


# --- MIMO rows: every reducer gives one, the MIMO-capable ones reduce ------------------------
MIMO_REDUCERS = ["bt", "bt-matchdc", "flbt", "hankel"]


@pytest.mark.parametrize("name, order, reducers", [
    ("cdplayer", 10, MIMO_REDUCERS + ["awls"]), ("iss", 20, ["bt", "bt-matchdc", "awls"])])
def test_every_reducer_gives_a_row_on_a_mimo_case(name, order, reducers):
    case = _case(name)
    rows = mimo_rows(case, reducers=reducers, orders=[order], bands=["full", "dominant"])
    by = {(r["reducer"], r["band_name"]): r for r in rows}
    assert len(rows) == 2 * len(reducers)
    for band in ("full", "dominant"):
        assert by[("awls", band)]["note"].startswith("SISO only")
        assert np.isnan(by[("awls", band)]["hinf_error"])
    g = case.load().statespace()
    direct = hinf_peak(g - _bt(*case.load().dense(), order))[0]  # the core's square-root BT
    assert by[("bt", "full")]["hinf_error"] == pytest.approx(direct, rel=1e-6)  # balred
    for red in (x for x in reducers if x != "awls"):
        r = by[(red, "full")]
        assert r["stable"] and r["ser_f_db"] > r["ser_f_worst_channel_db"] - 1e-9, red
        upper = r["bt_upper"] / 2 if red == "hankel" else r["bt_upper"]  # Glover: half
        assert r["hankel_lower"] * (1 - 1e-9) <= r["hinf_error"] <= upper * (1 + 1e-9), red
        assert not r["note"], r["note"]
    assert by[("bt", "full")]["h2_error"] < np.inf
    assert by[("bt-matchdc", "full")]["h2_error"] == np.inf  # its D != 0: not in H2
    if "flbt" in reducers:  # band-aware: one run per band, not the same model twice
        assert by[("flbt", "full")]["hinf_error"] != by[("flbt", "dominant")]["hinf_error"]


def test_bt_takes_a_mimo_plant_and_reports_its_bounds(random_pair):
    g, _ = random_pair
    out = get_reducer("bt").reduce(g, 3, None, {})
    assert (out.model.noutputs, out.model.ninputs, out.model.nstates) == (2, 3, 3)
    hsv = ct.hsvd(g)
    assert out.bounds["hinf_lower"] == pytest.approx(hsv[3], rel=1e-8)
    with pytest.raises(MorbenchError, match="order must be between 1 and 7"):
        get_reducer("bt").reduce(g, 8, None, {})
    with pytest.raises(MorbenchError, match="allow_unstable is for SISO"):
        get_reducer("bt").reduce(g, 3, None, {"allow_unstable": True})


def test_morbench_reduce_takes_a_mimo_plant_with_a_mimo_reducer(random_pair):
    g, _ = random_pair
    red = morbench.reduce(g, 3, "bt")
    assert (red.noutputs, red.ninputs, red.nstates) == (2, 3, 3)
    assert hinf_error_mimo(g, red) == pytest.approx(
        ct.norm(g - ct.balred(g, 3, method="truncate"), "inf"), rel=1e-9)
    with pytest.raises(MorbenchError, match="awls reduces SISO plants only"):
        morbench.reduce(g, 3, "awls")
    with pytest.raises(MorbenchError, match="hankel takes square MIMO plants"):
        morbench.reduce(g, 3, "hankel")


def test_every_reducer_refuses_a_descriptor_case_with_the_reason():
    rows = mimo_rows(get_matrix_case("mna1"), ["bt", "irka", "awls"], orders=[10])
    assert [r["reducer"] for r in rows] == ["bt", "irka", "awls"]
    for r in rows:
        assert r["note"].startswith("refused: a descriptor plant with a singular E")
        assert np.isnan(r["hinf_error"])
