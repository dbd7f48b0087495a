"""Reduced, seeded version of the §2.4.1 Monte Carlo study."""

from __future__ import annotations

import numpy as np
import pytest

from morbench.core.errors import MorbenchError
from morbench.studies.mft_montecarlo import (
    THESIS_TABLES,
    TRUE_THETA,
    crlb,
    make_experiment,
    run_study,
)


def test_experiment_matches_thesis_setup():
    exp = make_experiment()
    assert exp.t.size == 257 and exp.t[-1] == pytest.approx(10.0)
    assert exp.y_norm == pytest.approx(6.472, rel=2e-3)  # thesis ||y||_2 = 6.472
    assert exp.sigma(12.7) * np.sqrt(exp.t.size) == pytest.approx(0.822, rel=3e-3)  # ||e||_2 column
    C = crlb(exp, exp.sigma(12.7))
    assert np.all(np.linalg.eigvalsh(C) > 0)
    assert THESIS_TABLES["ls"][12.7]["var"]["a0"] == 0.0294


def test_reduced_monte_carlo():
    df = run_study(n_runs=40, seed=1, methods=("ls", "awls"), nsr=(25.7,))
    assert df.attrs["M"] == 4
    ls = df[df.method == "ls"].set_index("param")
    aw = df[df.method == "awls"].set_index("param")
    for name in ("a1", "a0", "b0"):
        assert aw.loc[name, "var"] < ls.loc[name, "var"]
        # LS mean within 5 % of the true value (its bias at 25.7 % NSR is ~1-2 %)
        assert abs(ls.loc[name, "mean"] - ls.loc[name, "true"]) < 0.05 * ls.loc[name, "true"]
    assert np.allclose(ls["true"].to_numpy(), TRUE_THETA)
    assert (df.n_failed == 0).all()


def test_run_study_validation():
    with pytest.raises(MorbenchError):
        run_study(n_runs=1)
    with pytest.raises(MorbenchError):
        run_study(n_runs=5, methods=("pem",))
    with pytest.raises(MorbenchError):
        run_study(n_runs=5, nsr=(-1.0,))


def test_ls_variance_spread_over_independent_200_run_studies():
    from morbench.studies.mft_tables import ls_variance_spread

    t = ls_variance_spread(seeds=(0, 1, 2, 3), n_runs=200)
    # seed 0 is the committed table's study: 1.31 / 1.50 / 1.39, outside 35 % on a0 and b0
    assert t.loc[0, "var_ratio_a0"] == pytest.approx(1.50, abs=0.01)
    assert not t.loc[0, "within_35_percent"]
    # the next three independent studies meet it (measured 1.04-1.30), and so does the pool
    assert t.loc[1:3, "within_35_percent"].all()
    pooled = t.iloc[-1]
    assert pooled["runs"] == 800 and pooled["within_35_percent"]
