"""The default identification grid (``make results``) on multi-channel cases runs the
identifiers that take several inputs and outputs side by side on the same records, and on a
SISO case also the identifiers the case gives settings for (Denery's on c8)."""

import numpy as np

from morbench.identification.results import BUILTIN, BUILTIN_MIMO, identification_grid


def test_f105b_rows_for_every_mimo_identifier():
    df = identification_grid("f105b-long", runs=2)
    assert set(df["identifier"]) == set(BUILTIN_MIMO)
    # f105b is ZOH data: awls-mimo reads the input as smooth and cannot estimate under zoh,
    # which its rows say (a failed row naming the hold), never silently using another hold
    held = df["identifier"] == "awls-mimo"
    assert (df.loc[held, "failed"] > 0).all()
    assert df.loc[held, "failure"].str.contains("cannot estimate under intersample 'zoh'").all()
    ok = df[~held]
    assert (ok["failed"] == 0).all(), ok.loc[ok["failed"] > 0, ["identifier", "failure"]]
    assert np.isfinite(ok["mse_over_crlb"]).all() and (ok["ms_per_fit"] > 0).all()
    # Denery's output error reaches the bound on this experiment (2 runs: within 10x)
    oe = df[(df["identifier"] == "combined") & (df["level"] == 1.0)]
    assert oe["mse_over_crlb"].median() < 10


def test_c8_runs_the_case_named_identifiers_beside_the_builtin_ones():
    df = identification_grid("c8", runs=2)
    assert set(BUILTIN) <= set(df["identifier"])
    assert {"combined", "equation-error", "output-error"} <= set(df["identifier"])
