"""The options and per-band settings shared by the data-synthesizing MFT reducers.

``awls``, ``wls``, ``ls`` and ``mffm`` all synthesize a record at a sampling frequency Fs,
length N and modulating bandwidth wB; this module holds their option declarations and the one
rule that turns a band, a case's record settings and the user's options into
:class:`morbench.core.mft.reduction.MFTSettings`, so that no reducer imports another.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

from morbench.core.bands import Band
from morbench.core.errors import MorbenchError
from morbench.core.mft.reduction import MFTSettings, settings_for_band
from morbench.core.plugins import Option

__all__ = ["DATA_OPTIONS", "MAX_SAMPLES", "MFT_OPTIONS", "mft_settings"]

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

_RECORD_KEYS = ("fs", "n_samples", "wb", "num_degree")


def mft_settings(band: Band | None, record: Any, options: dict[str, Any]) -> MFTSettings:
    """The settings for this band: explicit options > the case's record settings > derived.

    Parameters
    ----------
    band : Band or None
        The band asked for; settings are derived from it (:func:`settings_for_band`) when the
        case prescribes none.
    record : morbench.cases.RecordSettings or None
        The case's settings of this band (the thesis' Fs, N, wB), as the harness resolved them.
    options : dict
        Checked options; ``fs``, ``n_samples``, ``wb``, ``num_degree`` are taken out of it.
    """
    s: MFTSettings | None = None
    if record is not None:
        s = MFTSettings(float(record.fs), int(record.n_samples), float(record.wb),
                        record.num_degree, record.origin)
    elif band is not None:
        s = settings_for_band(band.w1, band.w2)
    explicit = {k: options.pop(k) for k in _RECORD_KEYS if k in options}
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
