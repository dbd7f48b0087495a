"""AWLS/MFT, WLS/MFT and LS/MFT as reducers (Shen ch. 2-3): synthesize data, then estimate.

Settings per band: the case's thesis settings (Fs, N, wB; e.g. ``--band low`` on H1 selects
Fs = 64 Hz, wB = 10 pi, N = 1024) when the band is one of the case's AWLS bands, else settings
derived from the band (:func:`morbench.core.mft.reduction.settings_for_band`).  Every setting is an
option: ``fs``, ``n_samples``, ``wb`` (rad/s), ``num_degree``, ``excitation``
(``gaussian``/``multisine``/``lowcrest``), ``seed`` (default 0), ``source`` (``io``/``freq``),
``discretization`` (``foh``/``zoh``), ``stable`` (default True: Algorithm 3), and any keyword of
:func:`morbench.core.mft.estimate.mft_estimate` (``mod_order``, ``exact_weights``, ``noise``...).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, ClassVar

import control as ct
import numpy as np

from morbench.core.bands import Band
from morbench.core.errors import MorbenchError
from morbench.core.mft.lines import fit_lines
from morbench.core.mft.options import DATA_OPTIONS, MAX_SAMPLES, MFT_OPTIONS, mft_settings
from morbench.core.mft.reduction import info_dict, reduce_plant
from morbench.core.plants import is_large
from morbench.core.plugins import ReducerBase
from morbench.core.systems import check_order, check_plant

__all__ = ["AWLSReducer", "DATA_OPTIONS", "LSReducer", "MAX_SAMPLES", "MFT_OPTIONS",
           "WLSReducer"]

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


def _from_lines(plant: Any, order: int, s: Any, method: str, options: dict[str, Any]) -> Any:
    """AWLS/WLS/LS of a sparse or frequency-response plant from its exact response at the
    modulating lines (the Bode-data path, Shen §3.4): one sparse solve per line, no
    simulation, no dense matrix.  Simulated-I/O options cannot apply and are refused."""
    source = options.pop("source", "freq")
    io_only = sorted(k for k in ("discretization", "settle", "oversample", "output_nsr")
                     if k in options)
    if source != "freq" or io_only:
        raise MorbenchError(
            "a sparse or frequency-response plant is reduced from its frequency response at the "
            f"modulating lines (source='freq'); drop {', '.join(io_only) or 'source=io'} or "
            "pass a dense python-control plant"
        )
    excitation = options.pop("excitation", "multisine")
    if excitation == "gaussian":
        raise MorbenchError("the line path needs excitation 'multisine' or 'lowcrest'")
    return fit_lines(lambda w: plant(1j * np.asarray(w)), order, s, method=method,
                     excitation=excitation, **options)


class _MFTReducer(ReducerBase):
    method: ClassVar[str] = "awls"
    needs = "plant"
    uses_band = True
    seeded = True
    option_spec = MFT_OPTIONS

    case_settings = ("awls",)  # the thesis' Fs, N, wB of the band, when the case has them

    def reduce(
        self,
        plant: ct.LTI,
        order: int,
        band: Band | None = None,
        settings: Mapping[str, Any] | None = None,
    ) -> ct.TransferFunction:
        check_plant(plant)
        order = check_order(plant, order)
        options = dict(settings or {})  # never modify the caller's dict
        record = options.pop("awls", None)
        s = mft_settings(band, record, options)
        if is_large(plant):  # sparse or response-only: the exact lines, never densified
            model, res = _from_lines(plant, order, s, self.method, options)
        else:
            model, res = reduce_plant(plant, order, s, method=self.method, **options)
        thesis = {"name": record.name, "eq": record.eq} if record is not None else {}
        model.info = info_dict(
            s, res, **thesis, **{k: options[k] for k in _REDUCTION_KEYS if k in options}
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
