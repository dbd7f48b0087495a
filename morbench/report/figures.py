"""Case figures a person can read: few models per panel, one fixed style per method.

Two figures per case and band (Shen's Figs. 3.1-3.20 show three or four models each):

* :func:`case_figure` — at most six models beside the plant: the ``oracle`` (thin black, a
  reference), the best three live reducers by SER_f in the band, the published AWLS (of that
  band) and B-R models (dashed).  Panels: magnitude (dB), phase (deg), the error
  ``|G - G_r|`` in dB with the Hankel bound ``sigma_{r+1}`` as a line (no stable order-r model
  has a smaller H-inf error), and the step (impulse for H6) response clipped to the plant's
  range, the models that leave it named in a note.
* :func:`all_models_figure` — every model in a panel of its own (plant in black, the model, its
  error), so nothing is hidden by the selection.

A method keeps its colour and line style in every figure (:func:`method_style`); the legend sits
outside the data, below the panels.  :func:`plot_models` (every model in one 2x2 figure) is kept
for callers of the old interface.
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import control as ct
import matplotlib

matplotlib.use("Agg")  # figures are files; never needs a screen
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib import ticker  # noqa: E402

from morbench.core.bands import Band  # noqa: E402
from morbench.core.paths import atomic_output  # noqa: E402
from morbench.core.score import frequency_response, time_grid, time_response  # noqa: E402
from morbench.reduction.cases import Case  # noqa: E402

__all__ = [
    "Shown",
    "all_models_figure",
    "case_figure",
    "figures_from_rows",
    "method_style",
    "plot_models",
    "select_shown",
]

#: Fixed colours of the known methods (colour-blind-safe Okabe-Ito and Tol hues); a method
#: not listed gets a colour from :data:`_PALETTE` by a stable hash of its name.
_COLOURS = {
    "oracle": "black",
    "aaa": "#0072B2",
    "mffm": "#009E73",
    "hankel": "#D55E00",
    "bt": "#CC79A7",
    "bt-matchdc": "#882255",
    "awls": "#E69F00",
    "wls": "#6A3D9A",
    "ls": "#8C564B",
    "ffpade": "#56B4E9",
    "timefit": "#44AA99",
    "flbt": "#AA4499",
    "flbt-matchdc": "#999933",
    "irka": "#117733",
    "vf": "#88CCEE",
    "loewner": "#DDCC77",
    # published rows (dashed): the thesis' own methods
    "AWLS": "#E69F00",
    "BR": "#882255",
    "FFPade": "#56B4E9",
}
_PALETTE = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2",
            "#7f7f7f", "#bcbd22", "#17becf"]
_PUBLISHED_DASH = (0, (5, 2))


def method_style(method: str, *, published: bool = False) -> dict:
    """Colour, line style and width of ``method``, the same in every figure.

    Published rows are dashed in the colour of the method family that produced them
    (``AWLS-low`` takes ``AWLS``'s); the ``oracle`` is thin black; the plant is drawn by the
    callers (thick black).
    """
    if method == "oracle":
        return {"color": "black", "ls": "-", "lw": 0.8}
    family = method.split("-")[0] if published and method not in _COLOURS else method
    colour = _COLOURS.get(family)
    if colour is None:
        colour = _PALETTE[zlib.crc32(method.encode()) % len(_PALETTE)]
    return {"color": colour, "ls": _PUBLISHED_DASH if published else "-", "lw": 1.5}


@dataclass(frozen=True)
class Shown:
    """One model in a figure: its label, the method whose style it takes, and its score."""

    label: str
    method: str
    system: ct.LTI
    kind: str = "live"  # "live", "oracle" or "published"
    ser_f_db: float = math.nan

    @property
    def style(self) -> dict:
        return method_style(self.method, published=self.kind == "published")


def select_shown(models: Sequence[Shown], *, best: int = 3) -> list[Shown]:
    """The models of :func:`case_figure`: the oracle, the ``best`` live models by SER_f (finite
    scores only), and the published AWLS and B-R rows, in that order (at most six)."""
    oracle = [m for m in models if m.kind == "oracle"][:1]
    live = sorted((m for m in models if m.kind == "live" and math.isfinite(m.ser_f_db)),
                  key=lambda m: -m.ser_f_db)[:best]
    pub = [m for m in models if m.kind == "published"]
    awls = [m for m in pub if m.method.startswith("AWLS")][:1]
    br = [m for m in pub if m.method == "BR"][:1]
    return oracle + live + awls + br


def _db(h: np.ndarray) -> np.ndarray:
    return 20 * np.log10(np.maximum(np.abs(h), 1e-300))


def _phase(h: np.ndarray, ref0: float | None) -> np.ndarray:
    """Unwrapped phase in degrees, shifted by whole turns to start nearest ``ref0``."""
    ph = np.degrees(np.unwrap(np.angle(h)))
    if ref0 is not None and ph.size:
        ph = ph - 360.0 * np.round((ph[0] - ref0) / 360.0)
    return ph


def _log_axis(ax) -> None:
    """Readable frequency ticks on a log axis: 1-2-5 steps written as plain numbers (the
    default labels the minor ticks of a short band with overlapping powers of ten)."""
    ax.xaxis.set_major_locator(ticker.LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
    ax.xaxis.set_major_formatter(ticker.FuncFormatter(lambda v, _: f"{v:g}"))
    ax.xaxis.set_minor_formatter(ticker.NullFormatter())


def _legend_label(m: Shown) -> str:
    score = f"  {m.ser_f_db:.1f} dB" if math.isfinite(m.ser_f_db) else ""
    return f"{m.label}{score}"


def case_figure(
    case: Case,
    band: Band,
    models: Sequence[Shown],
    path: str | Path,
    *,
    hankel_sigma: float | None = None,
    select: bool = True,
) -> Path:
    """Draw the plant and the selected models (see :func:`select_shown`); save a PNG.

    Parameters
    ----------
    case, band
        The case (plant, response, horizon, order) and the band of the frequency panels.
    models
        Candidates; with ``select=True`` only :func:`select_shown` of them are drawn, else all
        (the caller chose, e.g. ``morbench plot --models``).
    path
        PNG file to write (its folder must exist or is created).
    hankel_sigma
        sigma_{r+1} of the plant, drawn as a line on the error panel (Glover's lower bound on
        the H-inf error of any stable order-r model); not drawn when None.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    shown = select_shown(models) if select else list(models)
    w = np.logspace(math.log10(band.w1), math.log10(band.w2), 400)
    t = time_grid(case.horizon, 1001)
    fig, axes = plt.subplots(2, 2, figsize=(11, 8.6))
    (ax_db, ax_ph), (ax_err, ax_t) = axes
    h0 = frequency_response(case.plant, w)
    ph0 = _phase(h0, None)
    y0 = time_response(case.plant, case.response, t)
    plant_style = {"color": "black", "lw": 2.6, "alpha": 0.35}
    ax_db.semilogx(w, _db(h0), label="plant", **plant_style)
    ax_ph.semilogx(w, ph0, **plant_style)
    ax_t.plot(t, y0, **plant_style)
    span = float(np.ptp(y0)) or max(float(np.max(np.abs(y0))), 1.0)
    lo, hi = float(y0.min()) - 0.25 * span, float(y0.max()) + 0.25 * span
    off_scale = []
    for m in shown:
        st = m.style
        h = frequency_response(m.system, w)
        ax_db.semilogx(w, _db(h), label=_legend_label(m), **st)
        ax_ph.semilogx(w, _phase(h, float(ph0[0])), **st)
        ax_err.semilogx(w, _db(h0 - h), **st)
        y = time_response(m.system, case.response, t)
        if not np.all(np.isfinite(y)) or y.min() < lo or y.max() > hi:
            off_scale.append(m.label)
        ax_t.plot(t, np.clip(np.nan_to_num(y, nan=hi, posinf=hi, neginf=lo), lo - span, hi + span),
                  **st)
    if hankel_sigma is not None and hankel_sigma > 0 and math.isfinite(hankel_sigma):
        ax_err.axhline(20 * math.log10(hankel_sigma), color="0.3", ls=":", lw=1.2,
                       label=f"sigma_{case.order + 1} = {hankel_sigma:.3g} (Hankel bound)")
        ax_err.legend(loc="lower left", bbox_to_anchor=(0.0, 1.0), fontsize=8, frameon=False)
    ax_t.set_ylim(lo, hi)
    if off_scale:
        ax_t.set_title("off scale: " + ", ".join(off_scale), fontsize=8, color="0.25", loc="left")
    ax_db.set_ylabel("magnitude |G| (dB)")
    ax_ph.set_ylabel("phase (deg)")
    ax_err.set_ylabel("error |G - G_r| (dB)")
    for ax in (ax_db, ax_ph, ax_err):
        _log_axis(ax)
        ax.set_xlabel("frequency (rad/s)")
        ax.grid(True, which="both", alpha=0.3)
    ax_t.set_xlabel("time (s)")
    ax_t.set_ylabel(f"{case.response} response")
    ax_t.grid(True, alpha=0.3)
    handles, labels = ax_db.get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=min(4, len(labels)), fontsize=9,
               frameon=False, title="SER_f in the band (published: dashed; oracle: reference)",
               title_fontsize=8)
    fig.suptitle(
        f"{case.name}: {case.title}\nband {band.name} = [{band.w1:.4g}, {band.w2:.4g}] rad/s, "
        f"order {case.order}"
    )
    n_rows = math.ceil(len(labels) / 4)
    fig.tight_layout(rect=(0, 0.045 + 0.03 * n_rows, 1, 1))
    with atomic_output(path) as tmp:  # a failed write leaves no half-written PNG
        fig.savefig(tmp, format="png", dpi=90, metadata={"Software": None})
    plt.close(fig)
    return path


