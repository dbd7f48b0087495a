"""The result of an output-error fit (:func:`morbench.diagnosis.oefit.fit`, the tank cascade's
:func:`morbench.diagnosis.tankfit.fit_cascade`): a type both fitters share."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from .model import Model

__all__ = ["FitResult"]


@dataclass
class FitResult:
    """An output-error fit: the model, its residual and information criterion."""

    model: Model
    yhat: np.ndarray
    residual: np.ndarray
    rss: float
    n_params: int
    bic: float
    uncertainty: dict[str, float] = field(default_factory=dict)
    nfev: int = 0
    note: str = ""
    converged: bool = True
    hold: str = "zoh"
    x0: tuple[float, ...] | None = None  # fitted (position, velocity) of a restoring-force model
    #: R^2 of a parameter's column regressed on the initial-state columns (1: fully traded off)
    x0_tradeoff: dict[str, float] = field(default_factory=dict)

    @property
    def sigma(self) -> float:
        return math.sqrt(self.rss / max(1, self.residual.size - self.n_params))
