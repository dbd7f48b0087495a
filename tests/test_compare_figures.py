"""The compare/diagnose figures (morbench/diagnosis/plots.py): an axis label on
both axes of every panel, every legend outside the data, PNGs written whole."""

from __future__ import annotations

import matplotlib.pyplot as plt
import pytest

from morbench.diagnosis import compare, load_demo


@pytest.fixture
def drawn(monkeypatch):
    close, kept = plt.close, []
    monkeypatch.setattr(plt, "close", kept.append)
    yield kept
    for fig in kept:
        close(fig)


def test_every_panel_labelled_and_every_legend_outside(tmp_path, drawn):
    data, model, _ = load_demo()
    folder = tmp_path / "plots"
    compare(data, model, plot=folder)
    names = sorted(p.name for p in folder.iterdir())
    assert names == ["bands.png", "correlations.png", "overlay.png", "residual.png",
                     "spectrum.png"]  # nothing half-written beside them
    assert all((folder / n).read_bytes()[:4] == b"\x89PNG" for n in names)
    assert len(drawn) == 5
    legends = 0
    for fig in drawn:
        fig.canvas.draw()
        renderer = fig.canvas.get_renderer()
        axes = [ax for ax in fig.axes if ax.get_visible()]
        for ax in axes:
            assert ax.get_xlabel() and ax.get_ylabel(), (fig, ax.get_title())
            leg = ax.get_legend()
            if leg is None:
                continue
            legends += 1
            box = leg.get_window_extent(renderer)
            for other in axes:
                assert not box.overlaps(other.get_window_extent(renderer)), "legend over data"
    assert legends == 3  # overlay, bands, spectrum


def _check_panels(fig, *, shared_y: bool = False) -> int:
    """Both axis labels on every panel (the y label once per row when y is shared) and every
    legend outside every panel; returns the number of legends."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    axes = [ax for ax in fig.axes if ax.get_visible()]
    n = 0
    for i, ax in enumerate(axes):
        assert ax.get_xlabel(), ax.get_title()
        assert ax.get_ylabel() or (shared_y and i > 0), ax.get_title()
        leg = ax.get_legend()
        if leg is not None:
            n += 1
            box = leg.get_window_extent(renderer)
            assert not any(box.overlaps(o.get_window_extent(renderer)) for o in axes)
    return n


def test_identification_bias_std_figure(tmp_path, drawn):
    import pandas as pd

    from morbench.identification.figures import plot_bias_std

    rows = [{"param": p, "identifier": i, "settings": "default", "level": lv, "mean": 1.0 + lv,
             "true": 1.0, "var": 0.01 * lv, "crlb": 0.005 * lv}
            for p in ("a0", "b0") for i in ("awls", "oe") for lv in (1.0, 5.0, 10.0)]
    plot_bias_std(pd.DataFrame(rows), tmp_path / "f.png", title="t")
    assert _check_panels(drawn[0]) == 1


def test_f18_figures(tmp_path, drawn):
    import pandas as pd

    from morbench.studies.f18 import _figures

    rows = [{"study": s, "param": f"S/E {ch}", "nnsr": lv, "mean": 20.0 - lv / 10,
             "std": 1.0, "thesis_mean": 21.0 - lv / 10}
            for s, chs in (("longitudinal", ("alpha", "q")),
                           ("lateral-2I4O", ("beta", "p", "r")),
                           ("lateral-2I3O", ("beta", "p", "r")))
            for ch in chs for lv in (10, 50, 100)]
    _figures(pd.DataFrame(rows), tmp_path)
    assert _check_panels(drawn[0]) == 1
    assert _check_panels(drawn[1], shared_y=True) == 1