def all_models_figure(
    case: Case, band: Band, models: Sequence[Shown], path: str | Path, *, ncols: int = 4
) -> Path:
    """Every model in its own magnitude panel (plant, model, error ``|G - G_r|``), best SER_f
    first; save a PNG."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    # best first; unscored (NaN) last
    models = sorted(models, key=lambda m: -m.ser_f_db if math.isfinite(m.ser_f_db) else math.inf)
    w = np.logspace(math.log10(band.w1), math.log10(band.w2), 300)
    h0 = frequency_response(case.plant, w)
    n = max(len(models), 1)
    nrows = math.ceil(n / ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(3.2 * ncols, 2.6 * nrows + 0.8),
                             squeeze=False, sharex=True)
    top = float(np.max(_db(h0)))
    for ax, m in zip(axes.flat, models, strict=False):
        h = frequency_response(m.system, w)
        ax.semilogx(w, _db(h0), color="black", lw=2.2, alpha=0.35)
        ax.semilogx(w, _db(h), **m.style)
        ax.semilogx(w, _db(h0 - h), color=m.style["color"], lw=0.8, ls=":")
        score = f": {m.ser_f_db:.1f} dB" if math.isfinite(m.ser_f_db) else ""
        ax.set_title(f"{m.label}{score}", fontsize=9)
        ax.set_ylim(top - 80, top + 15)
        ax.set_xlabel("frequency (rad/s)", fontsize=8)
        ax.set_ylabel("dB", fontsize=8)
        ax.tick_params(labelsize=7)
        _log_axis(ax)
        ax.grid(True, which="both", alpha=0.3)
    for ax in list(axes.flat)[len(models):]:
        ax.set_visible(False)
    fig.suptitle(
        f"{case.name}, band {band.name} = [{band.w1:.4g}, {band.w2:.4g}] rad/s: every model\n"
        "grey: plant |G|; solid/dashed: model |G_r| (dashed: published); dotted: |G - G_r|",
        fontsize=10,
    )
    fig.tight_layout()
    with atomic_output(path) as tmp:
        fig.savefig(tmp, format="png", dpi=80, metadata={"Software": None})
    plt.close(fig)
    return path


def plot_models(case: Case, models: dict[str, ct.LTI], band: Band, path: str | Path) -> Path:
    """Every model of ``models`` (label -> system) in one :func:`case_figure` (no selection)."""
    shown = [Shown(label, label.split(" ")[0], sys, kind="live") for label, sys in models.items()]
    return case_figure(case, band, shown, path, select=False)


def shown_from_rows(case: Case, band_name: str, rows, models: dict) -> list[Shown]:
    """:class:`Shown` entries of one case-band from result rows (a DataFrame of
    :func:`morbench.reduction.harness.run_grid` rows) and the reduced systems keyed
    ``(case, reducer, band_name)``: published rows (of that band, or every one for ``full``),
    then each live model that was computed."""
    out = []
    sub = rows[(rows["case"] == case.name) & (rows["band_name"] == band_name)]
    score = {(r["kind"], r["model"]): r["ser_f_db"] for _, r in sub.iterrows()}
    for m in case.published.values():
        if band_name == "full" or m.band in (None, band_name):
            out.append(Shown(f"{m.name} ({m.eq})", m.name, m.system, kind="published",
                             ser_f_db=float(score.get(("published", m.name), math.nan))))
    for (cname, reducer, bname), system in sorted(models.items()):
        if cname == case.name and bname == band_name:
            out.append(Shown(reducer, reducer, system,
                             kind="oracle" if reducer == "oracle" else "live",
                             ser_f_db=float(score.get(("computed", reducer), math.nan))))
    return out


def write_case_figures(
    case: Case, band: Band, models: Sequence[Shown], folder: str | Path,
    *, hankel_sigma: float | None = None,
) -> list[Path]:
    """``CASE-BAND.png`` (:func:`case_figure`) and ``CASE-BAND-all.png``
    (:func:`all_models_figure`) in ``folder``."""
    folder = Path(folder)
    stem = f"{case.name}-{band.name}"
    return [
        case_figure(case, band, models, folder / f"{stem}.png", hankel_sigma=hankel_sigma),
        all_models_figure(case, band, models, folder / f"{stem}-all.png"),
    ]


def figures_from_rows(case: Case, band_name: str, rows, models: dict,
                      folder: str | Path) -> list[Path]:
    """:func:`write_case_figures` of one case-band of a results grid (rows and reduced
    systems as :func:`shown_from_rows` takes them; sigma_{r+1} from the ``hankel_bound``
    column)."""
    bound = [float(v) for v in rows["hankel_bound"] if isinstance(v, float) and math.isfinite(v)]
    return write_case_figures(case, case.band(band_name),
                              shown_from_rows(case, band_name, rows, models), folder,
                              hankel_sigma=bound[0] if bound else None)
