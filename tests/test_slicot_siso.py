"""SISO reducers on the collection's 1 x 1 cases, their refusals on the p x m ones, and the
time moments ffpade matches (heat, beam: the transfer-function path gave NaN)."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest
from morbench_reducers.ffpade import taylor_coefficients

from morbench.core.errors import MorbenchError
from morbench.core.mimo_score import hankel_singular_values_mimo, hinf_error_mimo
from morbench.core.plugins import call_reducer, get_reducer
from morbench.reduction import mimo_rows as mimo_rows_mod
from morbench.reduction.matrixcase import data_folder, get_matrix_case, load_matrix_case
from morbench.reduction.mimo_rows import SISO_REASONS, mimo_rows


def _case(name):
    c = get_matrix_case(name)
    if not c.available:
        pytest.skip(f"the SLICOT files are not in {data_folder()} (set MORBENCH_SHARED_DATA)")
    return c


@pytest.mark.parametrize("name", ["heat", "beam"])
def test_time_moments_of_a_large_plant_are_python_controls(name):
    """c0 against ``control.dcgain``; c1 = G'(0) against a central difference of
    ``control.evalfr`` at s = +-h, h = 3e-6 (truncation h^2 |c3 / c1| below 2e-9 on both;
    measured 1e-8 relative with rounding: 100x margin to the tolerance)."""
    plant = _case(name).load().statespace()
    c = taylor_coefficients(plant, 3)
    assert np.all(np.isfinite(c))
    np.testing.assert_allclose(c[0], ct.dcgain(plant), rtol=1e-10)
    h = 3e-6
    slope = (ct.evalfr(plant, h) - ct.evalfr(plant, -h)).real / (2 * h)
    np.testing.assert_allclose(c[1], slope, rtol=1e-6)


def test_ffpade_reduces_beam_and_respects_the_hankel_bound():
    case = _case("beam")
    plant = case.load().statespace()
    model = call_reducer(get_reducer("ffpade"), plant, 10, case.band("dominant"), {})
    err = hinf_error_mimo(plant, model)
    sigma = hankel_singular_values_mimo(plant)[10]
    # no stable order-10 model is below sigma_11; an unstable one has an infinite error
    assert err == np.inf or err >= sigma * (1 - 1e-6)
    assert model.info["moments_matched"] == 2


def test_siso_methods_on_a_mimo_case_are_rows_with_their_reason():
    case = _case("cdplayer")
    rows = mimo_rows(case, ["awls", "aaa", "bt"], orders=[5])
    notes = {r["reducer"]: r["note"] for r in rows}
    assert notes["awls"].startswith("SISO only: awls reduces single-input single-output")
    assert SISO_REASONS["awls"] in notes["awls"] and SISO_REASONS["aaa"] in notes["aaa"]
    bt = next(r for r in rows if r["reducer"] == "bt")
    assert bt["note"] == "" and bt["hinf_over_bound"] >= 1 - 1e-6


@pytest.mark.parametrize("error", [
    np.linalg.LinAlgError("SVD did not converge in Linear Least Squares"),
    MemoryError("Unable to allocate 30.9 GiB for an array with shape (200, 10368001)")])
def test_a_numerical_error_of_a_reducer_is_a_failed_row(monkeypatch, error):
    case = _case("building")

    def broken(*_a, **_k):
        raise error

    monkeypatch.setattr(mimo_rows_mod, "call_reducer", broken)
    rows = mimo_rows(case, ["ffpade"], orders=[5])
    assert [r["note"] for r in rows] == [f"failed: {type(error).__name__}: {error}"]


def test_timefit_gets_the_case_horizon_and_a_bad_horizon_is_refused(tmp_path):
    assert _case("building").horizon == 15.0
    toml = tmp_path / "x.toml"
    toml.write_text('name = "x"\nfile = "x.mat"\nstates = 3\ninputs = 1\noutputs = 1\n'
                    'horizon = -1.0\norders = [1]\n[bands]\nfull = [0.1, 10.0]\n',
                    encoding="utf-8")
    with pytest.raises(MorbenchError, match="horizon must be a positive number of seconds"):
        load_matrix_case(toml)
