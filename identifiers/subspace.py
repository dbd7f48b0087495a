"""``subspace``: N4SID/PO-MOESP subspace identification (the ``nfoursid`` package), converted
to a continuous-time transfer function under the data's hold.

Steps:

1. ``nfoursid.NFourSID`` computes PO-MOESP's QR step (past inputs and outputs as
   instruments, Verhaegen and Verdult 2007, p. 329) and the SVD of its ``R32``, whose column
   space is the extended observability matrix; ``A_d`` of order n is its shift invariance
   (:func:`pomoesp_a`).  nfoursid's own last step (an N4SID state sequence regressed on itself,
   p. 333) is not used: with poles near z = 1 it returns the noise (see :func:`pomoesp_a`).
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
``num_block_rows`` (the Hankel depth; default :func:`block_rows`: the deepest the input
excites, from ``min(N / 8, 50)`` down to ``max(2 n + 2, 10)``).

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


def block_rows(u: np.ndarray, order: int, requested: int | None = None) -> int:
    """The Hankel depth (block rows): ``requested``, or the deepest the input excites.

    The block rows must span the dynamics, not a fixed count of samples: on the C-8 doublets
    (20 Hz, poles at z = 0.94 +- 0.05j) 10 rows (0.5 s) leave the estimate at 20x the
    Cramer-Rao bound, 30-60 rows at 1-3x (docs/identification.md, the subspace section).  So
    the default is the largest of a few depths from ``min(N / 8, 50)`` down to
    ``max(2 n + 2, 10)`` whose input block-Hankel matrix (twice as deep: past and future) has a
    condition number at most :data:`MAX_INPUT_CONDITION`.

    Raises
    ------
    MorbenchError
        The depth does not fit the record, or the input is not persistently exciting of twice
        the (smallest) depth.
    """
    N = u.size
    lo = max(2 * order + 2, 10)
    if requested is not None:
        candidates = [int(requested)]
    else:
        hi = max(lo, min(N // 8, 50))
        candidates = sorted(set(np.linspace(hi, lo, 6).round().astype(int)), reverse=True)
    for rows in candidates:
        if rows < order or 2 * rows >= N // 2:
            raise MorbenchError(f"num_block_rows = {rows} must be at least the order {order} "
                                f"and below a quarter of the record ({N} samples)")
        if input_condition(u, 2 * rows) <= MAX_INPUT_CONDITION:
            return rows
    raise MorbenchError(
        f"the input is not persistently exciting of order {2 * rows} (twice the {rows} block "
        f"rows): its Hankel matrix has a condition number above {MAX_INPUT_CONDITION:.0e}, "
        "the subspace projection would return the noise; use a richer input or fewer block "
        "rows (num_block_rows)")


def pomoesp_a(u: np.ndarray, y: np.ndarray, order: int, rows: int) -> np.ndarray:
    """PO-MOESP's ``A_d`` (Verhaegen and Verdult 2007, ch. 9: past inputs and outputs as
    instruments): the left singular vectors of nfoursid's ``R32`` span the extended
    observability matrix ``Gamma``; ``A_d`` solves its shift invariance
    ``Gamma[:-1] A_d = Gamma[1:]`` (one output) in least squares.

    nfoursid's own ``system_identification`` forms an N4SID state sequence from the oblique
    projection instead and regresses ``A_d`` on it; with poles near z = 1 (fast sampling) that
    step returns the noise (C-8 doublets at 11 % noise: 1e4 x the bound), the shift
    invariance of the same ``R32`` does not (1-3x)."""
    NFourSID = _nfoursid()
    sid = NFourSID(pd.DataFrame({"u": u, "y": y}), output_columns=["y"],
                   input_columns=["u"], num_block_rows=rows)
    sid.subspace_identification()
    gamma = np.asarray(sid.R32_decomposition.left_orthogonal, dtype=float)[:, :order]
    return np.linalg.lstsq(gamma[:-1], gamma[1:], rcond=None)[0]


class Subspace(IdentifierBase):
    name = "subspace"
    description = "N4SID/PO-MOESP subspace method (nfoursid), poles to continuous time"
    option_spec = {
        "intersample": INTERSAMPLE,
        "num_block_rows": Option("int", lo=2, hi=1000, nullable=True,
                                 help="block rows of the Hankel matrices (default: the deepest "
                                      "the input excites, from min(N/8, 50) down to "
                                      "max(2n+2, 10))"),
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
        rows = block_rows(u, n, num_block_rows)
        z = np.linalg.eigvals(pomoesp_a(u, y, n, rows))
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
                      poles="PO-MOESP: shift invariance of the observability matrix",
                      discrete_poles=[[float(v.real), float(v.imag)] for v in z],
                      continuous_poles=[[float(v.real), float(v.imag)] for v in s],
                      rmse=float(np.sqrt(resid @ resid / y.size)),
                      numerator="least squares with the subspace poles, under the hold"),
        )
