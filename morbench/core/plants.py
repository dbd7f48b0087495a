"""Plants of any size: dense python-control systems, sparse descriptor models, or a frequency
response you can evaluate.

* :class:`SparsePlant` -- ``E x' = A x + B u, y = C x + D u`` with ``scipy.sparse`` matrices
  (``E`` optional, SISO).  Built directly, from a pyMOR ``LTIModel``
  (:meth:`SparsePlant.from_pymor`) or by :func:`as_plant`.  It is *callable* like a
  python-control system (``plant(s)`` = ``C (sE - A)^-1 B + D`` at complex ``s``), so every
  score and reducer that only samples the frequency response (SER_f, AWLS/WLS/LS from lines,
  AAA, FF-Pade, vector fitting, Loewner) takes it without densifying.  Each frequency costs
  one sparse solve: a banded LAPACK solve (``scipy.linalg.solve_banded``, no symbolic
  analysis, no fill beyond the band) when ``sE - A`` is banded, else one SuperLU
  factorization (``scipy.sparse.linalg.splu``); frequencies can be spread over threads
  (:func:`morbench.core.executors.map_ordered`, the executor the grid uses: same values, in order).
  :meth:`SparsePlant.solve` gives the solutions themselves, ``(sE - A)^-1 B`` and
  ``(sE - A)^-H C^T``, for the low-rank Gramians of :mod:`morbench.core.lowrank`.
* :class:`FrequencyResponsePlant` -- only ``H(jw)`` (a callable): for the methods that sample.
* A method that needs the matrices densifies through :meth:`SparsePlant.to_statespace`, which
  refuses above a memory limit (``max_dense_mb``, default :data:`MAX_DENSE_MB`, raisable by
  argument or the environment variable ``MORBENCH_MAX_DENSE_MB``) with a message that names
  the sparse alternative.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import control as ct
import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from morbench.core.errors import MorbenchError

__all__ = ["MAX_DENSE_MB", "FrequencyResponsePlant", "SparsePlant", "as_dense", "as_plant",
           "is_large"]

#: Largest dense copy (MB) a method may make of a sparse plant unless the user raises it.
MAX_DENSE_MB = 512.0

#: Widest band (lower + upper diagonals) solved by the banded LAPACK path.
_MAX_BAND = 32


def _limit_mb(max_dense_mb: float | None) -> float:
    if max_dense_mb is not None:
        return float(max_dense_mb)
    env = os.environ.get("MORBENCH_MAX_DENSE_MB")
    if env:
        try:
            return float(env)
        except ValueError:
            raise MorbenchError(
                f"MORBENCH_MAX_DENSE_MB must be a number of megabytes, got {env!r}"
            ) from None
    return MAX_DENSE_MB


@dataclass(frozen=True, eq=False)
class SparsePlant:
    """A SISO descriptor model with sparse matrices: ``E x' = A x + B u``, ``y = C x + D u``.

    Parameters
    ----------
    A : (n, n) sparse or dense array
    B : (n, 1), C : (1, n), D : (1, 1) (default 0)
    E : (n, n), optional (identity when omitted)
    workers : int
        Threads used to evaluate many frequencies at once (default 1).
    max_dense_mb : float, optional
        This plant's limit on a dense copy (default: :data:`MAX_DENSE_MB` or the environment
        variable ``MORBENCH_MAX_DENSE_MB``); an explicit ``max_dense_mb`` argument of
        :meth:`to_statespace` overrides it.
    """

    A: Any
    B: Any
    C: Any
    D: Any = None
    E: Any = None
    workers: int = 1
    max_dense_mb: float | None = None

    def __post_init__(self) -> None:
        a = sp.csr_matrix(self.A, dtype=float)
        n = a.shape[0]
        if a.shape != (n, n) or n < 1:
            raise MorbenchError(f"A must be square, got shape {a.shape}")
        b = np.asarray(sp.csr_matrix(self.B).toarray() if sp.issparse(self.B) else self.B,
                       dtype=float).reshape(-1)
        c = np.asarray(sp.csr_matrix(self.C).toarray() if sp.issparse(self.C) else self.C,
                       dtype=float).reshape(-1)
        if b.size != n or c.size != n:
            raise MorbenchError(
                f"a SISO sparse plant needs B (n, 1) and C (1, n) with n = {n}; got B with "
                f"{b.size} and C with {c.size} entries (MIMO plants are not supported)"
            )
        d = 0.0 if self.D is None else float(np.asarray(
            self.D.toarray() if sp.issparse(self.D) else self.D, dtype=float).reshape(-1)[0])
        e = None if self.E is None else sp.csr_matrix(self.E, dtype=float)
        if e is not None and e.shape != (n, n):
            raise MorbenchError(f"E must be {n} x {n} like A, got {e.shape}")
        for name, m in (("A", a.data), ("B", b), ("C", c), ("E", None if e is None else e.data)):
            if m is not None and not np.all(np.isfinite(m)):
                raise MorbenchError(f"the sparse plant's {name} has NaN or inf entries")
        if not math.isfinite(d):
            raise MorbenchError("the sparse plant's D is not finite")
        if not isinstance(self.workers, int) or self.workers < 1:
            raise MorbenchError(f"workers must be a positive integer, got {self.workers!r}")
        object.__setattr__(self, "A", a)
        object.__setattr__(self, "B", b)
        object.__setattr__(self, "C", c)
        object.__setattr__(self, "D", d)
        object.__setattr__(self, "E", e)
        lo, up = _bandwidth(a, e)
        object.__setattr__(self, "_band", (lo, up))
        if lo + up <= _MAX_BAND:  # banded storage of A and E, once: each shift is then O(n)
            eye = sp.identity(n, format="csr") if e is None else e
            object.__setattr__(self, "_ab", (_banded(a, lo, up), _banded(eye, lo, up)))
        if self.max_dense_mb is not None and not float(self.max_dense_mb) >= 0:
            raise MorbenchError(
                f"max_dense_mb must be a non-negative number of MB, got {self.max_dense_mb!r}")

    # -- what python-control systems also have
    ninputs = 1
    noutputs = 1
    dt = 0

    @property
    def nstates(self) -> int:
        return int(self.A.shape[0])

    @classmethod
    def from_pymor(cls, model: Any, workers: int = 1) -> SparsePlant:
        """From a pyMOR ``LTIModel`` (its matrices, kept sparse)."""
        a, b, c, d, e = model.to_abcde_matrices()
        if b.shape[1] != 1 or c.shape[0] != 1:
            raise MorbenchError(
                f"a SISO plant is needed, the pyMOR model has {c.shape[0]} outputs x "
                f"{b.shape[1]} inputs"
            )
        if e is not None and sp.issparse(e):
            ident = sp.identity(e.shape[0], format="csr")
            if (abs(e - ident)).max() == 0:
                e = None
        return cls(a, b, c, d, e, workers=workers)

    def to_pymor(self) -> Any:
        """This plant as a pyMOR ``LTIModel`` (sparse operators; needs ``morbench[peers]``)."""
        try:
            from pymor.models.iosys import LTIModel
        except ImportError:
            raise MorbenchError("pyMOR is needed: pip install 'morbench[peers]'") from None
        return LTIModel.from_matrices(
            sp.csc_matrix(self.A), sp.csc_matrix(self.B.reshape(-1, 1)),
            sp.csc_matrix(self.C.reshape(1, -1)),
            None if self.D == 0 else np.array([[self.D]]),
            None if self.E is None else sp.csc_matrix(self.E),
        )

    def __call__(self, s: Any) -> np.ndarray:
        """``H(s) = C (sE - A)^-1 B + D`` at complex ``s`` (scalar or array): one solve each."""
        from morbench.core.executors import map_ordered

        s_arr = np.asarray(s, dtype=complex)
        flat = s_arr.reshape(-1)
        if self.workers > 1 and flat.size > 1:
            chunks = np.array_split(flat, min(self.workers, flat.size))
            out = np.concatenate(map_ordered(self._evaluate, chunks, workers=self.workers,
                                             threads=True))
        else:
            out = self._evaluate(flat)
        return out.reshape(s_arr.shape) if s_arr.ndim else out[0]

    def _evaluate(self, svals: np.ndarray) -> np.ndarray:
        return np.array([self.C @ self.solve(si)[0] + self.D for si in svals], dtype=complex)

    def solve(self, s: complex, adjoint: bool = False) -> tuple[np.ndarray, np.ndarray | None]:
        """``x = (sE - A)^-1 B`` and, with ``adjoint``, ``y = (sE - A)^-H C^T``.

        Banded ``sE - A``: LAPACK's banded solvers through ``scipy.linalg.solve_banded`` (``gtsv``
        for a tridiagonal matrix, ``gbsv`` otherwise; no symbolic analysis, O(n)), the adjoint
        with the banded storage of ``A^T``, ``E^T``; else one SuperLU factorization for both.
        """
        banded = getattr(self, "_ab", None)
        if banded is not None:
            lo, up = self._band  # type: ignore[attr-defined]
            ab_a, ab_e = banded
            x = sla.solve_banded((lo, up), s * ab_e - ab_a, self.B.astype(complex),
                                 overwrite_ab=True, check_finite=False)
            if not adjoint:
                return x, None
            abt = getattr(self, "_abt", None)
            if abt is None:  # A^T, E^T in banded storage, once
                eye = sp.identity(self.nstates, format="csr") if self.E is None else self.E
                abt = (_banded(self.A.T, up, lo), _banded(eye.T, up, lo))
                object.__setattr__(self, "_abt", abt)
            y = sla.solve_banded((up, lo), np.conj(s) * abt[1] - abt[0],
                                 self.C.astype(complex), overwrite_ab=True, check_finite=False)
            return x, y
        ident = sp.identity(self.nstates, format="csc") if self.E is None else self.E
        lu = spla.splu(sp.csc_matrix(s * ident - self.A, dtype=complex))
        b = self.B.astype(complex)
        return lu.solve(b), (lu.solve(self.C.astype(complex), trans="H") if adjoint else None)

    def taylor_coefficients(self, k: int) -> np.ndarray:
        """``c_0..c_{k-1}`` of ``H(s) = sum c_i s^i`` about s = 0 (time moments) by one sparse LU
        of A: ``(sE - A)^-1 = -sum_i s^i (A^-1 E)^i A^-1``, so ``c_0 = D - C A^-1 B`` and
        ``c_i = -C (A^-1 E)^i A^-1 B``."""
        try:
            lu = spla.splu(sp.csc_matrix(self.A))
        except RuntimeError:
            raise MorbenchError(
                "A is singular (a pole at s = 0): the plant has no Taylor series there"
            ) from None
        v = lu.solve(self.B)
        out = np.empty(int(k))
        for i in range(int(k)):
            out[i] = -float(self.C @ v) + (self.D if i == 0 else 0.0)
            v = lu.solve(v if self.E is None else self.E @ v)
        return out

    def dcgain(self) -> float:
        """``H(0) = D - C A^-1 B`` (one sparse solve)."""
        return float(np.real(self(0.0)))

    def dense_mb(self) -> float:
        """Memory of a dense copy of A (and E), MB."""
        return self.nstates**2 * 8 * (1 if self.E is None else 2) / 1e6

    def to_statespace(self, max_dense_mb: float | None = None, *, why: str = "") -> ct.StateSpace:
        """A dense ``control.StateSpace`` (E folded into A, B), refused above the memory limit."""
        limit = _limit_mb(self.max_dense_mb if max_dense_mb is None else max_dense_mb)
        if self.dense_mb() > limit:
            raise MorbenchError(
                f"{why or 'this method'} needs the plant's matrices dense: "
                f"{self.dense_mb():.0f} MB for {self.nstates} states, above the "
                f"{limit:.0f} MB limit. Use a method that works from the sparse model (awls, "
                "wls, ls, aaa, vf, loewner, irka, bt, flbt), or raise the limit "
                "(max_dense_mb=..., or MORBENCH_MAX_DENSE_MB)"
            )
        a = self.A.toarray()
        b = self.B.reshape(-1, 1)
        if self.E is not None:
            e = self.E.toarray()
            a, b = np.linalg.solve(e, a), np.linalg.solve(e, b)
        return ct.ss(a, b, self.C.reshape(1, -1), np.array([[self.D]]))

    def __repr__(self) -> str:
        kind = "descriptor" if self.E is not None else "standard"
        return f"<SparsePlant {self.nstates} states, nnz(A) = {self.A.nnz}, {kind}>"


def _bandwidth(a: sp.csr_matrix, e: sp.csr_matrix | None) -> tuple[int, int]:
    m = a if e is None else (abs(a) + abs(e)).tocsr()
    coo = m.tocoo()
    if coo.nnz == 0:
        return 0, 0
    diff = coo.col.astype(np.int64) - coo.row.astype(np.int64)
    return int(max(0, -diff.min())), int(max(0, diff.max()))


def _banded(m: Any, lo: int, up: int) -> np.ndarray:
    """LAPACK banded storage ``ab[up + i - j, j] = m[i, j]`` of a sparse matrix."""
    coo = sp.coo_matrix(m)
    ab = np.zeros((lo + up + 1, m.shape[0]))
    ab[up + coo.row - coo.col, coo.col] = coo.data
    return ab


@dataclass(frozen=True, eq=False)
class FrequencyResponsePlant:
    """A plant known only through its frequency response ``H(jw)``.

    ``response(w)`` takes an array of frequencies (rad/s) and returns ``H(jw)``; ``nstates``
    (optional) is the order the reduction order is checked against.
    """

    response: Callable[[np.ndarray], Any]
    nstates: int | None = None
    ninputs = 1
    noutputs = 1
    dt = 0

    def __call__(self, s: Any) -> np.ndarray:
        s_arr = np.asarray(s, dtype=complex)
        if np.any(np.abs(s_arr.real) > 1e-12 * np.maximum(np.abs(s_arr), 1.0)):
            raise MorbenchError("a frequency-response plant is known on the imaginary axis only")
        h = np.asarray(self.response(s_arr.imag.reshape(-1)), dtype=complex).reshape(-1)
        if h.size != s_arr.size or not np.all(np.isfinite(h)):
            raise MorbenchError("the frequency-response callable must return one finite value "
                                "per frequency")
        return h.reshape(s_arr.shape) if s_arr.ndim else h[0]

    def to_statespace(self, max_dense_mb: float | None = None, *, why: str = "") -> ct.StateSpace:
        raise MorbenchError(
            f"{why or 'this method'} needs a state-space model; this plant is only a frequency "
            "response. Use a method that samples it (awls, wls, ls, aaa, vf, loewner)"
        )


def as_plant(obj: Any) -> Any:
    """A plant any morbench function takes: python-control systems and :class:`SparsePlant` /
    :class:`FrequencyResponsePlant` pass through, a pyMOR ``LTIModel`` or a tuple
    ``(A, B, C[, D[, E]])`` of (sparse) matrices becomes a :class:`SparsePlant`, a callable a
    :class:`FrequencyResponsePlant`."""
    if isinstance(obj, ct.LTI | SparsePlant | FrequencyResponsePlant):
        return obj
    if type(obj).__name__ == "LTIModel" and hasattr(obj, "to_abcde_matrices"):
        return SparsePlant.from_pymor(obj)
    if isinstance(obj, tuple) and 3 <= len(obj) <= 5:
        return SparsePlant(*obj)
    if callable(obj):
        return FrequencyResponsePlant(obj)
    raise MorbenchError(
        f"not a plant: {type(obj).__name__}; give a python-control system, a SparsePlant, a "
        "pyMOR LTIModel, (A, B, C[, D[, E]]) matrices or a frequency-response callable"
    )


def is_large(plant: Any) -> bool:
    """True for the plants that are not python-control systems (sparse or response-only)."""
    return isinstance(plant, SparsePlant | FrequencyResponsePlant)


def as_dense(plant: Any, method: str) -> Any:
    """``plant`` itself when it is a python-control system, else its dense state space (for a
    method that needs the matrices), refused above the memory limit with the reason."""
    if not is_large(plant):
        return plant
    return plant.to_statespace(why=f"{method} (it needs the plant's matrices)")
