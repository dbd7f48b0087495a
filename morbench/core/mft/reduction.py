"""Model reduction by AWLS/MFT (Shen §3.2): synthesize data from a plant, then estimate.

Three data sources, one estimator (:func:`morbench.core.mft.estimate.mft_estimate`):

* ``source="io"`` with ``excitation="gaussian"`` (the thesis' default): a seeded white Gaussian
  sequence of N + 1 samples at Fs drives the plant from rest; the output is simulated exactly
  (FOH by default, see :func:`morbench.core.signals.simulate`);
* ``source="io"`` with ``excitation="multisine"`` / ``"lowcrest"``: unit lines at the modulating
  frequencies k w0 (k = 1..M+p) with random or Schroeder phases, simulated exactly over
  ``settle`` periods before the recorded one so that the record is in periodic steady state;
* ``source="freq"`` (the Bode-data path of Shen §3.4): the same multisine's steady state built
  from frequency-response samples H(j k w0) alone (:func:`morbench.core.signals.periodic_response`),
  no simulation.  :func:`fit_frequency_samples` takes user-supplied samples (w, H).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import control as ct
import numpy as np

from morbench.core.errors import MorbenchError
from morbench.core.mft.estimate import MFTResult, mft_estimate
from morbench.core.recordgrid import RecordGrid
from morbench.core.signals import (
    add_output_noise,
    gaussian,
    multisine_phases,
    periodic_multisine,
    periodic_response,
    simulate,
    time_vector,
)
from morbench.core.systems import check_plant, poles
from morbench.core.threads import single_threaded_blas

__all__ = [
    "MFTSettings",
    "estimate_from_lines",
    "fit_frequency_samples",
    "reduce_plant",
    "settings_for_band",
    "synthesize_io",
]

#: Cap on M for bands without thesis settings (equations grow with M).
MAX_DERIVED_M = 400


@dataclass(frozen=True)
class MFTSettings(RecordGrid):
    """Fs (Hz), N, modulating bandwidth wB (rad/s) and numerator degree; w0 = 2 pi Fs / N
    and M = floor(wB / w0) (:class:`morbench.core.recordgrid.RecordGrid`)."""

    fs: float
    n_samples: int
    wb: float
    num_degree: int | None = None
    origin: str = "explicit"


def settings_for_band(
    w1: float, w2: float, *, max_m: int = MAX_DERIVED_M, oversample: float = 4.0
) -> MFTSettings:
    """Settings for a band the thesis did not cover: w0 = w1 (or w2 / max_m), wB = w2.

    The Nyquist frequency is ``oversample * wB`` and N = 2 pi Fs / w0 rounded up to even.
    """
    w0 = max(w1, w2 / max_m)
    fs = oversample * w2 / math.pi
    n = int(math.ceil(2 * math.pi * fs / w0 / 2.0) * 2)
    fs = n * w0 / (2 * math.pi)  # so that w0 is exactly the band's lower edge
    return MFTSettings(fs=fs, n_samples=n, wb=w2, origin="derived from band")


#: Most samples a synthesized record (with its settling periods and fine grid) may have.
MAX_SIMULATED = 20_000_000


def slowest_pole(plant: ct.LTI) -> float:
    """The smallest ``|Re p|`` of the plant's poles (rad/s)."""
    return float(np.min(np.abs(np.real(poles(plant)))))


