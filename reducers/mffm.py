"""MFFM: Pan's modulating-function frequency matching (Shen §3.1, Examples 1-2).

Two steps, as Shen describes Pan's scheme [26] ("first estimate the frequency response of the
system through a nonparametric modulating function algorithm from several I/O data pairs;
secondly, estimate the parameters of a reduced order model by minimizing a frequency matching
criterion"):

1. **Nonparametric MFT estimate** of the frequency response from K I/O records: modulating
   both signals with the order-p Fourier functions ``phi_{m,p}`` (eq. 2.4; one FFT per signal,
   :mod:`morbench.core.mft.modulation`) gives ``Y_im``, ``U_im`` at ``w_m = (m + p/2) w0``, the
   centre of ``phi_{m,p}``'s spectral lines m..m+p, for m = 0..M.  The pooled least-squares
   ratio ``H_m = sum_i conj(U_im) Y_im / sum_i |U_im|^2`` is the estimate.  The functions
   vanish with p-1 derivatives at both ends of the record, so the unknown initial and final
   states leak little; what remains is the smoothing of H over the function's bandwidth.
2. **Weighted rational fit** of those estimates over the band: Levy then Sanathanan-Koerner
   iterations (:func:`morbench.core.rational.sk_fit`), whose fixed point minimizes
   ``sum_m v_m |H_m - N/D|^2``.  Default weights ``v_m = sum_i |U_im|^2 / w_m``: the
   estimate's reliability (where the input put energy) times ``1/w_m``, which turns the
   linearly spaced lines into an equal weight per decade, the measure of the log-spaced SER_f
   grid (eq. 3.2).  ``weighting="input"`` drops the ``1/w_m``; ``"uniform"`` uses no weights.

Why these defaults (seeds 0-9, ``docs/thesis-peers.md``): with one record the fit depends on
the excitation's realization (H1 low: 22.7 dB at seed 0 but a 9.2 dB median, 3 of 10
unstable); with K = 10 records and the per-decade weight H1 low has a 26.3 dB median and every
seed gives a stable model.

Data: the case's ``[mffm]`` settings when it has them (H1, H2: Pan's own 8 s at 200 Hz) and
the band's top lies within half their Nyquist frequency (so not for the ``full`` bands), else
the same record length and rate as the AWLS reducers (the case's thesis Fs, N for a thesis
band, else derived from the band); wB from the band.  Excitation: random-phase multisines at
the modulating lines in periodic steady state (record k has phase seed ``seed * K + k``),
simulated exactly; with white-noise records (``excitation="gaussian"``) the ratio is poor
wherever U_m nearly cancels.  No stability enforcement: reported, never hidden.
Options: ``fs``, ``n_samples``, ``wb``, ``num_degree``, ``mod_order`` (p, default r),
``records`` (K, default 10), ``excitation``, ``seed``, ``iterations`` (SK, default 50),
``weighting`` (``"input-log"``, ``"input"`` or ``"uniform"``), ``output_nsr``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import control as ct
import numpy as np

from morbench.core.bands import Band
from morbench.core.errors import MorbenchError
from morbench.core.mft.modulation import modulated_derivatives, modulation_grid
from morbench.core.mft.options import DATA_OPTIONS, mft_settings
from morbench.core.mft.reduction import MAX_SIMULATED, synthesize_io
from morbench.core.plants import as_dense
from morbench.core.plugins import Option, ReducerBase
from morbench.core.rational import sk_fit
from morbench.core.signals import add_output_noise
from morbench.core.systems import check_order, check_plant, is_stable

__all__ = ["MFFM", "mft_frequency_response"]

_WEIGHTINGS = ("input", "input-log", "uniform")


def mft_frequency_response(
    t: np.ndarray, u: np.ndarray, y: np.ndarray, w0: float, M: int, mod_order: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Step 1: ``(w_m, H_m, |U_m|)`` for m = 0..M from uniformly sampled data.

    ``u`` and ``y`` are one record (1-D) or several records of the same length (2-D, one row
    per record: Shen's "several I/O data pairs").  With K records the estimate is the pooled
    least-squares ratio ``H_m = sum_i conj(U_im) Y_im / sum_i |U_im|^2`` (the "H1" estimator
    of spectral analysis) and the returned magnitude is ``sqrt(sum_i |U_im|^2)``.
    """
    u2, y2 = np.atleast_2d(u), np.atleast_2d(y)
    if u2.shape != y2.shape:
        raise MorbenchError(f"u and y must have the same shape, got {u2.shape} and {y2.shape}")
    grid = modulation_grid(u2.shape[-1], float(t[1] - t[0]), w0=w0)
    q = modulated_derivatives(np.concatenate([u2, y2]), grid, mod_order, M, max_deriv=0)
    k = u2.shape[0]
    qu, qy = q[:k, 0], q[k:, 0]
    power = np.sum(np.abs(qu) ** 2, axis=0)
    if np.any(power == 0):
        raise MorbenchError("the input has no energy at some modulating frequency; excite them")
    w = (np.arange(M + 1) + mod_order / 2.0) * grid.w0
    return w, np.sum(np.conj(qu) * qy, axis=0) / power, np.sqrt(power)


