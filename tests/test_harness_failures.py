"""Any exception from a plugin becomes a failed row with its reason: the grid always finishes."""

import math

import pytest

from morbench.core import plugins
from morbench.core.plugins import ReducerBase
from morbench.reduction import cases
from morbench.reduction.harness import run_grid


class _Raises(ReducerBase):
    name = "fake-raises"
    description = "raises an arbitrary exception"

    def reduce(self, plant, order, **kwargs):
        raise KeyError("boom")


class _ReturnsGarbage(ReducerBase):
    name = "fake-garbage"
    description = "returns something that is not a system"

    def reduce(self, plant, order, **kwargs):
        return "not a system"


class _EntryPoint:
    def __init__(self, name, obj=None, error=None):
        self.name, self._obj, self._error = name, obj, error

    def load(self):
        if self._error is not None:
            raise self._error
        return self._obj


@pytest.fixture
def fake_plugins(monkeypatch):
    real = dict(plugins._entry_points())
    fakes = {
        "fake-raises": _EntryPoint("fake-raises", _Raises),
        "fake-garbage": _EntryPoint("fake-garbage", _ReturnsGarbage),
        "fake-broken": _EntryPoint("fake-broken", error=RuntimeError("plugin import exploded")),
    }
    monkeypatch.setattr(plugins, "_entry_points", lambda: {**real, **fakes})
    return fakes


def test_the_grid_finishes_whatever_a_plugin_raises(fake_plugins):
    h3 = cases.get("H3")
    names = ["bt", "fake-raises", "fake-garbage", "fake-broken"]
    rows = run_grid([h3], names, with_published=False, workers=1)
    by_model: dict[str, list[dict]] = {}
    for r in rows:
        by_model.setdefault(r["model"], []).append(r)
    assert set(by_model) == set(names)
    for n in names:  # one row per band for everyone, failed or not
        assert len(by_model[n]) == len(h3.band_names), n
    assert all(math.isfinite(r["ser_f_db"]) for r in by_model["bt"])
    assert all(r["note"] == "failed: KeyError: 'boom'" for r in by_model["fake-raises"])
    assert all(r["note"].startswith("failed: a reducer must return a python-control system")
               for r in by_model["fake-garbage"])
    assert all("failed to load (RuntimeError: plugin import exploded)" in r["note"]
               for r in by_model["fake-broken"])
    for n in names[1:]:
        assert all(math.isnan(r["ser_f_db"]) and r["stable"] is None for r in by_model[n])


def test_a_broken_plugin_stays_in_the_results_grid(fake_plugins):
    grid = plugins.grid_reducers()
    assert {"fake-raises", "fake-garbage", "fake-broken", "bt"} <= set(grid)
    assert grid == sorted(grid)
