"""MFFM: Pan's modulating-function frequency matching (Shen §3.1, Examples 1-2).

Two steps, as Shen describes Pan's scheme [26]:

1. **Nonparametric MFT estimate** of the frequency response from I/O data: modulating both
   signals with the order-p Fourier functions ``phi_{m,p}`` (eq. 2.4; one FFT per signal,
   :mod:`morbench.mft.modulation`) gives ``H(j w_m) ~ Y_m / U_m`` at ``w_m = (m + p/2) w0``,
   the centre of ``phi_{m,p}``'s spectral lines m..m+p, for m = 0..M.  The functions vanish
   with p-1 derivatives at both ends of the record, so the unknown initial and final states
   leak little; what remains is the smoothing of H over the function's bandwidth.
2. **Weighted rational fit** of those estimates over the band: Levy then Sanathanan-Koerner
   iterations (:func:`morbench.rational.sk_fit`) with sample weights ``|U_m|^2`` (the
   estimate's reliability: where the input put energy).

Data: the case's ``[mffm]`` settings when it has them (H1, H2: Pan's own 8 s at 200 Hz), else
the same record length and rate as the AWLS reducers (the case's thesis Fs, N for a thesis
band, else derived from the band); wB from the band.  Excitation: a random-phase multisine at
the modulating lines in periodic steady state (seed 0), simulated exactly: the nonparametric
step needs energy at every line, and with one white-noise record the ratio Y_m/U_m is poor
wherever U_m nearly cancels (H1 low: 9 dB with Gaussian input against 25 dB with the
multisine).  No stability enforcement: reported, never hidden.
Options: ``fs``, ``n_samples``, ``wb``, ``num_degree``, ``mod_order`` (p, default r),
``excitation``, ``seed``, ``iterations`` (SK, default 50), ``weighting`` (``"input"`` or
``"uniform"``).
"""

from __future__ import annotations

import math
from typing import Any

import control as ct
import numpy as np
from morbench_reducers.awls import resolve_settings

from morbench.bands import Band
from morbench.errors import MorbenchError
from morbench.mft.modulation import modulated_derivatives, modulation_grid
from morbench.mft.reduction import synthesize_io
from morbench.plugins import ReducerBase
from morbench.rational import sk_fit
from morbench.signals import add_output_noise
from morbench.systems import check_order, check_plant, is_stable

__all__ = ["MFFM", "mft_frequency_response"]


def mft_frequency_response(
    t: np.ndarray, u: np.ndarray, y: np.ndarray, w0: float, M: int, mod_order: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Step 1: ``(w_m, H_m, |U_m|)`` for m = 0..M from uniformly sampled data."""
    grid = modulation_grid(t.size, float(t[1] - t[0]), w0=w0)
    q = modulated_derivatives(np.vstack([u, y]), grid, mod_order, M, max_deriv=0)
    qu, qy = q[0, 0], q[1, 0]
    if np.any(qu == 0):
        raise MorbenchError("the input has no energy at some modulating frequency; excite them")
    w = (np.arange(M + 1) + mod_order / 2.0) * grid.w0
    return w, qy / qu, np.abs(qu)


class MFFM(ReducerBase):
    """Pan's MFFM: nonparametric MFT frequency response, then a weighted rational fit."""

    name = "mffm"
    description = "MFFM (Pan): nonparametric MFT frequency response + weighted rational fit"
    needs = "plant"
    uses_band = True
    seeded = True

    def reduce(
        self,
        plant: ct.LTI,
        order: int,
        *,
        band: Band | None = None,
        case: Any = None,
        **options: Any,
    ) -> ct.TransferFunction:
        check_plant(plant)
        order = check_order(plant, order)
        options = dict(options)
        band = band if band is not None else (case.band() if case is not None else None)
        budget = (getattr(case, "method_settings", {}) or {}).get("mffm", {})
        nyquist_half = 0.5 * math.pi * float(budget.get("fs", 0.0))
        if budget and band is not None and band.w2 <= nyquist_half * (1 + 1e-9):
            for k, v in budget.items():  # the case's MFFM data (Pan's, for H1 and H2), when
                options.setdefault(k, v)  # its Nyquist rate covers the band with margin
        s = resolve_settings(band, case, options)
        p = int(options.pop("mod_order", order))
        excitation = options.pop("excitation", "multisine")
        seed = int(options.pop("seed", 0))
        iterations = int(options.pop("iterations", 50))
        weighting = options.pop("weighting", "input")
        output_nsr = float(options.pop("output_nsr", 0.0))
        self.reject_options(options)
        if weighting not in ("input", "uniform"):
            raise MorbenchError(f"weighting must be 'input' or 'uniform', got '{weighting}'")
        t, u, y = synthesize_io(plant, s, p, excitation, seed, "foh", None, 8)
        y = add_output_noise(y, output_nsr, seed)
        w, h, mag_u = mft_frequency_response(t, u, y, s.w0, s.M, p)
        lo, hi = (band.w1, band.w2) if band is not None else (w[0], w[-1])
        keep = (w >= lo * (1 - 1e-9)) & (w <= hi * (1 + 1e-9))
        m = order - 1 if s.num_degree is None else int(s.num_degree)
        if keep.sum() < order + m + 1:
            raise MorbenchError(
                f"only {int(keep.sum())} modulating frequencies fall in the band; "
                "lower w0 (more samples) or widen the band"
            )
        weights = mag_u[keep] ** 2 if weighting == "input" else None
        num, den, info = sk_fit(
            w[keep], h[keep], order, m, sample_weight=weights, iterations=iterations
        )
        model = ct.tf(num, den)
        model.info = {
            "method": "mffm",
            "fs": s.fs,
            "n_samples": s.n_samples,
            "w0": s.w0,
            "M": s.M,
            "mod_order": p,
            "nodes": int(keep.sum()),
            "weighting": weighting,
            "stable": is_stable(model),
            "origin": s.origin,
            **info,
        }
        return model
