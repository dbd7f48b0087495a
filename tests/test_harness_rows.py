"""Table rows say why a computed model is unstable."""

import control as ct
import pytest

from morbench.core.plugins import get_reducer
from morbench.reduction import cases
from morbench.reduction.harness import computed_rows, instability_note


def test_stable_models_get_no_note():
    assert instability_note(ct.tf([1.0], [1.0, 1.0, 2.0])) == ""


def test_unstable_note_names_the_poles_and_the_method_reason():
    note = instability_note(ct.tf([1.0], [1.0, -1.0, 2.0]), get_reducer("ffpade"))
    assert note.startswith("unstable: 2 pole(s) in the closed right half-plane (largest Re +0.5)")
    assert "Pade" in note


def test_an_unstable_committed_kind_of_row_carries_its_reason():
    # H6 default band: ffpade's model is unstable (results/H6.md); the row must say so and why
    h6 = cases.get("H6")
    row = computed_rows(h6, "ffpade", [h6.band()])[0]
    assert not row["stable"]
    assert row["note"].startswith("unstable:") and "Pade" in row["note"]


@pytest.mark.parametrize("name", ["bt", "bt-matchdc"])
def test_stable_reducers_leave_the_note_empty(name):
    h3 = cases.get("H3")
    assert computed_rows(h3, name, [h3.band()])[0]["note"] == ""
