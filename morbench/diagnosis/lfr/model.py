"""The grey-box model: a linear part with effects at declared places, in the nonlinear LFR form.

Assembled from a :class:`~morbench.diagnosis.lfr.linear.LinearPart` (any order, poles at zero
allowed, one marked mass) and a list of :class:`~morbench.diagnosis.lfr.effect.Effect`::

    u -> input maps f (in list order) -> input blocks (in series) -> linear part, with the
      internal forces w on its mass -> output blocks (in series) -> output maps h -> y

which is the LFR form (Schoukens, Vanbeylen, Pintelon)::

    x'  = A x + B v + E w,   y_lin = C x + D v + F w,   z = G x + H v,   w = phi(z, xi)   (1)
    xi' = g(z, xi),          y = h(y_lin),              v = f(u)                          (2)

with ``A, B, C, D`` the series connection of the input blocks, the linear part and the output
blocks; ``E = -e_row`` (the forces enter the mass equation with a minus sign), ``G`` the two
rows reading the mass's position and velocity (``z = (x_pos, x_vel)``), ``F = 0`` and ``H = 0``
(no effect here reads the input directly or adds a force to the output: static maps on ``v``
and ``y_lin`` take those places).  ``phi`` is the sum of the internal effects' forces and ``xi``
stacks their memory states, each effect owning a slice (:attr:`GreyBox.memory`).

Two generic extensions (:mod:`~morbench.diagnosis.lfr.effect`): an internal force given
``state=i`` acts on state ``i`` of the linear part, not on the mass (it reads that state, enters
its equation as ``- w`` and, with ``into=j``, state ``j``'s as ``+ w``): :attr:`GreyBox.sites`
lists, per internal force, the path's indices ``(pos, read, row, into)``, and for such forces
the columns of ``E`` and the rows of ``G`` are theirs, not the mass's (``lfr()`` describes the
mass's forces only).  An input effect that acts in time (a delay, a play) makes the model
*timed*: the whole input path is then carried as knot intervals (:meth:`GreyBox.input_knots`,
:mod:`~morbench.diagnosis.lfr.knots`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from morbench.core.errors import MorbenchError

from . import knots as kn
from .effect import PLACES, Effect
from .linear import LinearPart

__all__ = ["GreyBox", "LFR"]


@dataclass(frozen=True)
class LFR:
    """The matrices of (1): shapes (n, n), (n,), (n,), scalar, (n,), scalar, (2, n), (2,)."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: float
    E: np.ndarray
    F: float
    G: np.ndarray
    H: np.ndarray


