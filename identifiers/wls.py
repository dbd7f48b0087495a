"""``wls``: weighted least squares MFT, Shen Algorithm 1 (Lemma 2 weights).

A thin plugin over :func:`morbench.fit.mft_fit` (the record-length convention and the default
bandwidth live there).  Source: Y. Shen, *System Identification and Model Reduction Using
Modulating Function Techniques*, Brown University, 1993, ch. 2.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from morbench.identification.fit import mft_fit
from morbench.identification.mftspec import MFT_HOLD_NOTE, MFT_OPTIONS
from morbench.identification.registry import IdentificationResult, IdentifierBase


class WLSIdentifier(IdentifierBase):
    name = "wls"
    description = "weighted least squares MFT, Shen Algorithm 1 (Lemma 2 weights)"
    option_spec = MFT_OPTIONS
    holds = ("foh",)
    hold_note = MFT_HOLD_NOTE

    def identify(self, t: np.ndarray, u: np.ndarray, y: np.ndarray, order: int, *,
                 num_degree: int | None = None, intersample: str = "zoh",
                 **options: Any) -> IdentificationResult:
        return mft_fit(t, u, y, order, "wls", num_degree=num_degree, **options)
