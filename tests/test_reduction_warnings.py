"""Non-convergence is never silent: a reducer that records ``converged=False`` in
its model's info and says nothing gets one MorbenchWarning from the core, on the result and
in the row; one that warns itself is not warned twice."""

from __future__ import annotations

import warnings

import control as ct
import pytest

import morbench
from morbench.core.errors import MorbenchWarning
from morbench.core.plugins import ReducerBase
from morbench.reduction import cases
from morbench.reduction.harness import computed_rows


class _Silent(ReducerBase):
    name, description = "silent", "balred, reports a solver that did not converge"

    def reduce(self, plant, order, band=None, settings=None):
        m = ct.balred(ct.ss(plant), order)
        m.info = {"converged": False, "iterations": 7}
        return m


class _Says(_Silent):
    name = "says"

    def reduce(self, plant, order, band=None, settings=None):
        warnings.warn("says: stopped at maxit", MorbenchWarning, stacklevel=2)
        return super().reduce(plant, order, band, settings)


def test_a_silent_non_converged_result_gets_one_warning():
    h3 = cases.get("H3")
    with pytest.warns(MorbenchWarning, match="silent: its iteration did not converge after 7"):
        res = morbench.reduce(h3.plant, 3, _Silent(), return_result=True)
    assert res.converged is False and len(res.warnings) == 1
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", MorbenchWarning)
        row, = computed_rows(h3, _Silent(), [h3.band()])
    assert row["note"].startswith("warning: silent: its iteration did not converge after 7")


def test_a_method_that_warns_itself_is_not_warned_twice():
    h3 = cases.get("H3")
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        res = morbench.reduce(h3.plant, 3, _Says(), return_result=True)
    assert res.warnings == ["says: stopped at maxit"]
    assert [str(w.message) for w in seen if w.category is MorbenchWarning] == res.warnings


def test_ffpade_on_h2_full_says_its_sk_iteration_stopped_at_50():
    """The one row of the H1..H6 grid whose method did not converge (results/all.csv)."""
    h2 = cases.get("H2")
    with pytest.warns(MorbenchWarning, match="ffpade: its iteration did not converge after 50"):
        row, = computed_rows(h2, "ffpade", [h2.band("full")])
    assert "warning: ffpade: its iteration did not converge" in row["note"]