def synthesize_io(
    plant: ct.LTI,
    s: MFTSettings,
    p: int,
    excitation: str,
    seed: int,
    discretization: str,
    settle: int | None,
    oversample: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The record (t, u, y) of ``excitation`` through ``plant`` at the settings' Fs and N."""
    t = time_vector(s.fs, s.n_samples)
    if s.n_samples > MAX_SIMULATED:
        raise MorbenchError(
            f"n_samples = {s.n_samples} is above the {MAX_SIMULATED} samples a synthesized record "
            "may have; lower n_samples (or fs)"
        )
    if excitation == "gaussian":
        u = gaussian(t.size, seed)
        return t, u, simulate(plant, t, u, method=discretization)
    if excitation in ("multisine", "lowcrest"):
        lines = np.arange(1, s.M + p + 1)
        ph = multisine_phases(
            lines.size, "schroeder" if excitation == "lowcrest" else "random", seed
        )
        # The multisine is known between samples: simulate on a grid `oversample` times finer
        # so that the hold's interpolation error does not enter the data, then decimate.
        if settle is None:  # transient below e^-10 of its start: 10 slowest time constants
            settle = max(1, math.ceil(10.0 / (slowest_pole(plant) * s.n_samples / s.fs)))
        q = int(oversample)
        total = s.n_samples * (settle + 1) * q
        if total > MAX_SIMULATED:
            raise MorbenchError(
                f"the multisine needs {settle} record periods of {s.n_samples / s.fs:.3g} s to "
                f"settle (slowest pole {slowest_pole(plant):.3g} rad/s) on a {q}x grid: "
                f"{total:.3g} samples, above {MAX_SIMULATED}; raise the band's lower edge "
                "(a longer record), lower oversample, or use excitation='gaussian'"
            )
        fine = time_vector(s.fs * q, total)
        u = periodic_multisine(s.n_samples * q, settle + 1, lines, ph)
        y = simulate(plant, fine, u, method=discretization)
        keep = slice(s.n_samples * settle * q, None, q)
        return t, u[keep], y[keep]
    raise MorbenchError(
        f"excitation must be 'gaussian', 'multisine' or 'lowcrest', got '{excitation}'"
    )


def _freq_data(
    response: np.ndarray, s: MFTSettings, lines: np.ndarray, excitation: str, seed: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    ph = multisine_phases(lines.size, "schroeder" if excitation == "lowcrest" else "random", seed)
    u, y = periodic_response(response, lines, ph, s.n_samples)
    return time_vector(s.fs, s.n_samples), u, y


def reduce_plant(
    plant: ct.LTI,
    order: int,
    settings: MFTSettings,
    *,
    method: str = "awls",
    source: str = "io",
    excitation: str = "gaussian",
    seed: int = 0,
    discretization: str = "foh",
    settle: int | None = None,
    oversample: int = 8,
    stable: bool = True,
    output_nsr: float = 0.0,
    **estimator_options: Any,
) -> tuple[ct.TransferFunction, MFTResult]:
    """Reduce ``plant`` to ``order`` by LS/WLS/AWLS-MFT on synthesized data.

    Returns the model and the estimator's :class:`~morbench.core.mft.estimate.MFTResult`.
    ``stable=True`` (default for reduction) applies Algorithm 3.  ``output_nsr`` adds white
    output noise (percent of the output's RMS; :func:`morbench.core.signals.add_output_noise`) to
    the synthesized record, for noise sweeps.
    """
    with single_threaded_blas():
        return _reduce_plant(plant, order, settings, method=method, source=source,
                             excitation=excitation, seed=seed, discretization=discretization,
                             settle=settle, oversample=oversample, stable=stable,
                             output_nsr=output_nsr, **estimator_options)


def _reduce_plant(
    plant: ct.LTI, order: int, settings: MFTSettings, *, method: str, source: str,
    excitation: str, seed: int, discretization: str, settle: int | None, oversample: int,
    stable: bool, output_nsr: float, **estimator_options: Any,
) -> tuple[ct.TransferFunction, MFTResult]:
    check_plant(plant)
    p = int(estimator_options.get("mod_order") or order)
    if source == "io":
        t, u, y = synthesize_io(
            plant, settings, p, excitation, seed, discretization, settle, oversample
        )
    elif source == "freq":
        lines = np.arange(1, settings.M + p + 1)
        h = np.asarray(plant(1j * lines * settings.w0), dtype=complex).reshape(-1)
        t, u, y = _freq_data(h, settings, lines, excitation, seed)
    else:
        raise MorbenchError(f"source must be 'io' or 'freq', got '{source}'")
    if output_nsr:
        y = add_output_noise(y, output_nsr, seed)
    return _estimate(t, u, y, order, settings, method=method, stable=stable,
                     **estimator_options)


def _estimate(
    t: np.ndarray, u: np.ndarray, y: np.ndarray, order: int, settings: MFTSettings, *,
    method: str, stable: bool, **estimator_options: Any,
) -> tuple[ct.TransferFunction, MFTResult]:
    """The estimator at the settings' M and w0 (numerator degree from the settings)."""
    if settings.num_degree is not None:
        estimator_options.setdefault("num_degree", settings.num_degree)
    res = mft_estimate(t, u, y, order, method=method, M=settings.M, w0=settings.w0,
                       stable=stable, **estimator_options)
    return res.to_tf(), res


def estimate_from_lines(
    response: np.ndarray, order: int, settings: MFTSettings, *, method: str = "awls",
    excitation: str = "multisine", seed: int = 0, stable: bool = True,
    **estimator_options: Any,
) -> tuple[ct.TransferFunction, MFTResult]:
    """Estimate from H(j k w0) at the lines k = 1..M+p: the multisine's exact steady state."""
    lines = np.arange(1, np.asarray(response).size + 1)
    t, u, y = _freq_data(np.asarray(response, dtype=complex), settings, lines, excitation, seed)
    return _estimate(t, u, y, order, settings, method=method, stable=stable,
                     **estimator_options)


def fit_frequency_samples(
    w: np.ndarray,
    response: np.ndarray,
    order: int,
    settings: MFTSettings,
    *,
    method: str = "awls",
    excitation: str = "multisine",
    seed: int = 0,
    stable: bool = True,
    **estimator_options: Any,
) -> tuple[ct.TransferFunction, MFTResult]:
    """Fit an order-``order`` model to frequency-response samples (a Bode diagram).

    The samples are interpolated (log-magnitude and unwrapped phase, linear in log w) to the
    modulating lines k w0, k = 1..M+p, which must lie inside [min w, max w]; the periodic steady
    state of a multisine through those values is then estimated like measured data.
    """
    w = np.asarray(w, dtype=float).reshape(-1)
    h = np.asarray(response, dtype=complex).reshape(-1)
    if w.shape != h.shape or w.size < 2:
        raise MorbenchError("frequency samples need equal-length w and H with at least 2 points")
    if not (np.all(np.isfinite(w)) and np.all(np.isfinite(h))):
        raise MorbenchError("frequency samples contain NaN or inf")
    if np.any(np.diff(w) <= 0) or w[0] <= 0:
        raise MorbenchError("frequencies must be positive and strictly increasing; sort them")
    if np.any(h == 0):
        raise MorbenchError("frequency response samples must be non-zero (log-magnitude fit)")
    p = int(estimator_options.get("mod_order") or order)
    lines = np.arange(1, settings.M + p + 1)
    wl = lines * settings.w0
    if wl[0] < w[0] * (1 - 1e-9) or wl[-1] > w[-1] * (1 + 1e-9):
        raise MorbenchError(
            f"the modulating lines span [{wl[0]:.4g}, {wl[-1]:.4g}] rad/s but the samples cover "
            f"[{w[0]:.4g}, {w[-1]:.4g}]; give samples over the whole band or lower wB"
        )
    lw = np.log(w)
    mag = np.interp(np.log(wl), lw, np.log(np.abs(h)))
    ph = np.interp(np.log(wl), lw, np.unwrap(np.angle(h)))
    hk = np.exp(mag + 1j * ph)
    return estimate_from_lines(hk, order, settings, method=method, excitation=excitation,
                               seed=seed, stable=stable, **estimator_options)


def info_dict(settings: MFTSettings, res: MFTResult, **extra: Any) -> dict[str, Any]:
    """Diagnostics attached to a reduced model as ``model.info``."""
    return {
        **asdict(settings),
        "w0": settings.w0,
        "M": res.M,
        "method": res.method,
        "iterations": res.iterations,
        "converged": res.converged,
        "cost": res.cost,
        "mod_order": res.mod_order,
        **extra,
    }
