"""Sigma plots of the SLICOT collection: the largest singular value of ``G - G_r`` over
frequency, every reduced model of one case and order in one panel.

One PNG per case and order (``results/figures/slicot-<case>-r<order>.png``), written by
:func:`morbench.report.slicot.write_slicot` and linked from ``results/slicot.md``.  The curve
is ``sigma_max(G(jw) - G_r(jw))`` on 400 log-spaced points over the case's ``full`` band (for a
1 x 1 case ``|G - G_r|``); the plant's own ``sigma_max(G(jw))`` (grey) and the Hankel lower
bound ``sigma_{r+1}`` (dotted: no stable order-r model has a smaller H-inf error) frame it.
A band-aware reducer has one curve per band it was reduced for (``flbt [dominant]``, drawn
dash-dotted); an unstable model is drawn dashed (its H-inf error is infinite; the curve is
its response on the axis).  A method keeps its colour of
:func:`morbench.report.figures.method_style`.  The bytes are deterministic (no software tag,
fixed size).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")  # figures are files; never needs a screen
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from morbench.core.mimo_score import mimo_response  # noqa: E402
from morbench.core.paths import atomic_output  # noqa: E402
from morbench.core.systems import poles  # noqa: E402
from morbench.report.figures import method_style  # noqa: E402

__all__ = ["N_POINTS", "error_sigma", "figure_name", "sigma_figure"]

#: frequency points of a sigma plot (log-spaced over the case's full band)
N_POINTS = 400


def figure_name(case: str, order: int) -> str:
    """The file name of the sigma plot of ``case`` at ``order``."""
    return f"slicot-{case}-r{order}.png"


def error_sigma(h0: np.ndarray, model: Any, w: np.ndarray) -> np.ndarray:
    """``sigma_max(H0(jw) - G_r(jw))`` per frequency; ``h0`` is the plant's ``(len(w), p, m)``
    response on ``w``."""
    e = h0 - mimo_response(model, w)
    return np.linalg.norm(e, ord=2, axis=(1, 2))


def sigma_figure(path: str | Path, title: str, w: np.ndarray, h0: np.ndarray,
                 models: Mapping[str, Any], sigma_next: float) -> Path:
    """Write one sigma plot: ``models`` maps a label (``"bt"``, ``"flbt [dominant]"``) to a
    reduced model; ``sigma_next`` is ``sigma_{r+1}``.  Returns the path written."""
    fig, ax = plt.subplots(figsize=(8.0, 5.0))
    ax.loglog(w, np.linalg.norm(h0, ord=2, axis=(1, 2)), color="0.75", lw=2.5,
              label="plant sigma_max(G)")
    for label in sorted(models):
        model = models[label]
        style = method_style(label.split(" ")[0])
        unstable = bool(np.any(poles(model).real >= 0))
        s = np.maximum(error_sigma(h0, model, w), np.finfo(float).tiny)
        ls = "--" if unstable else ("-." if label.endswith("[dominant]") else "-")
        ax.loglog(w, s, lw=style["lw"], ls=ls, color=style["color"],
                  label=label + (" (unstable)" if unstable else ""))
    ax.axhline(sigma_next, color="black", ls=":", lw=1.0, label="sigma_{r+1}")
    ax.set_xlabel("frequency (rad/s)")
    ax.set_ylabel("sigma_max(G - G_r)")
    ax.set_title(title)
    ax.grid(True, which="major", alpha=0.3)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, frameon=False)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_output(path) as tmp:
        fig.savefig(tmp, format="png", dpi=80, metadata={"Software": None})
    plt.close(fig)
    return path
