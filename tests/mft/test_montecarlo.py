"""Reduced, seeded version of the §2.4.1 Monte Carlo study."""

from __future__ import annotations

import numpy as np
import pytest

from morbench.errors import MorbenchError
from morbench.mft.montecarlo import THESIS_TABLES, TRUE_THETA, crlb, make_experiment, run_study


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
