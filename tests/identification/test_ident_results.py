"""The committed identification results (results/ident_*.csv, written by `make results`) meet
issue 13's targets at NSR 12.7 %; skipped when the files are absent."""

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
    # 1000 runs: the target on the estimate, allowing two Monte Carlo standard errors (0.045
    # each); docs/identification.md says which rows need the allowance and why
    df = _targets()
    rows = df[(df["case"] == case) & (df["identifier"] == identifier)
              & (df["settings"] == settings)]
    assert len(rows) == 3 and (rows["runs"] == 1000).all() and (rows["failed"] == 0).all()
    over = rows[rows["mse_over_crlb"] > rows["target"] + 2 * rows["mse_over_crlb_se"]]
    assert over.empty, over[["param", "mse_over_crlb", "mse_over_crlb_se"]]


@pytest.mark.parametrize("case", CASES)
def test_efficient_estimators_are_at_the_bound_within_monte_carlo_error(case):
    # oe and srivc are efficient in theory: MSE/CRLB within 3 standard errors of 1
    df = _targets()
    rows = df[(df["case"] == case) & df["identifier"].isin(["oe", "srivc"])]
    z = (rows["mse_over_crlb"] - 1) / rows["mse_over_crlb_se"]
    assert len(rows) == 6 and (z.abs() < 3).all(), rows.assign(z=z)[["identifier", "param", "z"]]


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
