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
from morbench.plugins import Option, ReducerBase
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


#: Largest record a reducer synthesizes (samples): a typo such as n_samples=1e9 must not try to
#: allocate terabytes.
MAX_SAMPLES = 10_000_000

#: The data options every data-synthesizing reducer (awls, wls, ls, mffm) takes.
DATA_OPTIONS: dict[str, Option] = {
    "fs": Option("float", lo=0, lo_strict=True, help="sampling frequency, Hz"),
    "n_samples": Option("int", lo=3, lo_strict=True, hi=MAX_SAMPLES, help="record length N"),
    "wb": Option("float", lo=0, lo_strict=True, help="modulating bandwidth, rad/s"),
    "num_degree": Option("int", lo=0, nullable=True, help="numerator degree (default r-1)"),
    "seed": Option("int", lo=0, help="excitation seed"),
    "output_nsr": Option("float", lo=0, help="output noise-to-signal ratio, %"),
    "mod_order": Option("int", lo=1, hi=50, help="modulating-function order p (default r)"),
    "excitation": Option("str", choices=("gaussian", "multisine", "lowcrest")),
}

#: AWLS/WLS/LS reducer options (reduction path and estimator).
MFT_OPTIONS: dict[str, Option] = {
    **DATA_OPTIONS,
    "source": Option("str", choices=("io", "freq"), help="simulated I/O data or H(j k w0)"),
    "discretization": Option("str", choices=("foh", "zoh")),
    "settle": Option("int", lo=0, nullable=True, hi=10_000, help="multisine settling periods"),
    "oversample": Option("int", lo=1, hi=64, help="multisine simulation grid factor"),
    "stable": Option("bool", help="Algorithm 3 (mirror unstable poles), default true"),
    "exact_weights": Option("bool", help="Lemma 4's exact real/imaginary weights"),
    "noise": Option("str", choices=("output", "input", "both")),
    "variance_ratio": Option("float", lo=0, help="input/output noise variance ratio"),
    "max_iter": Option("int", lo=1, hi=10_000),
    "tol": Option("float", lo=0, lo_strict=True),
    "quadrature": Option("str", choices=("gregory", "trapezoid", "periodic")),
    "whitening": Option("str", choices=("auto", "banded", "spectral")),
}


def check_data_options(options: dict[str, Any]) -> None:
    """Validate (in place) the options of :data:`MFT_OPTIONS` present in ``options``."""
    for key, opt in MFT_OPTIONS.items():
        if key in options:
            options[key] = opt.check(key, options[key])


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
    if s.wb > math.pi * s.fs:
        raise MorbenchError(
            f"wb = {s.wb:g} rad/s is above the record's Nyquist frequency pi*fs = "
            f"{math.pi * s.fs:g} rad/s; lower wb or raise fs"
        )
    return s


class _MFTReducer(ReducerBase):
    method: ClassVar[str] = "awls"
    needs = "plant"
    uses_band = True
    seeded = True
    option_spec = MFT_OPTIONS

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
        self.reject_options({k: v for k, v in options.items()
                             if k not in _REDUCTION_KEYS | _ESTIMATOR_KEYS})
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
