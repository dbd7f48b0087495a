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


@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("identifier, settings, target", [
    ("awls", "default", 1.10),   # the public defaults, no bandwidth given
    ("awls", "fb=0.4", 1.25),    # Fb = 0.4 Hz with the default (exact) weights
    ("oe", "default", 1.05),     # output-error ML, FOH: the efficient reference
    ("srivc", "source", 1.10),   # Young's SRIVC (takes no settings)
])
def test_mse_over_crlb_targets_at_12_7_percent(case, identifier, settings, target):
    df = _table(case)
    rows = df[(df["identifier"] == identifier) & (df["settings"] == settings)
              & (df["level"] == 12.7)]
    assert len(rows) == 3 and (rows["runs"] == 200).all()
    # the target on the estimate, allowing one Monte Carlo standard error (about 0.1)
    over = rows[rows["mse_over_crlb"] > target + rows["mse_over_crlb_se"]]
    assert over.empty, over[["param", "mse_over_crlb", "mse_over_crlb_se"]]


@pytest.mark.parametrize("case", CASES)
def test_ls_and_the_pem_reproduction_agree_with_the_printed_means(case):
    # LS (Tables 2.3/2.7) and oe with a held input (PEM, Tables 2.2) at NSR 12.7 and 25.7 %:
    # within 3 Monte Carlo standard errors of the printed means
    df = _table(case)
    d = df[(df["settings"] == "source") & df["identifier"].isin(["ls"] + (
        ["oe"] if case == "shen24-x0zero" else [])) & df["level"].isin([12.7, 25.7])]
    z = (d["mean"] - d["printed_mean"]) / d["mean_se"]
    assert len(d) > 0 and (z.abs() < 3).all(), d.assign(z=z)[["identifier", "level", "param", "z"]]
