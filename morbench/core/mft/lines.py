"""AWLS/MFT from the frequency response at the modulating lines themselves (no interpolation).

:func:`morbench.core.mft.reduction.fit_frequency_samples` takes a Bode diagram sampled anywhere and
interpolates it (log-magnitude and unwrapped phase, linear in log w) to the lines k w0.  When the
plant can be evaluated at any frequency -- a large sparse model, a PDE's closed-form response, a
simulator -- the estimator's lines can be evaluated exactly instead:

* :func:`line_frequencies` gives the lines ``k w0``, ``k = 1..M + p``, that the estimator reads;
* :func:`fit_lines` takes ``H(j k w0)`` at those lines (an array, or a callable ``H(w)`` that is
  called once with the whole vector of line frequencies) and returns the estimate.

The data are the exact periodic steady state of a unit multisine through those values
(:func:`morbench.core.signals.periodic_response`, the Bode-data path of Shen §3.4), estimated like a
measured record; this is the same path as ``reduce_plant(..., source="freq")`` and gives the same
model for the same line values, phases and settings.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import control as ct
import numpy as np

from morbench.core.errors import MorbenchError
from morbench.core.mft.estimate import MFTResult
from morbench.core.mft.reduction import MFTSettings, estimate_from_lines
from morbench.core.threads import single_threaded_blas

__all__ = ["fit_lines", "line_frequencies"]


def line_frequencies(
    settings: MFTSettings, order: int, mod_order: int | None = None
) -> np.ndarray:
    """The modulating lines ``k w0`` (rad/s), ``k = 1..M + p``, ``p = mod_order or order``."""
    p = int(mod_order or order)
    if settings.M < 1:
        raise MorbenchError(
            f"the settings give M = {settings.M} modulating lines below wB; raise wB or lower w0"
        )
    return np.arange(1, settings.M + p + 1) * settings.w0


def fit_lines(
    response: np.ndarray | Callable[[np.ndarray], Any],
    order: int,
    settings: MFTSettings,
    *,
    method: str = "awls",
    excitation: str = "multisine",
    seed: int = 0,
    stable: bool = True,
    **estimator_options: Any,
) -> tuple[ct.TransferFunction, MFTResult]:
    """Fit an order-``order`` model to the exact frequency response at the modulating lines.

    Parameters
    ----------
    response : complex array or callable
        ``H(j k w0)`` at :func:`line_frequencies` ``(settings, order, mod_order)``, in that
        order; or a callable taking that vector of frequencies (rad/s) and returning them.
    order : int
        Denominator degree of the model.
    settings : MFTSettings
        Fs, N and wB (hence w0 = 2 pi Fs / N and M = floor(wB / w0)); the lines must lie below
        the Nyquist line N/2.
    method, stable, **estimator_options
        As :func:`morbench.core.mft.estimate.mft_estimate` (``mod_order``, ``max_iter``...).
    excitation, seed
        Multisine phases: ``"multisine"`` (seeded random) or ``"lowcrest"`` (Schroeder).

    Returns
    -------
    (control.TransferFunction, MFTResult)
    """
    wl = line_frequencies(settings, order, estimator_options.get("mod_order"))
    h = response(wl) if callable(response) else response
    h = np.asarray(h, dtype=complex).reshape(-1)
    if h.shape != wl.shape:
        raise MorbenchError(
            f"need H at the {wl.size} lines k w0, k = 1..M + p; got {h.size} values"
        )
    if not np.all(np.isfinite(h)):
        raise MorbenchError("the line values contain NaN or inf")
    if excitation not in ("multisine", "lowcrest"):
        raise MorbenchError(f"excitation must be 'multisine' or 'lowcrest', got '{excitation}'")
    with single_threaded_blas():
        return estimate_from_lines(h, order, settings, method=method, excitation=excitation,
                                   seed=seed, stable=stable, **estimator_options)

