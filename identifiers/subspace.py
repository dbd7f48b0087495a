"""``subspace``: N4SID/PO-MOESP subspace identification (the ``nfoursid`` package), converted
to a continuous-time transfer function under the data's hold.

Steps:

1. ``nfoursid.NFourSID`` (PO-MOESP with past inputs and outputs as instruments, Verhaegen and
   Verdult 2007, p. 329-333; Van Overschee and De Moor 1994) identifies a discrete-time
   state space of order n from the samples; only its ``A_d`` is kept.
2. Its poles are mapped to continuous time, ``s_i = log(z_i) / dt`` (the same map for a held
   and a linearly interpolated input: the hold changes the zeros, not the poles), giving the
   denominator ``A(s)``.  A discrete pole on the negative real axis or at the origin has no
   continuous-time equivalent: the fit fails with that reason.
3. With ``A(s)`` fixed the output is linear in the numerator and the initial state,
   ``y = sum_j b_j (s^j / A) u + sum_k c_k g_k``, ``g_k`` the free responses: the numerator of
   the requested degree m is the least-squares solution, with every column simulated exactly
   under the data's hold by ``scipy.signal.lsim`` (``interp`` = FOH or ZOH).  This is the
   ``B, D`` step of MOESP done in continuous time, so the numerator degree of the case is kept
   (a discrete-to-continuous conversion of ``B_d, D_d`` would give degree n - 1 or n).

No parameter covariance (the subspace step has none that is cheap and calibrated).  Options:
``num_block_rows`` (the Hankel depth; default ``max(2 n + 2, 10)``).

The input must be persistently exciting of the order the projection uses (twice the block
rows, past and future): the identifier refuses a record whose input block-Hankel matrix of that
depth has a condition number above :data:`MAX_INPUT_CONDITION`, where the projection keeps no
digit of the system and returns the noise (docs/identification.md: on the Shen 2.4 chirp,
8.5e16 at the default depth, nfoursid's poles are garbage at every depth and so are
python-control's ERA ones on the same records).

References
----------
P. Van Overschee and B. De Moor, "N4SID: Subspace algorithms for the identification of combined
deterministic-stochastic systems", Automatica 30(1), 75-93, 1994.
M. Verhaegen and V. Verdult, *Filtering and System Identification: A Least Squares Approach*,
Cambridge University Press, 2007.
"""

from __future__ import annotations

from typing import Any

import control as ct
import numpy as np
import pandas as pd
from scipy import signal

from morbench.core.errors import MorbenchError
from morbench.core.plugins import Option
from morbench.identification.mftspec import INTERSAMPLE
from morbench.identification.registry import IdentificationResult, IdentifierBase, param_names

#: Largest condition number of the input's block-Hankel matrix (depth 2 x block rows) the
#: subspace projection is run on: 1/sqrt(eps), beyond it half the digits are gone.
MAX_INPUT_CONDITION = 1e8


def input_condition(u: np.ndarray, depth: int) -> float:
    """Condition number of the ``depth``-row Hankel matrix of the input samples ``u`` (how
    persistently exciting ``u`` is of order ``depth``; 1 for white noise, inf if rank
    deficient)."""
    from scipy.linalg import hankel

    s = np.linalg.svd(hankel(u[:depth], u[depth - 1:]), compute_uv=False)
    return float(s[0] / s[-1]) if s[-1] > 0 else float("inf")


def _nfoursid():
    try:
        from nfoursid.nfoursid import NFourSID
    except ImportError:
        raise MorbenchError("identifier 'subspace' needs the nfoursid package; install it with "
                            "pip install 'morbench[subspace]'") from None
    return NFourSID


def _columns(a: np.ndarray, nb: int, t: np.ndarray, u: np.ndarray, hold: str) -> np.ndarray:
    """(N, m + 1 + n): responses of ``s^j / A(s)`` (j = 0..m) to ``u`` from rest, then the
    free responses of ``1 / A(s)``'s controllable realization (the initial state)."""
    n = a.size
    A = np.zeros((n, n))
    A[0, :] = -a[::-1]
    A[1:, :-1] = np.eye(n - 1)
    B = np.eye(n)[:, :1]
    cols = []
    for j in range(nb + 1):  # states [w^(n-1), ..., w], w = u / A: s^j / A u = w^(j)
        C = np.zeros((1, n))
        D = np.zeros((1, 1))
        if j < n:
            C[0, n - 1 - j] = 1.0
        else:  # w^(n) = u - sum_i a_i w^(i)
            C[0] = A[0]
            D[0, 0] = 1.0
        _, yj, _ = signal.lsim((A, B, C, D), u, t, interp=hold == "foh")
        cols.append(yj)
    cols += list(_free_responses(A, float(t[1] - t[0]), t.size).T)
    return np.column_stack(cols)


