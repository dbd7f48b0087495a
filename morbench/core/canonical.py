"""Identifiable canonical forms of linear state-space models.

Two forms, both defined by the observability structure of the pair (A, C):

* **Denery's multi-output form** (Denery, NASA TN D-6468, 1971, chapter III, eqs. 3.9-3.19,
  figures 1-2): the first n linearly independent rows of the observability matrix
  ``O_b = [C; CA; ...; CA^{n-1}]`` (3.9), taken in the order c_1, c_2, ..., c_m, c_1 A, ...,
  give the structure ``p_i`` (how many of them involve row i of C).  With ``s_i`` of (3.13) the
  canonical F has a one on the superdiagonal of every column that is not an ``s_i`` column,
  free ``s_i`` columns except the zeros of (3.11), free G, and an H that is zero except
  ``h_{i,s_i} = 1`` and the free ``h_{j,s_i}`` of (3.12).  The transformation is (3.18)-(3.19).
  The parameters sit where the error-feedback gains K and L of chapter IV reach them, which is
  what the combined algorithm (:mod:`morbench.identification.quasilin`) needs.
* **Passeri's minimal-realization form** (Passeri, Iowa State PhD thesis, 1972, definitions
  3.2-3.3, eqs. 3.15-3.23): the state is the first n entries of ``[y(k); y(k+1); ...]``, so
  ``H = [I_p 0]`` and ``F = [0 I; F1 F2]``; the transformation is the first n rows of
  ``[H; HF; ...]`` (3.23).  It is the form :mod:`morbench.identification.passeri` identifies in.

Both are written out here (not taken from python-control, whose ``canonical_form`` offers the
SISO reachable/observable/modal forms only).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.signal as sig

from morbench.core.errors import MorbenchError

__all__ = [
    "CanonicalStructure", "denery_canonical", "denery_structure", "observability_structure",
    "passeri_canonical", "passeri_transform", "ss_theta",
]


def observability_structure(A: np.ndarray, C: np.ndarray, tol: float = 1e-9) -> tuple[int, ...]:
    """``p_i`` of Denery section 3.2: rows of ``O_b`` (3.9) kept in the order c_1 .. c_m, c_1 A, ...

    A row is kept when it is linearly independent of the rows kept before it (relative
    tolerance ``tol`` on the singular values).  Raises when the pair is not observable.
    """
    A = np.atleast_2d(np.asarray(A, dtype=float))
    C = np.atleast_2d(np.asarray(C, dtype=float))
    n, m = A.shape[0], C.shape[0]
    kept: list[np.ndarray] = []
    p = [0] * m
    alive = [True] * m
    row = C.copy()
    for _ in range(n):
        for i in range(m):
            if not alive[i] or len(kept) == n:
                continue
            trial = np.vstack([*kept, row[i]])
            s = np.linalg.svd(trial, compute_uv=False)
            if s[-1] > tol * max(s[0], 1e-300):
                kept.append(row[i].copy())
                p[i] += 1
            else:
                alive[i] = False  # c_i A^k dependent -> every higher power is too
        row = row @ A
    if len(kept) < n:
        raise MorbenchError(
            f"the pair (A, C) is not observable (rank {len(kept)} < n = {n}); "
            "identify a minimal realization of the observed part")
    return tuple(p)


@dataclass(frozen=True)
class CanonicalStructure:
    """Where Denery's canonical form has free parameters (chapter III, figure 1).

    Attributes
    ----------
    p : tuple of int
        The structure ``p_1 .. p_m`` (sum n).
    s : tuple of int
        Zero-based ``s_i - 1`` of (3.13): the free columns of F.
    F_free, H_free : numpy.ndarray of bool
        Free entries of F (n x n) and H (m x n); every G entry is free.
    F_fixed, H_fixed : numpy.ndarray
        The values of the fixed entries (ones on the superdiagonal of F, ``h_{i,s_i} = 1``).
    """

    p: tuple[int, ...]
    s: tuple[int, ...]
    F_free: np.ndarray
    H_free: np.ndarray
    F_fixed: np.ndarray
    H_fixed: np.ndarray

    @property
    def n(self) -> int:
        return int(sum(self.p))

    @property
    def m(self) -> int:
        return len(self.p)

    def K_free(self) -> np.ndarray:
        """Free entries of the gain K (n x m): K[:, i] reaches the free s_i column of F."""
        K = np.zeros((self.n, self.m), dtype=bool)
        for i, si in enumerate(self.s):
            K[:, i] = self.F_free[:, si]
        return K

    def L_free(self) -> np.ndarray:
        """Free entries of L (m x m): L[j, i] reaches the free h_{j,s_i} (example 4.1)."""
        L = np.zeros((self.m, self.m), dtype=bool)
        for i, si in enumerate(self.s):
            L[:, i] = self.H_free[:, si]
        return L

    def count(self) -> int:
        """Free parameters of F and H (G adds n per input): at most n m (section 3.1)."""
        return int(self.F_free.sum() + self.H_free.sum())


def denery_structure(p: tuple[int, ...] | list[int]) -> CanonicalStructure:
    """The free/fixed pattern of Denery's canonical form for the structure ``p`` (figure 1).

    F: column j not an s_i column has a one at row j-1 (3.26); s_i columns free except
    ``f_{s_j+k, s_i} = 0`` for k = 0 .. p_j - p_i - 1 when p_i < p_j - k (3.11).
    H: ``h_{i,s_i} = 1``, ``h_{j,s_i}`` free for j > i with p_j < p_i, zero otherwise
    (Assertion 3.1 and (3.12)).
    """
    p = tuple(int(v) for v in p)
    if not p or min(p) < 1:
        raise MorbenchError(f"a canonical structure needs every p_i >= 1, got {list(p)}")
    n, m = sum(p), len(p)
    s = tuple(int(sum(p[:i])) for i in range(m))
    s_set = set(s)
    F_free = np.zeros((n, n), dtype=bool)
    F_fixed = np.zeros((n, n))
    for j in range(n):
        if j in s_set:
            F_free[:, j] = True
        else:
            F_fixed[j - 1, j] = 1.0
    for i in range(m):
        for j in range(m):
            for k in range(max(0, p[j] - p[i])):
                F_free[s[j] + k, s[i]] = False  # (3.11)
    H_free = np.zeros((m, n), dtype=bool)
    H_fixed = np.zeros((m, n))
    for i in range(m):
        H_fixed[i, s[i]] = 1.0
        for j in range(i + 1, m):
            if p[j] < p[i]:
                H_free[j, s[i]] = True  # (3.12) leaves these
    return CanonicalStructure(p, s, F_free, H_free, F_fixed, H_fixed)


def _ss_arrays(A, B, C) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    A = np.atleast_2d(np.asarray(A, dtype=float))
    B = np.asarray(B, dtype=float).reshape(A.shape[0], -1)
    C = np.asarray(C, dtype=float).reshape(-1, A.shape[0])
    return A, B, C


def denery_canonical(A, B, C, p: tuple[int, ...] | None = None):
    """Transform (A, B, C) into Denery's canonical form (3.18)-(3.19).

    Returns ``(F, G, H, structure)`` with ``F = T A T^-1``, ``G = T B``, ``H = C T^-1`` (3.4).
    ``p`` defaults to :func:`observability_structure`; a given ``p`` must match the output count
    and the order, and its rows of ``O_b`` must be independent.
    """
    A, B, C = _ss_arrays(A, B, C)
    n, m = A.shape[0], C.shape[0]
    if p is None:
        p = observability_structure(A, C)
    p = tuple(int(v) for v in p)
    if len(p) != m:
        raise MorbenchError(
            f"the canonical structure {list(p)} has {len(p)} entries but the model has {m} "
            "outputs; give one p_i per output")
    if sum(p) != n:
        raise MorbenchError(f"the canonical structure {list(p)} sums to {sum(p)}, not n = {n}")
    rows = [C[i] @ np.linalg.matrix_power(A, k) for i in range(m) for k in range(p[i])]
    P = np.vstack(rows)  # (3.18)
    if np.linalg.matrix_rank(P) < n:
        raise MorbenchError(
            f"the rows of O_b selected by the structure {list(p)} are dependent; "
            "choose the structure of the first n independent rows (observability_structure)")
    Q = np.linalg.inv(P)
    cols = []
    z = np.cumsum(p)  # z_i, one-based
    for i in range(m):
        q = Q[:, z[i] - 1]
        cols += [np.linalg.matrix_power(A, k) @ q for k in range(p[i] - 1, -1, -1)]
    Tinv = np.column_stack(cols)  # (3.19)
    T = np.linalg.inv(Tinv)
    return T @ A @ Tinv, T @ B, C @ Tinv, denery_structure(p)


def passeri_transform(F, H) -> np.ndarray:
    """The matrix of (3.23): the first n independent rows of ``[H; HF; HF^2; ...]`` in order.

    Passeri's form needs these to be the first n rows (rank H = p and the first n rows of the
    observability matrix independent); otherwise it is refused.
    """
    F = np.atleast_2d(np.asarray(F, dtype=float))
    H = np.atleast_2d(np.asarray(H, dtype=float))
    n, p = F.shape[0], H.shape[0]
    blocks = [H @ np.linalg.matrix_power(F, k) for k in range(-(-n // p))]
    Tr = np.vstack(blocks)[:n]
    if np.linalg.matrix_rank(Tr) < n:
        raise MorbenchError(
            "the first n rows of [H; HF; ...] are dependent: Passeri's canonical form "
            "(definition 3.3) needs them independent (reorder the outputs)")
    return Tr


def passeri_canonical(F, G, H):
    """(F, G, H) in Passeri's canonical coordinates x' = A x (3.22)-(3.23): returns (F, G, H)."""
    F, G, H = _ss_arrays(F, G, H)
    Tr = passeri_transform(F, H)
    Ti = np.linalg.inv(Tr)
    return Tr @ F @ Ti, Tr @ G, H @ Ti


def ss_theta(F, G, H) -> tuple[np.ndarray, list[str]]:
    """``theta`` of :mod:`morbench.identifiers` for (F, G, H): common monic denominator, then
    the numerators (degree n-1) output-major, input by input."""
    F, G, H = _ss_arrays(F, G, H)
    n, r = G.shape
    p = H.shape[0]
    den = np.poly(F) if n else np.array([1.0])
    a = den[1:][::-1].real
    names = [f"a{i}" for i in range(n)]
    bs = []
    nums = []
    for j in range(r):
        num, _ = sig.ss2tf(F, G[:, [j]], H, np.zeros((p, 1)))
        nums.append(np.atleast_2d(num))
    for i in range(p):
        for j in range(r):
            b = nums[j][i][1:][::-1]
            bs.append(b)
            tag = "" if p == 1 and r == 1 else f"_y{i + 1}u{j + 1}"
            names += [f"b{k}{tag}" for k in range(n)]
    return np.concatenate([a, *bs]), names
