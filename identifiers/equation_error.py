"""The ``equation-error`` identifier (Denery, NASA TN D-6468, 1971).

A thin plugin over :func:`morbench.identification.quasilin.identify` (the engine the three Denery
schedules
share); see docs/denery.md for the equations and the C-8 reproduction.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from morbench.identification.quasilin import EXTRA_READINGS, identify, option_spec
from morbench.identification.registry import IdentificationResult, IdentifierBase


class EquationError(IdentifierBase):
    name = "equation-error"
    description = "Denery's equations-of-motion method, error feedback of measured y (sec. 4.2)"
    mimo = True
    extra_readings = EXTRA_READINGS
    option_spec = option_spec("equation-error")

    def identify(self, t: np.ndarray, u: np.ndarray, y: np.ndarray, order: int, *,
                 num_degree: int | None = None, intersample: str = "zoh",
                 **options: Any) -> IdentificationResult:
        return identify(t, u, y, order, schedule="equation-error", num_degree=num_degree,
                        intersample=intersample, **options)
