"""The linear part of the grey-box model: a state space of any order with one marked mass.

``x' = A x + B v``, ``y = C x + D v`` (single input, single output), plus the *mass* on which the
internal forces act: the index ``vel`` of its velocity state, the index ``pos`` of its position
state (``x_pos' = x_vel``; None for a first-order part whose state is a velocity) and the index
``row`` of the equation the force enters (as ``- w``).  Built

* from a transfer function (:meth:`LinearPart.from_tf`), in the *phase-variable* realization of
  the output: for ``G(s) = b0 / (s^n + a_{n-1} s^{n-1} + ... + a_0)`` the states are
  ``x_1 = y, x_2 = y', ..., x_n = y^(n-1)`` and an internal force enters the equation of the
  highest derivative::

      y^(n) + a_{n-1} y^(n-1) + ... + a_1 y' + a_0 y = b0 v - w(y, y', xi)              (1)

  (``pos = 0``, ``vel = 1``, ``row = n - 1``; for n = 2 this is the mass equation
  ``y'' + a1 y' + a0 y = b0 v - w``; for n = 1 the state is a velocity, ``vel = row = 0``).
  A numerator with zeros ``N(s)`` uses the controllable companion form of ``D(s) q = v``,
  ``y = N(s) q``: the force then acts on the flat output ``q`` in ``D(s) q = v - w(q, q')``.
  Poles at zero are allowed (a free mass ``1/(m s^2)``: ``y'' = v/m - w``);
* as a named mass (:meth:`LinearPart.mass`): ``y'' + a1 y' + a0 y = b0 v - w``;
* by composition: :meth:`LinearPart.series` (an actuator lag before the mass: the force stays at
  the mass, ``y'' + a1 y' + a0 y = b0 F - w`` with ``F' = p (v - F)``) and
  :meth:`LinearPart.parallel` (a flexible mode beside the mass), each keeping the mark of the
  part that carries the mass.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from morbench.core.errors import MorbenchError

__all__ = ["LinearPart"]


@dataclass(frozen=True)
class LinearPart:
    """``x' = A x + B v``, ``y = C x + D v`` with the mass marked (see the module docstring)."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: float = 0.0
    pos: int | None = None
    vel: int | None = None
    row: int | None = None

    @property
    def order(self) -> int:
        return int(self.A.shape[0])

    @property
    def has_mass(self) -> bool:
        return self.vel is not None

    @classmethod
    def from_tf(cls, num, den, mass: bool = True) -> LinearPart:
        """The phase-variable realization (1) of ``num(s)/den(s)`` (descending powers);
        ``mass=False``: no mark (a block beside or before the mass: a mode, a lag)."""
        num = np.trim_zeros(np.atleast_1d(np.asarray(num, dtype=float)), "f")
        den = np.trim_zeros(np.atleast_1d(np.asarray(den, dtype=float)), "f")
        if den.size == 0 or not np.all(np.isfinite(den)) or not np.all(np.isfinite(num)):
            raise MorbenchError("the linear part needs finite coefficients and a nonzero "
                                "denominator; give num and den as lists, highest power first")
        n = den.size - 1
        if n < 1 or num.size > den.size:
            raise MorbenchError(f"the linear part {list(num)}/{list(den)} must be proper and "
                                "of order >= 1; give a denominator of higher degree")
        num, den = num / den[0], den / den[0]
        D = 0.0
        if num.size == den.size:  # biproper: split off the feedthrough
            D = float(num[0])
            num = np.trim_zeros(num[1:] - D * den[1:], "f")
        a = den[::-1][:-1]  # a_0 .. a_{n-1}
        A = np.zeros((n, n))
        A[:-1, 1:] = np.eye(n - 1)
        A[-1, :] = -a
        B = np.zeros(n)
        C = np.zeros(n)
        if num.size <= 1:  # constant numerator: states y, y', ..., y^(n-1)
            B[-1] = float(num[0]) if num.size else 0.0
            C[0] = 1.0
        else:  # companion form of D(s) q = v, y = N(s) q
            B[-1] = 1.0
            C[: num.size] = num[::-1]
        if not mass:
            return cls(A, B, C, D)
        pos = 0 if n >= 2 else None
        return cls(A, B, C, D, pos, 1 if n >= 2 else 0, n - 1)

    @classmethod
    def mass(cls, a1: float, a0: float, b0: float) -> LinearPart:
        """A marked mass ``y'' + a1 y' + a0 y = b0 v - w`` (states y, y'; a0 = 0: no spring)."""
        return cls.from_tf([b0], [1.0, a1, a0])

    @classmethod
    def stores(cls, gain: float, poles) -> LinearPart:
        """A chain of first-order stores (tanks), no mass: ``x_1' = gain v - p_1 x_1``,
        ``x_i' = p_{i-1} x_{i-1} - p_i x_i``, ``y = x_n``; the states are the levels (a pole
        0: no linear outflow, e.g. where a square-root outflow on that state carries it)."""
        p = np.asarray(poles, dtype=float).reshape(-1)
        if p.size == 0 or not np.all(np.isfinite(p)) or not math.isfinite(gain):
            raise MorbenchError("a chain of stores needs a finite gain and one finite pole "
                                "per store; give poles as a list")
        n = p.size
        A = np.diag(-p) + np.diag(p[:-1], -1)
        B = np.zeros(n)
        B[0] = float(gain)
        C = np.zeros(n)
        C[-1] = 1.0
        return cls(A, B, C)

    @classmethod
    def lag(cls, pole: float) -> LinearPart:
        """A first-order lag ``pole / (s + pole)`` (unit DC gain), no mass."""
        return cls(np.array([[-float(pole)]]), np.array([float(pole)]), np.array([1.0]))

    def _shifted(self, k: int) -> tuple[int | None, int | None, int | None]:
        return tuple(None if i is None else i + k for i in (self.pos, self.vel, self.row))

    def series(self, other: LinearPart) -> LinearPart:
        """This part, then ``other`` driven by its output (one of the two may carry a mass)."""
        if self.has_mass and other.has_mass:
            raise MorbenchError("both parts of a series connection carry a mass; build one "
                                "of them with LinearPart(A, B, C) without a mark")
        n1, n2 = self.order, other.order
        A = np.zeros((n1 + n2, n1 + n2))
        A[:n1, :n1] = self.A
        A[n1:, n1:] = other.A
        A[n1:, :n1] = np.outer(other.B, self.C)
        B = np.r_[self.B, other.B * self.D]
        C = np.r_[other.D * self.C, other.C]
        marks = other._shifted(n1) if other.has_mass else self._shifted(0)
        return LinearPart(A, B, C, other.D * self.D, *marks)

    def parallel(self, other: LinearPart) -> LinearPart:
        """This part plus ``other``, both driven by the same input (outputs added)."""
        if self.has_mass and other.has_mass:
            raise MorbenchError("both parts of a parallel connection carry a mass; build one "
                                "of them with LinearPart(A, B, C) without a mark")
        n1, n2 = self.order, other.order
        A = np.zeros((n1 + n2, n1 + n2))
        A[:n1, :n1] = self.A
        A[n1:, n1:] = other.A
        marks = other._shifted(n1) if other.has_mass else self._shifted(0)
        return LinearPart(A, np.r_[self.B, other.B], np.r_[self.C, other.C],
                          self.D + other.D, *marks)

    def check_mass(self, position: bool, sticks: bool) -> str | None:
        """None if an internal force may act here; else why not (one clause)."""
        if not self.has_mass:
            return "the linear part has no marked mass for an internal force"
        if position:
            p, v = self.pos, self.vel
            ok = p is not None and np.array_equal(self.A[p], np.eye(self.order)[v]) \
                and self.B[p] == 0.0
            if not ok:
                return ("a force that reads the position needs a position state (x_pos' = "
                        "x_vel): a linear part of order >= 2")
        if sticks and self.row != self.vel:
            return ("a sticking force needs a mass whose velocity equation takes the force; "
                    "build the part with LinearPart.mass(...) and series/parallel")
        return None
