"""The output-error identifier: ``oe`` and ``output-error`` are one class, configured twice.

Output error minimizes ``J = sum_k (y_k - yhat_k)^T W (y_k - yhat_k)`` over the model and its
initial state, ``yhat`` the model's simulated response (Denery, NASA TN D-6468, 1971, eq. 4.1;
Shen 1993 §2.4).  Under white Gaussian output noise this is the maximum-likelihood estimate,
efficient (its covariance reaches the Cramer-Rao bound as the record grows): the
prediction-error method (PEM) reference every other identifier is measured against.
:class:`OutputError` minimizes it with one of two engines, and is registered once per engine:

* ``oe`` (engine ``"varpro"``): variable projection on a stable denominator, the numerator and
  a free initial state solved inside every step (the suite's output-error engine,
  :func:`morbench.core.outputerror.fit_linear` via :mod:`morbench.identification.outputerror`),
  started from a stable ``awls`` estimate (:func:`morbench.identification.fit.start_model`);
  Gauss-Newton covariance, the initial state projected out.  Single input, single output.
* ``output-error`` (engine ``"quasilin"``): Denery's quasi-linearization with sensitivity
  functions (section 4.3), each pass one Gauss-Newton step on ``J``
  (:func:`morbench.identification.quasilin.identify`, the engine of the three Denery schedules;
  see docs/denery.md for the equations and the C-8 reproduction).  Several inputs and outputs;
  Denery's readings of the input (``average``, ``next``) besides the holds.

Each registration keeps its own options (those of its engine), so ``method="oe"`` and
``method="output-error"`` take, refuse and compute exactly what they did as two classes.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from morbench.core.errors import MorbenchError
from morbench.core.plugins import Option
from morbench.identification.fit import start_model
from morbench.identification.mftspec import INTERSAMPLE
from morbench.identification.outputerror import output_error_fit
from morbench.identification.quasilin import EXTRA_READINGS, identify, option_spec
from morbench.identification.registry import IdentificationResult, IdentifierBase

__all__ = ["DENERY", "ENGINES", "PEM", "OutputError"]


def _varpro(t: np.ndarray, u: np.ndarray, y: np.ndarray, order: int, *,
            num_degree: int | None = None, intersample: str = "zoh",
            max_nfev: int = 200) -> IdentificationResult:
    """Variable projection from a stable awls start (the ``oe`` engine)."""
    nb = order - 1 if num_degree is None else int(num_degree)
    start = start_model(t, u, y, order, nb)
    res = output_error_fit(t, u, y, order, nb, start.model, intersample=intersample,
                           max_nfev=max_nfev)
    res.info["start"] = "awls (M = max(4 (n + m + 1), N / 16), stable)"
    return res


def _quasilin(t: np.ndarray, u: np.ndarray, y: np.ndarray, order: int, *,
              num_degree: int | None = None, intersample: str = "zoh",
              **options: Any) -> IdentificationResult:
    """Denery's output-error schedule (the ``output-error`` engine)."""
    return identify(t, u, y, order, schedule="output-error", num_degree=num_degree,
                    intersample=intersample, **options)


#: engine -> (what it runs, its options, description, several channels, extra input readings)
ENGINES: dict[str, tuple[Callable[..., IdentificationResult], dict[str, Option], str, bool,
                         tuple[str, ...]]] = {
    "varpro": (_varpro, {"intersample": INTERSAMPLE,
                         "max_nfev": Option("int", lo=1, hi=100000,
                                            help="iteration (function evaluation) limit")},
               "output-error maximum likelihood, free initial state (the PEM reference)",
               False, ()),
    "quasilin": (_quasilin, option_spec("output-error"),
                 "Denery's quasi-linearization with sensitivity functions (sec. 4.3)",
                 True, EXTRA_READINGS),
}


class OutputError(IdentifierBase):
    """Output-error identification with the engine ``engine`` (the module docstring), under the
    registered ``name``; the engine's options, description, channels and readings are the
    instance's attributes (what the registry and the option checks read)."""

    def __init__(self, name: str = "oe", engine: str = "varpro") -> None:
        if engine not in ENGINES:
            raise MorbenchError(f"unknown output-error engine '{engine}'; choose one of "
                                f"{', '.join(ENGINES)}")
        run, spec, description, mimo, extra = ENGINES[engine]
        self.name, self.engine, self._run = name, engine, run
        self.description, self.mimo, self.extra_readings = description, mimo, extra
        self.option_spec = spec
        self.option_names = tuple(sorted(spec))

    def identify(self, t: np.ndarray, u: np.ndarray, y: np.ndarray, order: int, *,
                 num_degree: int | None = None, intersample: str = "zoh",
                 **options: Any) -> IdentificationResult:
        return self._run(t, u, y, order, num_degree=num_degree, intersample=intersample,
                         **options)


#: ``oe``: the variable-projection engine (registered under that name)
PEM = OutputError("oe", "varpro")
#: ``output-error``: Denery's quasi-linearization (registered under that name)
DENERY = OutputError("output-error", "quasilin")
