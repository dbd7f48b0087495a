"""``ls``: plain least squares modulating-function estimate (Shen eq. 2.98 with W = I).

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


class LSIdentifier(IdentifierBase):
    name = "ls"
    description = "plain least squares modulating-function estimate (Shen eq. 2.98 with W = I)"
    option_spec = MFT_OPTIONS
    holds = ("foh",)
    hold_note = MFT_HOLD_NOTE

    def identify(self, t: np.ndarray, u: np.ndarray, y: np.ndarray, order: int, *,
                 num_degree: int | None = None, intersample: str = "zoh",
                 **options: Any) -> IdentificationResult:
        return mft_fit(t, u, y, order, "ls", num_degree=num_degree, **options)
