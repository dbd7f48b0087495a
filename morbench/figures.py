"""Figures like the thesis' Figs. 3.1-3.20: magnitude (log and linear), phase, time response."""

from __future__ import annotations

import math
from pathlib import Path

import control as ct
import matplotlib

matplotlib.use("Agg")  # figures are files; never needs a screen
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .bands import Band  # noqa: E402
from .cases import Case  # noqa: E402
from .score import frequency_response, time_grid, time_response  # noqa: E402

__all__ = ["plot_models"]


def plot_models(case: Case, models: dict[str, ct.LTI], band: Band, path: str | Path) -> Path:
    """Draw the plant and every model over ``band`` and the case's time horizon; save a PNG.

    Panels: log-scale magnitude (dB), linear-scale magnitude, phase (degrees, unwrapped) and the
    case's time response (step, or impulse for H6) over [0, T_s].
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    w = np.logspace(math.log10(band.w1), math.log10(band.w2), 400)
    t = time_grid(case.horizon, 1001)
    fig, axes = plt.subplots(2, 2, figsize=(11, 8))
    (ax_db, ax_lin), (ax_ph, ax_t) = axes
    everything = {"original": case.plant, **models}
    y_plant = time_response(case.plant, case.response, t)
    span = float(np.ptp(y_plant)) or 1.0
    for label, sys in everything.items():
        style = {"color": "black", "lw": 2.2} if label == "original" else {"lw": 1.2}
        h = frequency_response(sys, w)
        ax_db.semilogx(w, 20 * np.log10(np.maximum(np.abs(h), 1e-300)), label=label, **style)
        ax_lin.semilogx(w, np.abs(h), label=label, **style)
        ax_ph.semilogx(w, np.degrees(np.unwrap(np.angle(h))), label=label, **style)
        ax_t.plot(t, time_response(sys, case.response, t), label=label, **style)
    ax_db.set_ylabel("magnitude (dB)")
    ax_lin.set_ylabel("magnitude")
    ax_ph.set_ylabel("phase (deg)")
    for ax in (ax_db, ax_lin, ax_ph):
        ax.set_xlabel("frequency (rad/s)")
        ax.grid(True, which="both", alpha=0.3)
    # an unstable model's response must not squash the others out of sight
    ax_t.set_ylim(y_plant.min() - 0.5 * span, y_plant.max() + 0.5 * span)
    ax_t.set_xlabel("time (s)")
    ax_t.set_ylabel(f"{case.response} response")
    ax_t.grid(True, alpha=0.3)
    ax_db.legend(fontsize=8)
    fig.suptitle(
        f"{case.name}: {case.title}\nband {band.name} = [{band.w1:.4g}, {band.w2:.4g}] rad/s"
    )
    fig.tight_layout()
    fig.savefig(path, dpi=90, metadata={"Software": None})
    plt.close(fig)
    return path
