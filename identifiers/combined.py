"""The ``combined`` identifier (Denery, NASA TN D-6468, 1971).

A thin plugin over :func:`morbench.identification.quasilin.identify` (the engine the three Denery
schedules
share); see docs/denery.md for the equations and the C-8 reproduction.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from morbench.identification.quasilin import EXTRA_READINGS, identify, option_spec
from morbench.identification.registry import IdentificationResult, IdentifierBase


class Combined(IdentifierBase):
    name = "combined"
    description = "Denery's combined algorithm: equation error, then output error (sec. 4.4)"
    mimo = True
    extra_readings = EXTRA_READINGS
    option_spec = option_spec("combined")

    def identify(self, t: np.ndarray, u: np.ndarray, y: np.ndarray, order: int, *,
                 num_degree: int | None = None, intersample: str = "zoh",
                 **options: Any) -> IdentificationResult:
        return identify(t, u, y, order, schedule="combined", num_degree=num_degree,
                        intersample=intersample, **options)
