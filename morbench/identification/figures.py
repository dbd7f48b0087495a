"""Figures like Shen's Figs. 2.2-2.3: normalized bias (eq. 2.125) and normalized STD
(eq. 2.126) against NSR, one line per identifier, one panel pair per parameter."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # figures are files; never needs a screen
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

__all__ = ["plot_bias_std"]


def plot_bias_std(df: pd.DataFrame, path: str | Path, title: str = "") -> Path:
    """Normalized bias ``|mean - true| / |true|`` and STD ``sigma / |mean|`` (percent) against
    the noise level, log scale; saved as PNG at ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    params = list(dict.fromkeys(df["param"]))
    fig, axes = plt.subplots(2, len(params), figsize=(3.6 * len(params), 6.0), squeeze=False)
    for j, pn in enumerate(params):
        sub = df[df["param"] == pn]
        for (ident, settings), g in sub.groupby(["identifier", "settings"], sort=True):
            g = g.sort_values("level")
            label = f"{ident} ({settings})"
            bias = 100 * np.abs(g["mean"] - g["true"]) / np.abs(g["true"])
            std = 100 * np.sqrt(g["var"]) / np.abs(g["mean"])
            axes[0, j].plot(g["level"], bias, marker="o", label=label)
            axes[1, j].plot(g["level"], std, marker="o", label=label)
        crlb = sub.drop_duplicates("level").sort_values("level")
        axes[1, j].plot(crlb["level"], 100 * np.sqrt(crlb["crlb"]) / np.abs(crlb["true"]),
                        "k--", label="CRLB")
        axes[0, j].set_title(f"{pn}: normalized bias (%)")
        axes[1, j].set_title(f"{pn}: normalized STD (%)")
        axes[0, j].set_ylabel("|bias| / |true| (%)")
        axes[1, j].set_ylabel("STD / |mean| (%)")
        for ax in axes[:, j]:
            ax.set_yscale("log")
            ax.set_xlabel("NSR (%)")
            ax.grid(True, which="both", alpha=0.3)
    axes[1, -1].legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0),
                       borderaxespad=0.0)  # outside the data
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path
