"""``awls-mimo``: Shen's pole-constrained SIMO/MIMO AWLS/MFT (Algorithms 6 and 7) as an identifier.

A thin plugin over :func:`morbench.identification.mimo_fit.fit_mimo`: one common denominator for all
outputs,
``u`` (N,) or (N, m), ``y`` (N,) or (N, p).
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from morbench.core.plugins import Option
from morbench.identification.mftspec import MFT_HOLD_NOTE
from morbench.identification.mimo_fit import fit_mimo
from morbench.identification.registry import IdentificationResult, IdentifierBase, param_names

__all__ = ["ConstrainedAWLS"]


class ConstrainedAWLS(IdentifierBase):
    """Algorithms 6 (one input) and 7 (several inputs), Shen 1993 ch. 5."""

    name: ClassVar[str] = "awls-mimo"
    description: ClassVar[str] = ("pole-constrained SIMO/MIMO AWLS/MFT (Shen Alg. 6-7): one "
                                  "common denominator for all outputs")
    mimo: ClassVar[bool] = True
    holds: ClassVar[tuple[str, ...]] = ("foh",)
    hold_note: ClassVar[str] = MFT_HOLD_NOTE
    option_spec: ClassVar[dict[str, Option]] = {
        "M": Option("int", lo=0, hi=100000, nullable=True, help="highest modulating index"),
        "fb": Option("float", lo=0, lo_strict=True, nullable=True, help="bandwidth [Hz]"),
        "wb": Option("float", lo=0, lo_strict=True, nullable=True, help="bandwidth [rad/s]"),
        "nu": Option("any", help="channel weights (eq. 5.6/5.18), number or list, >= 0"),
        "max_iter": Option("int", lo=1, hi=10000, help="re-weightings (step 5)"),
        "tol": Option("float", lo=0, lo_strict=True, help="relative step tolerance on theta_a"),
        "mod_order": Option("int", lo=1, hi=50, nullable=True, help="modulating order"),
        "exact_weights": Option("bool", help="Lemma 4's real/imaginary weights"),
        "inner_sweeps": Option("int", lo=1, hi=100, help="steps 3-4 per re-weighting"),
        "start": Option("str", choices=("awls", "wls"), help="step 1 by AWLS or WLS"),
    }

    def identify(self, t: np.ndarray, u: np.ndarray, y: np.ndarray, order: int, *,
                 num_degree: int | None = None, intersample: str = "zoh",
                 **options: Any) -> IdentificationResult:
        model = fit_mimo(t, u, y, order, "awls", num_degree=num_degree, **options)
        info = model.info
        p, m, nb1 = info.num.shape
        if p == m == 1:  # one channel: the single-output identifiers' names
            names = param_names(order, nb1 - 1)
        else:
            names = [f"a{i}" for i in range(order)] + [
                f"b{i}_y{k + 1}u{j + 1}" for k in range(p) for j in range(m) for i in range(nb1)]
        return IdentificationResult(
            model=model, params=info.theta, param_names=names,
            covariance=info.theta_covariance(), converged=info.converged,
            iterations=info.iterations,
            info={"M": info.M, "w0": info.w0, "nu": info.nu.tolist(),
                  "ser_db": [float(v) for v in model.ser_db],
                  "start_den": info.start_den.tolist(), "cost": info.cost,
                  "intersample": intersample},
        )
