"""What diagnose, iterate and the long-record ranking share: the starting values a model's
effects give a refit, the refit of a model under another hold, the per-band SER of a residual."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .model import Model
from .oefit import FitResult, fit

__all__ = ["band_sers", "existing_starts", "merge_starts", "refit_under"]


def band_sers(y: np.ndarray, e: np.ndarray, dt: float, bands) -> list[dict[str, Any]]:
    """The SER (dB) of the residual ``e`` in each band ``(w1, w2)`` (rad/s) of ``y``'s spectrum
    (None where the band holds no output power)."""
    N = y.size
    w = 2 * math.pi * np.fft.rfftfreq(N, dt)
    # y and e normalised separately (tiny or huge data neither underflow nor overflow)
    sy = float(np.max(np.abs(y - y.mean()))) or 1.0
    se = float(np.max(np.abs(e - e.mean())))
    se = se if math.isfinite(se) and se > 0 else sy
    Y = np.abs(np.fft.rfft((y - y.mean()) / sy)) ** 2
    E = np.abs(np.fft.rfft((e - e.mean()) / se)) ** 2
    out = []
    for w1, w2 in bands:
        sel = (w >= w1) & (w < w2)
        s = None
        if sel.any() and Y[sel].sum() > 0:
            s = 10 * (math.log10(Y[sel].sum()) - math.log10(max(E[sel].sum(), 1e-300))) \
                + 20 * math.log10(sy / se)
        out.append({"band": [w1, w2], "ser_db": s})
    return out


def existing_starts(model: Model) -> dict[str, dict[str, float]]:
    """The parameters of ``model``'s effects, by kind: the starting values of a refit."""
    return {e.kind: dict(e.params) for e in model.effects}


def merge_starts(a: dict, b: dict) -> dict:
    """Starting values ``a`` updated by ``b``, kind by kind (copies)."""
    out = {k: dict(v) for k, v in a.items()}
    for k, v in b.items():
        out.setdefault(k, {}).update(v)
    return out


def refit_under(best: FitResult, u, y, dt, hold: str, max_nfev: int) -> FitResult:
    """``best`` refitted under another hold (delay started from tau and tau -/+ dt/2)."""
    m = best.model
    if m.nonlinear_state:
        st = [{**existing_starts(m), "x0": best.x0 or (float(y[0]), float((y[1] - y[0]) / dt))}]
        return fit(u, y, dt, m.with_effects([]), m.kinds, starts=st, max_nfev=max_nfev,
                   label=best.model.label, hold=hold)
    st = existing_starts(m)
    starts = [st]
    if "delay" in st:
        tau = st["delay"]["tau"]
        shift = dt / 2 if hold == "foh" else -dt / 2
        starts.append(merge_starts(st, {"delay": {"tau": max(0.0, tau + shift)}}))
    return fit(u, y, dt, m.with_effects(m.effects), m.kinds, starts=starts, max_nfev=max_nfev,
               label=best.model.label, hold=hold)