class GreyBox:
    """A linear part with effects (see the module docstring).

    Parameters
    ----------
    linear : the linear part (its marked mass takes the internal forces).
    effects : effects at any place; within a place they act in list order.
    """

    def __init__(self, linear: LinearPart, effects: Sequence[Effect] = ()) -> None:
        if not isinstance(linear, LinearPart):
            raise MorbenchError("the grey-box model needs a LinearPart; build one with "
                                "LinearPart.from_tf(num, den)")
        for e in effects:
            if not isinstance(e, Effect) or e.place not in PLACES:
                raise MorbenchError(f"{e!r} is not an effect at one of the places {PLACES}")
        self.linear = linear
        self.effects = tuple(effects)
        self.inputs = tuple(e for e in self.effects if e.place == "input")
        self.forces = tuple(e for e in self.effects if e.place == "internal")
        self.outputs = tuple(e for e in self.effects if e.place == "output")
        for e in self.forces:
            why = _check_site(linear, e)
            if why:
                raise MorbenchError(f"effect '{e.kind}' cannot act on this linear part: {why}")
        if any(e.clamps for e in self.forces) and self.switches:
            raise MorbenchError("a clamp combines with smooth forces only (no friction, "
                                "hysteresis or velocity switches beside it in this version)")
        self.path = self._assemble()
        self.timed = any(e.acts_in_time for e in self.inputs)
        self.targeted = any(e.state is not None for e in self.forces)
        shift = self.path.order - linear.order - sum(
            b.order for b in (e.block() for e in self.outputs) if b is not None)
        p = self.path
        #: per internal force: (position read or None, state read, row it enters as - w,
        #: row it enters as + w or None), indices of the path's state
        self.sites: list[tuple[int | None, int, int, int | None]] = [
            (p.pos, p.vel, p.row, None) if e.state is None else
            (None, e.state + shift, e.state + shift,
             None if e.into is None else e.into + shift) for e in self.forces]
        self.memory: list[slice] = []
        i = 0
        for e in self.forces:
            self.memory.append(slice(i, i + e.memory))
            i += e.memory
        self.n_memory = i

    def _assemble(self) -> LinearPart:
        part = self.linear
        for e in reversed(self.inputs):
            b = e.block()
            if b is not None:
                part = b.series(part)
        for e in self.outputs:
            b = e.block()
            if b is not None:
                part = part.series(b)
        return part

    @property
    def order(self) -> int:
        """States of the linear path (blocks included), without the memory states."""
        return self.path.order

    @property
    def sticks(self) -> bool:
        """A force is set-valued at rest (stick-slip events)."""
        return any(e.sticks for e in self.forces)

    @property
    def switches(self) -> bool:
        """A force or a memory rate bends where the velocity changes sign, or has kinks
        elsewhere (events there)."""
        return any(e.switches or e.sticks or e.has_kinks for e in self.forces)

    def lfr(self) -> LFR:
        """The matrices of (1) for the forces on the mass (``E = G = 0`` without one; the
        forces on chosen states are in :attr:`sites`)."""
        p = self.path
        n = p.order
        E = np.zeros(n)
        G = np.zeros((2, n))
        if any(e.state is None for e in self.forces):
            E[p.row] = -1.0
            if p.pos is not None:
                G[0, p.pos] = 1.0
            G[1, p.vel] = 1.0
        return LFR(p.A, p.B, p.C, p.D, E, 0.0, G, np.zeros(2))

    def input_map(self, u: np.ndarray) -> np.ndarray:
        """``v = f(u)``: the static input maps in list order."""
        v = np.asarray(u, dtype=float)
        for e in self.inputs:
            v = e.map(v)
        return v

    def input_breakpoints(self) -> tuple[float, ...]:
        """Inputs ``u`` at which ``f`` bends: each map's breakpoints carried upstream."""
        out: list[float] = []
        for i, e in enumerate(self.inputs):
            for b in e.breakpoints():
                for prev in reversed(self.inputs[:i]):
                    b = prev.preimage(b)
                out.append(float(b))
        return tuple(sorted(set(out)))

    def input_knots(self, u: np.ndarray, hold: str, dt: float
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The input path up to the blocks as knot intervals over the record, ``(t, va, vb,
        v)`` (:mod:`~morbench.diagnosis.lfr.knots`, ``t`` from 0 to ``N - 1`` in samples, the
        samples among the knots) and ``v`` at the samples: the held input through every input
        effect in list order (maps through their breakpoints, effects in time by their
        :meth:`~morbench.diagnosis.lfr.effect.Effect.signal`)."""
        N = np.asarray(u).size
        t, va, vb = kn.held(u, hold)
        for e in self.inputs:
            if e.acts_in_time:
                t, va, vb = e.signal(t, va, vb, dt)
            elif e.block() is None:
                t, va, vb = kn.through_map(e, t, va, vb)
        t, va, vb = kn.refine(t, va, vb, np.arange(N, dtype=float))
        v = kn.value_at(t, va, vb, np.arange(N, dtype=float))
        t, va, vb = kn.crop(t, va, vb, 0.0, N - 1.0)
        return t, va, vb, v

    def output_map(self, y: np.ndarray) -> np.ndarray:
        """``y = h(y_lin)``: the static output maps in list order."""
        for e in self.outputs:
            y = e.map(y)
        return y

    def force(self, pos: float, vel: float, xi: np.ndarray, s: float,
              skip_sticking: bool = False) -> float:
        """``phi``: the sum of the internal forces on the mass (``skip_sticking``: without the
        sticking ones, the net force a stuck mass feels from the others; a force on a chosen
        state is not on the mass)."""
        w = 0.0
        for e, sl in zip(self.forces, self.memory, strict=True):
            if e.state is None and not (skip_sticking and e.sticks):
                w += e.force(pos, vel, xi[sl], s)
        return w

    def rates(self, pos: float, vel: float, xi: np.ndarray, s: float) -> np.ndarray:
        """``g``: the memory states' rates, stacked."""
        out = np.zeros(self.n_memory)
        for e, sl in zip(self.forces, self.memory, strict=True):
            if e.memory:
                out[sl] = e.rate(pos, vel, xi[sl], s)
        return out

    def kinks(self, pos: float, vel: float, xi: np.ndarray) -> np.ndarray:
        """The values whose sign changes are kinks of a force or a rate (events there)."""
        out: list[float] = []
        for e, sl in zip(self.forces, self.memory, strict=True):
            out.extend(e.kinks(pos, vel, xi[sl]))
        return np.asarray(out, dtype=float)

    def hold_limit(self) -> float:
        """The stick band of the sticking forces at rest (their sum)."""
        return float(sum(e.hold_limit() for e in self.forces if e.sticks))

    def __repr__(self) -> str:
        return f"GreyBox(order {self.order}, effects {list(self.effects)})"


def _check_site(linear: LinearPart, e: Effect) -> str | None:
    """None if the internal force ``e`` may act where it says; else why not (one clause)."""
    if e.state is None:
        if e.clamps:
            return "a clamp holds a chosen state: give it 'state'"
        return linear.check_mass(e.needs_position, e.sticks)
    n = linear.order
    for nm, i in (("state", e.state), ("into", e.into)):
        if i is not None and i >= n:
            return f"'{nm}' = {i} is not a state of a linear part of order {n}"
    if e.needs_position or e.sticks or e.switches or e.has_kinks:
        return ("a force on a chosen state reads that state only and must be smooth; "
                "attach a force on the mass without 'state'")
    return None