def _free_responses(A: np.ndarray, h: float, N: int) -> np.ndarray:
    """(N, n): the rows ``e_n^T e^(A k h)`` (the output ``w = u / A`` of the controllable form
    from each unit initial state; they span every free response) for k = 0..N-1."""
    from scipy.linalg import expm

    Ad = expm(A * h)
    n = A.shape[0]
    out = np.empty((N, n))
    P = np.eye(n)
    for k in range(N):
        out[k] = P[-1]
        P = Ad @ P
    return out


class Subspace(IdentifierBase):
    name = "subspace"
    description = "N4SID/PO-MOESP subspace method (nfoursid), poles to continuous time"
    option_spec = {
        "intersample": INTERSAMPLE,
        "num_block_rows": Option("int", lo=2, hi=1000, nullable=True,
                                 help="block rows of the Hankel matrices (default max(2n+2, 10))"),
    }

    def identify(self, t: np.ndarray, u: np.ndarray, y: np.ndarray, order: int, *,
                 num_degree: int | None = None, intersample: str = "foh",
                 num_block_rows: int | None = None, **options: Any) -> IdentificationResult:
        n = int(order)
        nb = n - 1 if num_degree is None else int(num_degree)
        if intersample not in ("foh", "zoh"):
            raise MorbenchError(f"intersample must be 'foh' or 'zoh', got {intersample!r}")
        t = np.asarray(t, dtype=float).reshape(-1)
        u = np.asarray(u, dtype=float).reshape(-1)
        y = np.asarray(y, dtype=float).reshape(-1)
        if not (t.size == u.size == y.size) or t.size < 4:
            raise MorbenchError("t, u and y must be 1-D arrays of the same length (>= 4)")
        if not (0 <= nb <= n):
            raise MorbenchError(f"num_degree must be in [0, {n}], got {nb}")
        h = float(t[1] - t[0])
        rows = max(2 * n + 2, 10) if num_block_rows is None else int(num_block_rows)
        if rows < n or 2 * rows >= t.size // 2:
            raise MorbenchError(f"num_block_rows = {rows} must be at least the order {n} and "
                                f"below a quarter of the record ({t.size} samples)")
        cond = input_condition(u, 2 * rows)
        if not cond <= MAX_INPUT_CONDITION:
            raise MorbenchError(
                f"the input is not persistently exciting of order {2 * rows} (twice the "
                f"{rows} block rows): its Hankel matrix has a condition number above "
                f"{MAX_INPUT_CONDITION:.0e}, the subspace projection would return the noise; "
                "use a richer input or fewer block rows (num_block_rows)")
        NFourSID = _nfoursid()
        sid = NFourSID(pd.DataFrame({"u": u, "y": y}), output_columns=["y"],
                       input_columns=["u"], num_block_rows=rows)
        sid.subspace_identification()
        ss, _ = sid.system_identification(rank=n)
        z = np.linalg.eigvals(np.asarray(ss.a, dtype=float))
        if np.any(np.abs(z) == 0) or np.any((np.abs(z.imag) < 1e-12) & (z.real < 0)):
            raise MorbenchError("the subspace model has a discrete pole at the origin or on the "
                                "negative real axis: no continuous-time equivalent (sample "
                                "faster or lower the order)")
        s = np.log(z.astype(complex)) / h
        den = np.real(np.poly(s))
        a = den[1:][::-1]  # a0..a_{n-1}
        X = _columns(a, nb, t, u, intersample)
        coef = np.linalg.lstsq(X, y, rcond=None)[0]
        b = coef[: nb + 1]
        theta = np.r_[a, b]
        resid = y - X @ coef
        model = ct.tf(b[::-1], den)
        return IdentificationResult(
            model=model, params=theta, param_names=param_names(n, nb), covariance=None,
            converged=True, iterations=0,
            info=dict(num_block_rows=rows, intersample=intersample,
                      discrete_poles=[[float(v.real), float(v.imag)] for v in z],
                      continuous_poles=[[float(v.real), float(v.imag)] for v in s],
                      rmse=float(np.sqrt(resid @ resid / y.size)),
                      numerator="least squares with the subspace poles, under the hold"),
        )
