"""The default identification grid (``make results``) on multi-channel cases runs the
identifiers that take several inputs and outputs side by side on the same records, and on a
SISO case also the identifiers the case gives settings for (Denery's on c8)."""

import numpy as np

from morbench.identification.results import BUILTIN, BUILTIN_MIMO, identification_grid


def test_f105b_rows_for_every_mimo_identifier():
    df = identification_grid("f105b-long", runs=2)
    assert set(df["identifier"]) == set(BUILTIN_MIMO)
    assert (df["failed"] == 0).all(), df.loc[df["failed"] > 0, ["identifier", "failure"]]
    assert np.isfinite(df["mse_over_crlb"]).all() and (df["ms_per_fit"] > 0).all()
    # Denery's output error reaches the bound on this experiment (2 runs: within 10x)
    oe = df[(df["identifier"] == "combined") & (df["level"] == 1.0)]
    assert oe["mse_over_crlb"].median() < 10


def test_c8_runs_the_case_named_identifiers_beside_the_builtin_ones():
    df = identification_grid("c8", runs=2)
    assert set(BUILTIN) <= set(df["identifier"])
    assert {"combined", "equation-error", "output-error"} <= set(df["identifier"])
