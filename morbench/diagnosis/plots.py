"""Figures of a compare result (matplotlib, Agg backend)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from morbench.core.errors import MorbenchError
from morbench.core.paths import atomic_output

if TYPE_CHECKING:
    from .compare_result import CompareResult


def compare_figures(res: CompareResult, folder: Path) -> list[Path]:
    """overlay, residual, band SER bars, residual spectrum over the noise floor, correlations."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    _check_folder(folder)
    s = res.summary
    t, y, yh, e = res.data.t, res.data.y[:, 0], res.yhat[:, 0], res.residual[:, 0]
    files = []

    def done(fig, name):
        p = folder / name
        fig.tight_layout()
        with atomic_output(p, option="--plot") as tmp:  # no half-written PNG
            fig.savefig(tmp, format="png", dpi=90, bbox_inches="tight")  # legends outside kept
        plt.close(fig)
        files.append(p)

    done(_overlay(plt, t, y, yh, s), "overlay.png")
    done(_residual(plt, t, e), "residual.png")
    done(_bands(plt, s), "bands.png")
    done(_spectrum(plt, res.spectra), "spectrum.png")
    done(_correlations(plt, s), "correlations.png")
    return files


def _check_folder(folder: Path) -> None:
    """A folder for the figures: made if missing (its parent must exist), never a file."""
    if folder.exists() and not folder.is_dir():
        raise MorbenchError(f"--plot {folder} is a file; give a folder for the figures")
    if not folder.parent.exists():
        raise MorbenchError(
            f"--plot {folder}: the folder {folder.parent} does not exist; create it first"
        )
    try:
        folder.mkdir(exist_ok=True)
    except OSError as e:
        raise MorbenchError(f"cannot create the plot folder {folder}: {e.strerror}") from None


def _legend_outside(ax) -> None:  # right of the axes, never over the data
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0, fontsize=8,
              frameon=False)


def _overlay(plt, t, y, yh, s: dict[str, Any]):
    """The measured and the model's output."""
    fig, ax = plt.subplots(figsize=(8, 3))
    ax.plot(t, y, lw=0.8, label="measured")
    ax.plot(t, yh, lw=0.8, label=f"model (fit {s['fit_percent']:.1f} %)")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("output y")
    _legend_outside(ax)
    ax.set_title(f"SER {s['ser_db']:.1f} dB")
    return fig


def _residual(plt, t, e):
    """The residual against time."""
    fig, ax = plt.subplots(figsize=(8, 2.5))
    ax.plot(t, e, lw=0.6, color="C3")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("residual")
    return fig


def _bands(plt, s: dict[str, Any]):
    """The SER per band (red: failing) against the noise ceiling."""
    fig, ax = plt.subplots(figsize=(8, 3))
    labels = [f"{b['band'][0]:.3g}-{b['band'][1]:.3g}" for b in s["bands"]]
    vals = [b["ser_db"] if b["ser_db"] is not None else np.nan for b in s["bands"]]
    ceil = [b["noise_ceiling_db"] if b["noise_ceiling_db"] is not None else np.nan
            for b in s["bands"]]
    cols = ["C3" if b["failing"] else "C0" for b in s["bands"]]
    x = np.arange(len(vals))
    ax.bar(x, vals, color=cols)
    ax.plot(x, ceil, "k_", ms=20, label="noise ceiling")
    ax.set_xticks(x, labels, rotation=30, fontsize=7)
    ax.set_ylabel("SER [dB]")
    ax.set_xlabel("band [rad/s] (red: failing)")
    _legend_outside(ax)
    return fig


def _spectrum(plt, sp: dict[str, Any]):
    """The output's, the residual's and the noise floor's spectra."""
    fig, ax = plt.subplots(figsize=(8, 3))
    ok = sp["w"] > 0
    ax.loglog(sp["w"][ok], sp["output_psd"][ok], lw=0.8, label="output")
    ax.loglog(sp["w"][ok], sp["residual_psd"][ok], lw=0.8, label="residual")
    ax.loglog(sp["w"][ok], sp["noise_psd"][ok], lw=0.8, ls="--", label="noise floor")
    ax.set_xlabel("w [rad/s]")
    ax.set_ylabel("power spectral density")
    _legend_outside(ax)
    return fig


def _correlations(plt, s: dict[str, Any]):
    """The residual's autocorrelation and its cross-correlation with the input (99 % bounds)."""
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(8, 3))
    wh, ind = s["whiteness"], s["independence"]
    a1.stem(np.arange(1, wh["lags"] + 1), wh["autocorrelation"])
    a1.axhline(wh["bound_99"], color="k", ls="--")
    a1.axhline(-wh["bound_99"], color="k", ls="--")
    a1.set_title(f"residual autocorrelation (Ljung-Box p = {wh['p_value']:.2g})", fontsize=8)
    a1.set_xlabel("lag [samples]")
    a1.set_ylabel("autocorrelation (dashed: 99 % bound)", fontsize=8)
    a2.stem(ind["lags"], ind["cross_correlation"])
    a2.axhline(ind["bound_99"], color="k", ls="--")
    a2.axhline(-ind["bound_99"], color="k", ls="--")
    a2.set_title("residual-input cross-correlation", fontsize=8)
    a2.set_xlabel("lag [samples]")
    a2.set_ylabel("cross-correlation", fontsize=8)
    return fig
