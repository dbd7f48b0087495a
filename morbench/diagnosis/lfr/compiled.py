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

try:  # pragma: no cover - which branch runs depends on the install
    import numba

    #: compiled and inlined into its caller at numba's IR level: the calls of the chain and of
    #: the small loops below cost about as much as the arithmetic otherwise (the sweep
    #: measured 2x faster); not cached, like the sweep that uses them
    inline = numba.njit(inline="always")
except ImportError:  # pragma: no cover
    inline = njit

__all__ = ["etd_step", "right_hand_side", "sweep_smooth"]

_CHAINS: dict[tuple, Callable] = {}


@njit
def _no_force(pos, vel, X, s, P, idx, dxi, skip):
    return 0.0


def _link(prev: Callable, force: Callable, rate: Callable, j: int) -> Callable:
    """``prev`` plus effect ``j``: its force added (unless ``skip`` and the effect sticks),
    its rates written (``idx[3j], idx[3j+1], idx[3j+2]``: where the effect's memory states
    start in ``X``, where its parameters start in ``P``, whether it sticks; indices, not
    slices: a slice is an array made at every call)."""

    @inline
    def link(pos, vel, X, s, P, idx, dxi, skip):
        w = prev(pos, vel, X, s, P, idx, dxi, skip)
        m0, p0 = idx[3 * j], idx[3 * j + 1]
        if not (skip and idx[3 * j + 2]):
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


@inline
def _N(rhs, W, r, s, P, idx, lay):
    """``N(X)`` of the simulator's (1), ``X = W[r]``, into ``W[r + 1]``, written where it is
    not zero: minus the force at the mass's row (zero while stuck), the memory rates at ``n:``
    (``lay = (n, row, pos, vel, sticks)``, ``pos < 0`` when the mass has no position state;
    ``idx`` holds state indices).  Rows of one work array, not slices: a slice is an array
    made at every call."""
    n, row, ip, iv = lay[0], lay[1], lay[2], lay[3]
    X, nz = W[r], W[r + 1]
    for i in range(n, nz.size):
        nz[i] = 0.0
    pos = X[ip] if ip >= 0 else 0.0
    w = rhs(pos, X[iv], X, s, P, idx, nz, False)
    nz[row] = 0.0 if (s == 0.0 and lay[4] != 0) else -w


@inline
def _mv(C, w, t, W, src, dst):  # W[dst] = C[w, t] @ W[src]
    k = W.shape[1]
    for i in range(k):
        acc = 0.0
        for j in range(k):
            acc += C[w, t, i, j] * W[src, j]
        W[dst, i] = acc


@inline
def _mn(C, w, t, W, src, dst, lay):  # W[dst] += C[w, t] @ W[src], N: nonzero at row and n:
    n, row = lay[0], lay[1]
    k = W.shape[1]
    for i in range(k):
        acc = C[w, t, i, row] * W[src, row]
        for j in range(n, k):
            acc += C[w, t, i, j] * W[src, j]
        W[dst, i] += acc




@inline
def etd_step(rhs, W, v0, dv, C, V, w, s, P, idx, lay):
    """One ETDRK4 step from ``W[0]`` into ``W[10]``, the direction ``s`` (the engine's
    ``_Engine.etd``, the same stages: ``C[w]`` holds ``E, Eh, P, W0, W1, W2``, ``V[w]``
    ``b1, b2, bh1, bh2``; the products with ``N`` over its nonzero columns only)."""
    k = W.shape[1]
    _N(rhs, W, 0, s, P, idx, lay)
    _mv(C, w, 1, W, 0, 8)
    for i in range(k):
        W[8, i] = W[8, i] + V[w, 2, i] * v0 + V[w, 3, i] * (0.5 * dv)
        W[2, i] = W[8, i]
    _mn(C, w, 2, W, 1, 2, lay)
    _N(rhs, W, 2, s, P, idx, lay)
    for i in range(k):
        W[4, i] = W[8, i]
    _mn(C, w, 2, W, 3, 4, lay)
    _N(rhs, W, 4, s, P, idx, lay)
    for i in range(k):
        W[9, i] = 2.0 * W[5, i] - W[1, i]
    _mv(C, w, 1, W, 2, 6)
    for i in range(k):
        W[6, i] += V[w, 2, i] * (v0 + 0.5 * dv) + V[w, 3, i] * (0.5 * dv)
    _mn(C, w, 2, W, 9, 6, lay)
    _N(rhs, W, 6, s, P, idx, lay)
    for i in range(k):
        W[9, i] = W[3, i] + W[5, i]
    _mv(C, w, 0, W, 0, 10)
    for i in range(k):
        W[10, i] += V[w, 0, i] * v0 + V[w, 1, i] * dv
    _mn(C, w, 3, W, 1, 10, lay)
    _mn(C, w, 4, W, 9, 10, lay)
    _mn(C, w, 5, W, 7, 10, lay)


@njit
def sweep_smooth(rhs, P, idx, lay, C, V, which, ns, va, vb, sample, X0, N):
    """Every knot interval ``q`` in ``ns[q]`` ETDRK4 substeps with the matrices ``C[which[q]]``
    and vectors ``V[which[q]]``; the states at the samples (``sample[q]``: the sample the
    interval ends on, or -1), NaN from where the state left 1e150 (the engine's ``sweep``)."""
    k = X0.size
    out = np.full((N, k), np.nan)
    W = np.zeros((11, k))
    for i in range(k):
        W[0, i] = X0[i]
        out[0, i] = X0[i]
    for q in range(ns.size):
        w = which[q]
        dv = (vb[q] - va[q]) / ns[q]
        for j in range(ns[q]):
            v0 = va[q] + dv * j
            etd_step(rhs, W, v0, dv, C, V, w, 1.0, P, idx, lay)
            for i in range(k):
                W[0, i] = W[10, i]
        for i in range(k):
            if not abs(W[0, i]) < 1e150:
                return out
        if sample[q] >= 0:
            for i in range(k):
                out[sample[q], i] = W[0, i]
    return out
