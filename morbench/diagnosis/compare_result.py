"""The result of :func:`~morbench.diagnosis.compare.compare` (a type the figures share)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .data import Data
from .model import Model

__all__ = ["CompareResult"]


@dataclass
class CompareResult:
    """What :func:`compare` found; ``to_dict()`` is the JSON form."""

    data: Data
    model: Model
    yhat: np.ndarray
    residual: np.ndarray
    summary: dict[str, Any]
    spectra: dict[str, np.ndarray] = field(default_factory=dict)
    hold: str = "zoh"

    def to_dict(self) -> dict[str, Any]:
        return self.summary

    def __getitem__(self, key: str) -> Any:
        return self.summary[key]
