"""Diverged fits are failed runs with their reason, and the tables print only digits that
another machine's rounding reproduces (a 1e-15 relative change of every record stands for it)."""

import math

import numpy as np
import pytest

from morbench.identification import experiment
from morbench.identification.quasilin import DIVERGENCE_MARGIN, STALL_STEP, divergence
from morbench.identification.registry import IdentificationResult
from morbench.identification.runner import failed_fit, run_case
from morbench.identification.tables import efficiency_table, to_markdown


def test_divergence_names_each_way_of_failing():
    assert divergence(10.0, 9.0) == "" and divergence(None, 9.0) == ""
    assert divergence(10.0, 10.0 * (1 + DIVERGENCE_MARGIN / 2)) == ""  # rounding: not worse
    assert divergence(10.0, 11.0).startswith("diverged: the output-error cost ended above")
    assert divergence(10.0, math.inf).startswith("diverged: the model's output-error cost")
    assert divergence(10.0, math.nan).startswith("diverged")
    assert divergence(10.0, 9.0, last_step=10 * STALL_STEP).startswith("did not converge")
    assert divergence(10.0, 9.0, last_step=STALL_STEP / 10) == ""  # stalled at rounding: kept


def test_a_model_worse_than_zero_is_a_failed_run():
    res = IdentificationResult(model=None, params=np.zeros(2), param_names=["a0", "b0"])
    assert failed_fit(res, 12.0) == ""
    assert "SER below 0 dB" in failed_fit(res, -0.5)
    assert "SER below 0 dB" in failed_fit(res, -math.inf)  # the response overflowed
    assert failed_fit(res, math.nan) == ""  # no SER (a model that cannot be simulated)
    res.failure = "diverged: because"
    assert failed_fit(res, 40.0) == "diverged: because"


def test_the_f18_lateral_output_error_divergence_is_a_failed_row():
    # at 628 % NNSR Denery's quasi-linearization blows up on every record (SER -288 dB, 10^2 to
    # 10^4 x CRLB off, other digits on every machine): failed runs, the reason in the row
    df = run_case("f18-lateral-2i3o", ["output-error"], levels=[0.01096067], runs=3)
    assert (df["runs"] == 0).all() and (df["failed"] == 3).all()
    assert df["failure"].str.startswith("diverged").all()
    assert df["mse_over_crlb"].isna().all() and df["ser_db_median"].isna().all()
    assert "diverged" in to_markdown(efficiency_table(df))


def _perturbed(monkeypatch, eps):
    real = experiment.Experiment.record

    def record(self, level, rng):
        yc, y = real(self, level, rng)
        return yc, y * (1 + eps * np.random.default_rng(12345).standard_normal(y.shape))

    monkeypatch.setattr(experiment.Experiment, "record", record)


@pytest.mark.parametrize("case,level", [("f105b-lat", 10.0), ("f18-lateral-2i3o", 0.01096067)])
def test_denery_rows_print_the_same_digits_under_another_rounding(monkeypatch, case, level):
    kw = dict(levels=[level], runs=3 if case.startswith("f18") else 6)
    names = ["combined", "output-error"]
    a = to_markdown(efficiency_table(run_case(case, names, **kw)))
    _perturbed(monkeypatch, 1e-15)
    b = to_markdown(efficiency_table(run_case(case, names, **kw)))
    assert a == b
