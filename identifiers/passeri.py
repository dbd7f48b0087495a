"""The ``passeri`` identifier (Passeri, Iowa State PhD thesis, 1972, chapter 3).

Bias-compensated least squares on the minimal-realization canonical form, eq. 3.38, with the
sequential update's checkpoints; a thin plugin over :mod:`morbench.identification.passeri`.  The
estimate is
discrete (F, G, H = [I 0]); the continuous model returned is ``A = log(F) / T`` and B from G by
the input map of the data: ``"zoh"`` (G = int_0^T e^{As} ds B, a held input) or ``"passeri"``
(G = T e^{AT} B, the thesis' F-105B convention).
"""

from __future__ import annotations

from typing import Any

import control as ct
import numpy as np
import scipy.linalg as sla

from morbench.core.canonical import ss_theta
from morbench.core.errors import MorbenchError, MorbenchWarning
from morbench.core.plugins import Option
from morbench.identification.passeri import PasseriSetup, estimate
from morbench.identification.quasilin import uniform_dt
from morbench.identification.registry import IdentificationResult, IdentifierBase


def _continuous(F: np.ndarray, G: np.ndarray, T: float, input_map: str):
    lam = np.linalg.eigvals(F)
    if np.any((np.abs(lam.imag) < 1e-12) & (lam.real <= 0)):
        raise MorbenchError(
            "the identified discrete model has a real eigenvalue <= 0: it has no real "
            "continuous-time logarithm (sample faster or use more data)")
    A = sla.logm(F).real / T
    if input_map == "passeri":
        B = sla.expm(-A * T) @ G / T
    else:
        n = A.shape[0]
        M = np.zeros((2 * n, 2 * n))
        M[:n, :n] = A * T
        M[:n, n:] = np.eye(n) * T
        Gam = sla.expm(M)[:n, n:]
        B = np.linalg.solve(Gam, G)
    return A, B


class Passeri(IdentifierBase):
    name = "passeri"
    description = "Passeri's bias-compensated least squares on the canonical form (eq. 3.38)"
    mimo = True
    holds = ("zoh",)
    hold_note = "its discrete model, F and G of eq. 3.38, assumes a held input"
    option_spec = {
        "output_noise_var": Option("any", help="output noise variance(s) R (default 0)"),
        "input_noise_var": Option("any", help="input noise variance(s) Q (default 0)"),
        "checkpoints": Option("any", help="iterations to report estimates at (default: last)"),
        "input_map": Option("str", choices=("zoh", "passeri"),
                            help="how G relates to B: zoh (default) or passeri (T e^{AT} B)"),
    }

    def identify(self, t: np.ndarray, u: np.ndarray, y: np.ndarray, order: int, *,
                 num_degree: int | None = None, intersample: str = "zoh",
                 **options: Any) -> IdentificationResult:
        T = uniform_dt(t)
        u2 = np.asarray(u, dtype=float)
        y2 = np.asarray(y, dtype=float)
        u2 = u2[:, None] if u2.ndim == 1 else u2
        y2 = y2[:, None] if y2.ndim == 1 else y2
        if num_degree is not None and num_degree != order - 1:
            raise MorbenchError("passeri identifies the full canonical form: num_degree is n-1")
        if intersample != "zoh" and options.get("input_map", "zoh") == "zoh":
            raise MorbenchError("passeri's discrete model assumes a held input: intersample zoh")
        setup = PasseriSetup.make(int(order), y2.shape[1], u2.shape[1],
                                  R=options.get("output_noise_var"),
                                  Q=options.get("input_noise_var"))
        last = y2.shape[0] - setup.first_samples + 1
        if last < 1:
            raise MorbenchError(
                f"passeri needs at least {setup.first_samples} samples for order {order} with "
                f"{y2.shape[1]} outputs and {u2.shape[1]} inputs; the record has {y2.shape[0]}")
        cps = sorted({int(c) for c in (options.get("checkpoints") or [])} | {last})
        est = estimate(setup, y2, u2, cps)
        F, G = est[last]
        if F is None:
            raise MorbenchError("the compensated normal matrix is singular: the input does not "
                                "excite the system (use a richer input or more data)")
        H = np.eye(y2.shape[1], int(order))
        A, B = _continuous(F, G, T, options.get("input_map") or "zoh")
        theta, names = ss_theta(A, B, H)
        model = ct.ss2tf(ct.ss(A, B, H, np.zeros((H.shape[0], B.shape[1]))))
        info = {"F": F.tolist(), "G": G.tolist(), "n_star": setup.n_star, "window": setup.L,
                "iterations": last,
                "checkpoints": {str(c): {"F": v[0].tolist(), "G": v[1].tolist()}
                                for c, v in est.items() if v[0] is not None}}
        warns = []
        if np.any(np.abs(np.linalg.eigvals(F)) >= 1):
            warns.append("the identified discrete model is unstable")
            import warnings

            warnings.warn("passeri: " + warns[-1], MorbenchWarning, stacklevel=2)
        return IdentificationResult(model=model, params=theta, param_names=names,
                                    covariance=None, converged=True, iterations=last, info=info,
                                    warnings=warns)
