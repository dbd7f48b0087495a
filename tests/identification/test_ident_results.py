"""The committed identification results (results/ident_*.csv, written by `make results`) meet
the targets at NSR 12.7 %; skipped when the files are absent."""

from pathlib import Path

import pandas as pd
import pytest

RESULTS = Path(__file__).resolve().parents[2] / "results"
CASES = ["shen24-x0zero", "shen24-x0random"]


def _table(case):
    p = RESULTS / f"ident_{case}.csv"
    if not p.is_file():
        pytest.skip(f"{p} not generated (make results)")
    return pd.read_csv(p)


def _targets():
    p = RESULTS / "ident_targets.csv"
    if not p.is_file():
        pytest.skip(f"{p} not generated (make results)")
    return pd.read_csv(p)


@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("identifier, settings", [
    ("awls", "default"),   # the public defaults, no bandwidth given: target 1.10
    ("awls", "fb=0.4"),    # Fb = 0.4 Hz with the default (exact) weights: target 1.25
    ("oe", "default"),     # output-error ML, FOH, the efficient reference: target 1.05
    ("srivc", "default"),  # Young's SRIVC: target 1.10
])
def test_mse_over_crlb_targets_at_12_7_percent(case, identifier, settings):
    # 1000 runs.  The target on the control-variate estimate (the records' luck removed by
    # their first-order ML errors, whose mean is the bound exactly; se 0.003-0.035, stated in
    # the table), with no allowance (the raw MSE/CRLB, se about 0.045, is in the table beside
    # it; on these records it is 0.08-0.13 higher with X0 = 0: their luck, 1.08-1.13)
    df = _targets()
    rows = df[(df["case"] == case) & (df["identifier"] == identifier)
              & (df["settings"] == settings)]
    assert len(rows) == 3 and (rows["runs"] == 1000).all() and (rows["failed"] == 0).all()
    cols = ["param", "mse_over_crlb", "mse_over_crlb_se", "mse_over_crlb_cv",
            "mse_over_crlb_cv_se", "target"]
    assert (rows["mse_over_crlb_cv"] <= rows["target"]).all(), rows[cols]
    # the control variate sharpens: its se is under 0.8 of the raw one (0.07-0.6 measured)
    assert (rows["mse_over_crlb_cv_se"] < 0.8 * rows["mse_over_crlb_se"]).all(), rows[cols]


@pytest.mark.parametrize("case", CASES)
def test_oe_is_at_the_bound_and_its_excess_is_the_records_luck(case):
    # output-error ML: control-variate MSE/CRLB within 3 of its se (about 0.005) of 1; its raw
    # MSE/CRLB is the records' own first-order value (the mean of delta^2 / CRLB) to 0.02,
    # i.e. oe's raw excess over 1 on these records is the noise draws', not the estimator's
    df = _targets()
    rows = df[(df["case"] == case) & (df["identifier"] == "oe")]
    z = (rows["mse_over_crlb_cv"] - 1) / rows["mse_over_crlb_cv_se"]
    assert len(rows) == 3 and (z.abs() < 3).all(), rows.assign(z=z)
    assert ((rows["mse_over_crlb"] - rows["first_order_over_crlb"]).abs() < 0.02).all(), rows
    # the records' luck is one number per case and parameter, whatever the identifier
    luck = df[df["case"] == case].groupby("param")["first_order_over_crlb"].nunique()
    assert (luck == 1).all()


def test_srivc_with_x0_zero_is_at_the_bound():
    # srivc with X0 = 0 equals oe to 0.2 % (paired): control-variate MSE/CRLB within 3 se of
    # 1.  (With random X0 srivc is 5-9 % above the bound on the control variate too; only its
    # target is asserted, above.)
    df = _targets()
    rows = df[(df["case"] == "shen24-x0zero") & (df["identifier"] == "srivc")]
    z = (rows["mse_over_crlb_cv"] - 1) / rows["mse_over_crlb_cv_se"]
    assert len(rows) == 3 and (z.abs() < 3).all(), rows.assign(z=z)


@pytest.mark.parametrize("case", CASES)
def test_ls_and_the_pem_reproduction_agree_with_the_printed_means(case):
    # LS (Tables 2.3/2.7) and oe with a held input (PEM, Tables 2.2) at NSR 12.7 and 25.7 %:
    # within 3 Monte Carlo standard errors of the printed means
    df = _table(case)
    d = df[(df["settings"] == "source") & df["identifier"].isin(["ls"] + (
        ["oe"] if case == "shen24-x0zero" else [])) & df["level"].isin([12.7, 25.7])]
    z = (d["mean"] - d["printed_mean"]) / d["mean_se"]
    assert len(d) > 0 and (z.abs() < 3).all(), d.assign(z=z)[["identifier", "level", "param", "z"]]


def test_paired_ratio_and_its_standard_error():
    import numpy as np

    from morbench.identification.targets import paired_ratio

    rng = np.random.default_rng(0)
    b = rng.standard_normal(4000) ** 2
    assert paired_ratio(b, b) == (1.0, 0.0)
    r, se = paired_ratio(2 * b, b)
    assert r == pytest.approx(2.0) and se == pytest.approx(0.0, abs=1e-12)
    # independent chi-square(1) errors: ratio 1 with se about sqrt(2 (2 / R)) = 0.032
    r, se = paired_ratio(rng.standard_normal(4000) ** 2, b)
    assert abs(r - 1) < 4 * se and se == pytest.approx(0.032, rel=0.2)


def test_target_table_on_a_few_runs():
    from morbench.identification.targets import target_table

    df = target_table("shen24-x0random", runs=6)
    assert len(df) == 4 * 3 and (df["runs"] == 6).all()
    oe = df[df["identifier"] == "oe"]
    assert (oe["mse_over_oe"] == 1.0).all() and (oe["mse_over_oe_se"] == 0.0).all()
    assert set(df["target"]) == {1.10, 1.25, 1.05}
    # the records' luck: one value per parameter, the same for every identifier
    assert (df.groupby("param")["first_order_over_crlb"].nunique() == 1).all()
    assert df["mse_over_crlb_cv"].notna().all() and (df["mse_over_crlb_cv_se"] > 0).all()
