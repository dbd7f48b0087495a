"""``oe``: output-error maximum likelihood with a free initial state.

Minimizes ``sum_k (y_k - yhat_k)^2`` over the transfer function and the initial state: under
white Gaussian output noise this is the maximum-likelihood estimate, efficient (its covariance
reaches the Cramer-Rao bound as the record grows) — the prediction-error method (PEM) of the
comparison in Shen 1993 §2.4, and the reference every other identifier is measured against.
Started from a stable ``awls`` estimate (through the core, :func:`morbench.fit.start_model`),
iterated by the suite's output-error engine
(:func:`morbench.core.outputerror.fit_linear` via :mod:`morbench.identification.outputerror`).
Covariance: Gauss-Newton, the initial state projected out.
"""

from __future__ import annotations

import numpy as np

from morbench.core.plugins import Option
from morbench.identification.fit import start_model
from morbench.identification.mftspec import INTERSAMPLE
from morbench.identification.outputerror import output_error_fit
from morbench.identification.registry import IdentificationResult, IdentifierBase


class OutputError(IdentifierBase):
    name = "oe"
    description = "output-error maximum likelihood, free initial state (the PEM reference)"
    option_spec = {
        "intersample": INTERSAMPLE,
        "max_nfev": Option("int", lo=1, hi=100000, help="iteration (function evaluation) limit"),
    }

    def identify(self, t: np.ndarray, u: np.ndarray, y: np.ndarray, order: int, *,
                 num_degree: int | None = None, intersample: str = "zoh",
                 max_nfev: int = 200) -> IdentificationResult:
        nb = order - 1 if num_degree is None else int(num_degree)
        start = start_model(t, u, y, order, nb)
        res = output_error_fit(t, u, y, order, nb, start.model, intersample=intersample,
                               max_nfev=max_nfev)
        res.info["start"] = "awls (M = max(4 (n + m + 1), N / 16), stable)"
        return res