class MFFM(ReducerBase):
    """Pan's MFFM: nonparametric MFT frequency response, then a weighted rational fit."""

    name = "mffm"
    unstable_reason = (
        "Pan's frequency matching has no stability constraint; the SK fit can settle on an "
        "unstable pole"
    )
    description = "MFFM (Pan): nonparametric MFT frequency response + weighted rational fit"
    needs = "plant"
    uses_band = True
    seeded = True
    option_spec = {
        **DATA_OPTIONS,
        "records": Option("int", lo=1, hi=1000, help="I/O records pooled (default 10)"),
        "iterations": Option("int", lo=0, hi=10_000, help="SK iterations (0: Levy only)"),
        "weighting": Option("str", choices=_WEIGHTINGS),
    }

    #: the band's thesis record ([awls.<band>]) and the case's own MFFM data ([mffm])
    case_settings = ("awls", "mffm")

    def reduce(
        self,
        plant: ct.LTI,
        order: int,
        band: Band | None = None,
        settings: Mapping[str, Any] | None = None,
    ) -> ct.TransferFunction:
        plant = as_dense(plant, self.name)  # a sparse plant is densified within the limit
        check_plant(plant)
        order = check_order(plant, order)
        options = dict(settings or {})
        record = options.pop("awls", None)
        budget = options.pop("mffm", None) or {}
        nyquist_half = 0.5 * math.pi * float(budget.get("fs", 0.0))
        if budget and band is not None and band.w2 <= nyquist_half * (1 + 1e-9):
            for k, v in budget.items():  # the case's MFFM data (Pan's, for H1 and H2), when
                if k not in options:  # its Nyquist rate covers the band with margin
                    options[k] = self._case_value(k, v)
        s = mft_settings(band, record, options)
        p = int(options.pop("mod_order", None) or order)
        excitation = options.pop("excitation", "multisine")
        seed = int(options.pop("seed", 0))
        records = int(options.pop("records", 10))
        iterations = int(options.pop("iterations", 50))
        weighting = options.pop("weighting", "input-log")
        output_nsr = float(options.pop("output_nsr", 0.0))
        if records * s.n_samples > MAX_SIMULATED:
            raise MorbenchError(
                f"{records} records of {s.n_samples} samples exceed the {MAX_SIMULATED} samples "
                "the pooled data may hold; lower records or n_samples"
            )
        us, ys = [], []
        for k in range(records):  # record k of seed `seed`: excitation seed seed*records + k
            t, u, y = synthesize_io(plant, s, p, excitation, seed * records + k, "foh", None, 8)
            us.append(u)
            ys.append(add_output_noise(y, output_nsr, seed * records + k))
        u, y = np.vstack(us), np.vstack(ys)
        w, h, mag_u = mft_frequency_response(t, u, y, s.w0, s.M, p)
        lo, hi = (band.w1, band.w2) if band is not None else (w[0], w[-1])
        keep = (w >= lo * (1 - 1e-9)) & (w <= hi * (1 + 1e-9))
        m = order - 1 if s.num_degree is None else int(s.num_degree)
        if keep.sum() < order + m + 1:
            raise MorbenchError(
                f"only {int(keep.sum())} modulating frequencies fall in the band; "
                "lower w0 (more samples) or widen the band"
            )
        weights = {
            "input": mag_u[keep] ** 2,
            "input-log": mag_u[keep] ** 2 / w[keep],
            "uniform": None,
        }[weighting]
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
            "records": records,
            "nodes": int(keep.sum()),
            "weighting": weighting,
            "stable": is_stable(model),
            "origin": s.origin,
            **info,
        }
        return model

    def _case_value(self, key: str, value: Any) -> Any:
        """A value of the case's ``[mffm]`` table, checked like the option of that name."""
        if key not in self.option_spec:
            raise MorbenchError(
                f"the case's [mffm] table has '{key}', which is not an mffm option; its options: "
                f"{', '.join(sorted(self.option_spec))}"
            )
        return self.option_spec[key].check(key, value)
