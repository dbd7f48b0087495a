"""The compiled path of the simulator: ETDRK4 sweeps over flat float arrays, with numba.

The engine (:mod:`~morbench.diagnosis.lfr.simulate`) sets the substeps and the ETDRK4
matrices; the sweep over the knot intervals, the hot loop, runs here.  No effect kind is named:
an internal effect that offers a compiled path gives its ``phi`` and ``g`` as two
:func:`~morbench.diagnosis.jit.njit` functions over flat arrays
(:attr:`~morbench.diagnosis.lfr.effect.Effect.jit_force`, ``w = force(pos, vel, xi, i, s, p,
j)``, and :attr:`~morbench.diagnosis.lfr.effect.Effect.jit_rate`, ``rate(pos, vel, xi, i, s,
p, j, dxi)`` writing ``dxi[i:]``; its memory states are ``xi[i:]``, its parameters
``p[j:]`` in :attr:`~morbench.diagnosis.lfr.effect.Effect.names` order), and
:func:`right_hand_side` chains them into one compiled ``N(X, s)`` of the model
(one closure per effect, compiled once per process and per tuple of effect functions: a
numba function that takes another as an argument is not cached across processes).

``NUMBA_DISABLE_JIT=1`` runs the same source uncompiled (numba's own switch).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from ..jit import njit

__all__ = ["right_hand_side", "sweep_smooth"]

_CHAINS: dict[tuple, Callable] = {}


@njit
def _no_force(pos, vel, X, s, P, idx, dxi):
    return 0.0


def _link(prev: Callable, force: Callable, rate: Callable, j: int) -> Callable:
    """``prev`` plus effect ``j``: its force added, its rates written (``idx[2j], idx[2j+1]``:
    where the effect's memory states start in ``X`` and its parameters in ``P``; indices, not
    slices: a slice is an array made at every call)."""

    @njit
    def link(pos, vel, X, s, P, idx, dxi):
        w = prev(pos, vel, X, s, P, idx, dxi)
        m0, p0 = idx[2 * j], idx[2 * j + 1]
        w += force(pos, vel, X, m0, s, P, p0)
        rate(pos, vel, X, m0, s, P, p0, dxi)
        return w

    return link


def right_hand_side(pieces: Sequence[tuple[Callable, Callable]]) -> Callable:
    """The compiled sum of the effects' forces, with their rates, for ``(jit_force,
    jit_rate)`` per internal effect in model order (memoized per tuple of functions)."""
    key = tuple(pieces)
    chain = _CHAINS.get(key)
    if chain is None:
        chain = _no_force
        for j, (force, rate) in enumerate(pieces):
            chain = _link(chain, force, rate, j)
        _CHAINS[key] = chain
    return chain


@njit
def _N(rhs, X, s, P, idx, lay, nz):
    """``N(X)`` of the simulator's (1) into ``nz``, written where it is not zero: minus the
    force at the mass's row, the memory rates at ``n:`` (``lay = (n, row, pos, vel)``, ``pos <
    0`` when the mass has no position state; ``idx`` holds state indices)."""
    n, row, ip, iv = lay[0], lay[1], lay[2], lay[3]
    for i in range(n, nz.size):
        nz[i] = 0.0
    pos = X[ip] if ip >= 0 else 0.0
    nz[row] = -rhs(pos, X[iv], X, s, P, idx, nz)


@njit
def _mv(M, x, out):  # out = M @ x
    k = x.size
    for i in range(k):
        acc = 0.0
        for j in range(k):
            acc += M[i, j] * x[j]
        out[i] = acc


@njit
def _mn(M, nz, lay, out):  # out += M @ N, N nonzero at the mass's row and the memory rows
    n, row = lay[0], lay[1]
    for i in range(out.size):
        acc = M[i, row] * nz[row]
        for j in range(n, nz.size):
            acc += M[i, j] * nz[j]
        out[i] += acc


@njit
def _etd(rhs, X, v0, dv, c, vecs, s, P, idx, lay, work, nzs, Xn):
    """One ETDRK4 step (the engine's ``_Engine.etd``, the same stages: ``c`` holds ``E, Eh,
    P, W0, W1, W2``, ``vecs`` ``b1, b2, bh1, bh2``; the products with ``N`` over its nonzero
    columns only)."""
    k = X.size
    half, a, bb, cc = work[0], work[1], work[2], work[3]
    Nx, Na, Nb, Nc, tmp = nzs[0], nzs[1], nzs[2], nzs[3], nzs[4]
    _N(rhs, X, s, P, idx, lay, Nx)
    _mv(c[1], X, half)
    for i in range(k):
        half[i] = half[i] + vecs[2, i] * v0 + vecs[3, i] * (0.5 * dv)
        a[i] = half[i]
    _mn(c[2], Nx, lay, a)
    _N(rhs, a, s, P, idx, lay, Na)
    for i in range(k):
        bb[i] = half[i]
    _mn(c[2], Na, lay, bb)
    _N(rhs, bb, s, P, idx, lay, Nb)
    for i in range(k):
        tmp[i] = 2.0 * Nb[i] - Nx[i]
    _mv(c[1], a, cc)
    for i in range(k):
        cc[i] += vecs[2, i] * (v0 + 0.5 * dv) + vecs[3, i] * (0.5 * dv)
    _mn(c[2], tmp, lay, cc)
    _N(rhs, cc, s, P, idx, lay, Nc)
    for i in range(k):
        tmp[i] = Na[i] + Nb[i]
    _mv(c[0], X, Xn)
    for i in range(k):
        Xn[i] += vecs[0, i] * v0 + vecs[1, i] * dv
    _mn(c[3], Nx, lay, Xn)
    _mn(c[4], tmp, lay, Xn)
    _mn(c[5], Nc, lay, Xn)


@njit
def sweep_smooth(rhs, P, idx, lay, C, V, which, ns, va, vb, sample, X0, N):
    """Every knot interval ``q`` in ``ns[q]`` ETDRK4 substeps with the matrices ``C[which[q]]``
    and vectors ``V[which[q]]``; the states at the samples (``sample[q]``: the sample the
    interval ends on, or -1), NaN from where the state left 1e150 (the engine's ``sweep``)."""
    k = X0.size
    out = np.full((N, k), np.nan)
    X = X0.copy()
    Xn = np.empty(k)
    work = np.empty((4, k))
    nzs = np.zeros((5, k))
    for i in range(k):
        out[0, i] = X[i]
    for q in range(ns.size):
        c, vecs = C[which[q]], V[which[q]]
        dv = (vb[q] - va[q]) / ns[q]
        for j in range(ns[q]):
            v0 = va[q] + dv * j
            _etd(rhs, X, v0, dv, c, vecs, 1.0, P, idx, lay, work, nzs, Xn)
            for i in range(k):
                X[i] = Xn[i]
        for i in range(k):
            if not abs(X[i]) < 1e150:
                return out
        if sample[q] >= 0:
            for i in range(k):
                out[sample[q], i] = X[i]
    return out
