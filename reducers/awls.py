"""AWLS/MFT, WLS/MFT and LS/MFT as reducers (Shen ch. 2-3): synthesize data, then estimate.

Settings per band: the case's thesis settings (Fs, N, wB; e.g. ``--band low`` on H1 selects
Fs = 64 Hz, wB = 10 pi, N = 1024) when the band is one of the case's AWLS bands, else settings
derived from the band (:func:`morbench.mft.reduction.settings_for_band`).  Every setting is an
option: ``fs``, ``n_samples``, ``wb`` (rad/s), ``num_degree``, ``excitation``
(``gaussian``/``multisine``/``lowcrest``), ``seed`` (default 0), ``source`` (``io``/``freq``),
``discretization`` (``foh``/``zoh``), ``stable`` (default True: Algorithm 3), and any keyword of
:func:`morbench.mft.estimate.mft_estimate` (``mod_order``, ``exact_weights``, ``noise``...).
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any, ClassVar

import control as ct

from morbench.bands import Band
from morbench.errors import MorbenchError
from morbench.mft.reduction import MFTSettings, info_dict, reduce_plant, settings_for_band
from morbench.plugins import ReducerBase
from morbench.systems import check_order, check_plant

_REDUCTION_KEYS = {
    "source",
    "excitation",
    "seed",
    "discretization",
    "settle",
    "oversample",
    "stable",
    "output_nsr",
}
_ESTIMATOR_KEYS = {
    "mod_order",
    "exact_weights",
    "noise",
    "variance_ratio",
    "max_iter",
    "tol",
    "quadrature",
    "whitening",
}


def _number(options: dict[str, Any], key: str, *, integer: bool = False, minimum: float = 0.0,
            strict: bool = True) -> None:
    """Check one numeric option in place (and make integers ints)."""
    if key not in options or options[key] is None:
        return
    v = options[key]
    ok = isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
    if ok and integer:
        ok = float(v).is_integer()
    if ok:
        ok = v > minimum if strict else v >= minimum
    if not ok:
        kind = "an integer" if integer else "a number"
        rel = ">" if strict else ">="
        raise MorbenchError(f"option {key} must be {kind} {rel} {minimum:g}, got {v!r}")
    if integer:
        options[key] = int(v)


def check_data_options(options: dict[str, Any]) -> None:
    """Validate the data options every data-synthesizing reducer takes."""
    _number(options, "seed", integer=True, minimum=0, strict=False)
    _number(options, "output_nsr", minimum=0, strict=False)
    _number(options, "fs")
    _number(options, "wb")
    _number(options, "n_samples", integer=True, minimum=3)
    _number(options, "num_degree", integer=True, minimum=0, strict=False)
    _number(options, "mod_order", integer=True, minimum=0)
    _number(options, "settle", integer=True, minimum=0)
    _number(options, "oversample", integer=True, minimum=0)


def resolve_settings(band: Band | None, case: Any, options: dict[str, Any]) -> MFTSettings:
    """The settings for this band: explicit options > the case's thesis settings > derived."""
    check_data_options(options)
    s: MFTSettings | None = None
    if case is not None and band is not None and band.name in getattr(case, "awls", {}):
        s = case.awls[band.name]
    elif band is not None:
        s = settings_for_band(band.w1, band.w2)
    explicit = {k: options.pop(k) for k in ("fs", "n_samples", "wb", "num_degree") if k in options}
    if s is None:
        missing = {"fs", "n_samples", "wb"} - set(explicit)
        if missing:
            raise MorbenchError(
                f"no band given: pass a band or the options {', '.join(sorted(missing))}"
            )
        s = MFTSettings(float(explicit["fs"]), int(explicit["n_samples"]), float(explicit["wb"]))
    if explicit:
        s = replace(s, **explicit, origin=s.origin + " with options")
    return s


class _MFTReducer(ReducerBase):
    method: ClassVar[str] = "awls"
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
        options = dict(options)  # never modify the caller's dict
        settings = resolve_settings(band, case, options)
        unknown = set(options) - _REDUCTION_KEYS - _ESTIMATOR_KEYS
        if unknown:
            raise MorbenchError(
                f"reducer '{self.name}' takes no option(s) {', '.join(sorted(unknown))}"
            )
        model, res = reduce_plant(plant, order, settings, method=self.method, **options)
        model.info = info_dict(
            settings, res, **{k: options[k] for k in _REDUCTION_KEYS if k in options}
        )
        return model


class AWLSReducer(_MFTReducer):
    """AWLS/MFT (Shen Algorithm 2, stability-constrained by Algorithm 3)."""

    name = "awls"
    description = "AWLS/MFT, adaptive weighted least squares on modulated data (Shen 1993)"
    method = "awls"


class WLSReducer(_MFTReducer):
    """WLS/MFT (Shen Algorithm 1)."""

    name = "wls"
    description = "WLS/MFT, weighted least squares on modulated data (Shen Algorithm 1)"
    method = "wls"


class LSReducer(_MFTReducer):
    """LS/MFT, the unweighted estimator."""

    name = "ls"
    description = "LS/MFT, least squares on modulated data"
    method = "ls"
