"""Pan's MFFM (Shen Examples 1-2) against the printed MFFM models eq. 3.4, 3.7, 3.10."""

import numpy as np
import pytest
from morbench_reducers.mffm import mft_frequency_response

from morbench.core.errors import MorbenchError
from morbench.core.plugins import get_reducer
from morbench.core.score import ser_f
from morbench.core.systems import is_stable
from morbench.reduction import cases

MFFM = get_reducer("mffm")


@pytest.mark.parametrize("name, band, model", [("H1", "low", "MFFM-low"),
                                               ("H1", "high", "MFFM-high"),
                                               ("H2", "high", "MFFM-high")])
def test_against_the_printed_mffm_models(name, band, model):
    case = cases.get(name)
    b = case.band(band)
    live = MFFM.reduce(case.plant, case.order, band=b, case=case)
    assert live.info["fs"] == 200.0 and live.info["n_samples"] == 1600  # Pan's 8 s at 200 Hz
    assert live.info["records"] == 10 and live.info["weighting"] == "input-log"
    assert is_stable(live)
    got = ser_f(case.plant, live, b)
    printed = ser_f(case.plant, case.published[model].system, b)
    if model == "MFFM-low":
        assert got == pytest.approx(printed, abs=3.0)  # 24.78 vs 23.94 dB
    else:
        # the high-band fits beat Pan's printed models by far more than 3 dB (62.7 vs 25.7,
        # 21.9 vs 4.8): the reconstruction is not Pan's exact scheme; docs/thesis-peers.md
        assert got >= printed + 3.0


def test_h1_low_does_not_hang_on_one_lucky_seed():
    # one record gave 22.7 dB at seed 0 but 9 dB and unstable models at other seeds; the
    # defaults (10 records, per-decade weight) must hold across seeds: measured 18.7-32.7 dB
    case = cases.get("H1")
    b = case.band("low")
    printed = ser_f(case.plant, case.published["MFFM-low"].system, b)  # 23.94 dB
    got = []
    for seed in range(5):
        live = MFFM.reduce(case.plant, case.order, band=b, case=case, seed=seed)
        assert is_stable(live)
        got.append(ser_f(case.plant, live, b))
    assert np.median(got) == pytest.approx(printed, abs=3.0)
    assert min(got) > printed - 6.0


def test_pooled_records_reduce_to_the_single_record_ratio():
    from morbench.core.mft.options import mft_settings
    from morbench.core.mft.reduction import synthesize_io

    h4 = cases.get("H4")
    s = mft_settings(h4.band(), h4.settings_table("awls", h4.band().name), {})
    t, u1, y1 = synthesize_io(h4.plant, s, 3, "multisine", 1, "foh", None, 8)
    _, u2, y2 = synthesize_io(h4.plant, s, 3, "multisine", 2, "foh", None, 8)
    w, h_one, mag_one = mft_frequency_response(t, u1, y1, s.w0, s.M, 3)
    w2, h_stack, _ = mft_frequency_response(t, u1[None], y1[None], s.w0, s.M, 3)
    np.testing.assert_allclose(h_stack, h_one, rtol=1e-12)
    _, h_two, mag_two = mft_frequency_response(t, np.vstack([u1, u2]), np.vstack([y1, y2]),
                                               s.w0, s.M, 3)
    true = np.asarray(h4.plant(1j * w)).reshape(-1)
    err_one = np.median(np.abs(h_one - true) / np.abs(true))
    err_two = np.median(np.abs(h_two - true) / np.abs(true))
    assert err_two < err_one  # pooling two phase realizations averages the line leakage
    assert np.all(mag_two > mag_one)


@pytest.mark.parametrize("opt, match", [({"records": 0}, "option records must be an integer >= 1"),
                                        ({"records": 2.7}, "option records must be an integer"),
                                        ({"weighting": "log"}, "option weighting must be one of")])
def test_bad_options_are_refused(opt, match):
    h1 = cases.get("H1")
    with pytest.raises(MorbenchError, match=match):
        MFFM.reduce(h1.plant, 3, band=h1.band("low"), case=h1, **opt)


def test_nonparametric_step_recovers_the_frequency_response():
    h4 = cases.get("H4")
    from morbench.core.mft.options import mft_settings
    from morbench.core.mft.reduction import synthesize_io

    s = mft_settings(h4.band(), h4.settings_table("awls", h4.band().name), {})
    t, u, y = synthesize_io(h4.plant, s, 3, "multisine", 0, "foh", None, 8)
    w, h, mag = mft_frequency_response(t, u, y, s.w0, s.M, 3)
    true = np.asarray(h4.plant(1j * w)).reshape(-1)
    # measured: median relative error 2.3 % (smoothing over the p+1 lines of each function)
    assert np.median(np.abs(h - true) / np.abs(true)) < 0.04
    assert np.all(mag > 0)


def test_too_few_lines_in_band_is_refused():
    h2 = cases.get("H2")
    with pytest.raises(MorbenchError, match="modulating frequencies fall in the band"):
        MFFM.reduce(h2.plant, 3, band=h2.band("low"), case=h2, fs=256.0, n_samples=1024)
