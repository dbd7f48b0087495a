"""Case figures: the selection of models, one style per method, labels on every panel, the
legend outside the data, off-scale models named; ``morbench plot``."""

from __future__ import annotations

import json
import math

import control as ct
import pytest
from clirun import refused, run

from morbench.core.plugins import available
from morbench.reduction import cases
from morbench.report import figures
from morbench.report.figures import Shown, case_figure, method_style, select_shown


def _shown(kind, name, ser, sys=None):
    return Shown(name, name, sys if sys is not None else ct.tf([1], [1, 1]), kind=kind,
                 ser_f_db=ser)


def test_selection_is_oracle_best_three_live_and_published_awls_and_br():
    models = [_shown("published", "FFPade", 5.0), _shown("published", "BR", 17.0),
              _shown("published", "AWLS-low", 14.0), _shown("published", "AWLS-high", 3.0),
              _shown("oracle", "oracle", 19.0)] + [
        _shown("live", f"m{i}", float(i)) for i in range(8)] + [
        _shown("live", "broken", math.nan)]
    chosen = [m.label for m in select_shown(models)]
    assert chosen == ["oracle", "m7", "m6", "m5", "AWLS-low", "BR"]


def test_one_fixed_style_per_method():
    reducers = sorted(available())
    colours = [method_style(r)["color"] for r in reducers if r != "oracle"]
    assert len(set(colours)) == len(colours), "two reducers share a colour"
    assert method_style("aaa") == method_style("aaa")
    assert method_style("oracle") == {"color": "black", "ls": "-", "lw": 0.8}
    pub = method_style("AWLS-low", published=True)
    assert pub["color"] == method_style("awls")["color"] and pub["ls"] != "-"


@pytest.fixture
def drawn(monkeypatch):
    """The matplotlib figures case_figure draws (kept open for inspection)."""
    close, kept = figures.plt.close, []
    monkeypatch.setattr(figures.plt, "close", kept.append)
    yield kept
    for fig in kept:
        close(fig)


def test_labels_on_every_panel_legend_outside_and_off_scale_named(tmp_path, drawn):
    h3 = cases.get("H3")
    band = h3.band("default")
    wild = ct.tf([50, 1], [1, 0.01, 1])  # stable, rings far above the plant's step
    models = [_shown("live", "bt-matchdc", 18.0, h3.published["BR"].system),
              _shown("live", "wild", 1.0, wild),
              _shown("published", "BR", 17.1, h3.published["BR"].system)]
    case_figure(h3, band, models, tmp_path / "f.png", hankel_sigma=0.656)
    assert (tmp_path / "f.png").read_bytes()[:4] == b"\x89PNG"
    fig = drawn[0]
    axes = [ax for ax in fig.axes if ax.get_visible()]
    assert len(axes) == 4
    for ax in axes:
        assert ax.get_xlabel() and ax.get_ylabel(), ax
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    leg = fig.legends[0].get_window_extent(renderer)
    for ax in axes:
        assert not leg.overlaps(ax.get_window_extent(renderer)), "legend over the data"
    time_ax = axes[3]
    assert time_ax.get_title(loc="left") == "off scale: wild"
    lo, hi = time_ax.get_ylim()
    assert hi < 10  # clipped to the plant's range, not the wild model's ~50


def test_plot_command_draws_the_models_asked_for(tmp_path, capsys):
    out = tmp_path / "h3.png"
    code, text, err = run(capsys, "plot", "--case", "H3", "--models", "bt-matchdc,BR",
                          "--out", out, "--json")
    assert code == 0, err
    res = json.loads(text)
    assert res["models"] == ["BR (3.16)", "bt-matchdc"]
    assert res["ser_f_db"]["BR (3.16)"] == pytest.approx(17.13, abs=0.01)  # results/H3.md
    assert out.read_bytes()[:4] == b"\x89PNG"
    refused(capsys, "plot", "--case", "H3", "--models", "bt", "--out", out,
            fragment="exists; choose another name or pass --force")
    refused(capsys, "plot", "--case", "H3", "--models", "bt,nope", "--out", tmp_path / "x.png",
            fragment="'nope' is neither a reducer")
    refused(capsys, "plot", "--case", "H3", "--models", "bt", "--out",
            tmp_path / "missing" / "x.png", fragment="does not exist")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["h3.png"]
