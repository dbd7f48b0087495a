"""The linear part as the fitter sees it: transfer-function branches with named coefficients.

A :class:`~morbench.diagnosis.lfr.linear.LinearPart` is a state space; a fit needs its
coefficients.  :class:`LinearSpec` is the linear part written as parallel branches::

    G(s) = sum_j N_j(s) / D_j(s),    D_j(s) = s^{n_j} + a_{j,n_j-1} s^{n_j-1} + ... + a_{j,0}   (1)

(the numerator of the degree given: its higher coefficients are structural zeros, not
parameters), each realized by :meth:`LinearPart.from_tf` (the marked branch carries the mass:
the internal forces act on it) and summed by :meth:`LinearPart.parallel`: the mass
``b0 / (s^2 + a1 s + a0)``, a free mass (``a0 = 0``, held fixed), a higher-order chain with
the force at the highest derivative, a mass beside a flexible mode
``(r1 s + r0) / (s^2 + 2 zeta omega s + omega^2)``.

Coefficient names: branch 0 is ``lin.``, branch ``j >= 1`` is ``lin<j>.``; ``b<k>`` is the
numerator's coefficient of ``s^k``, ``a<k>`` the (monic) denominator's, e.g. ``lin.a1``,
``lin.b0``, ``lin1.a0``.  A denominator coefficient is bounded below by 0 (a necessary condition
of a stable or marginally stable branch: the fit never crosses into an unstable one).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from morbench.core.errors import MorbenchError

from .linear import LinearPart

__all__ = ["Branch", "LinearSpec"]


@dataclass(frozen=True)
class Branch:
    """One branch ``num(s) / den(s)`` of (1) (descending powers, ``den`` monic); ``mass``: the
    branch whose state takes the internal forces."""

    num: tuple[float, ...]
    den: tuple[float, ...]
    mass: bool = False


def _branch(num, den, mass: bool) -> Branch:
    n = np.trim_zeros(np.atleast_1d(np.asarray(num, dtype=float)), "f")
    d = np.trim_zeros(np.atleast_1d(np.asarray(den, dtype=float)), "f")
    if d.size < 2 or not np.all(np.isfinite(d)) or not np.all(np.isfinite(n)):
        raise MorbenchError("a branch of the linear part needs finite coefficients and a "
                            "denominator of degree >= 1; give num and den, highest power first")
    if n.size >= d.size:
        raise MorbenchError(f"the branch {list(n)}/{list(d)} must be strictly proper; give a "
                            "numerator of lower degree than the denominator")
    n, d = n / d[0], d / d[0]
    if n.size == 0:
        n = np.zeros(1)
    return Branch(tuple(float(x) for x in n), tuple(float(x) for x in d), bool(mass))


class LinearSpec:
    """The linear part (1) as named coefficients (module docstring)."""

    def __init__(self, branches: Sequence[Branch]) -> None:
        if not branches or sum(b.mass for b in branches) > 1:
            raise MorbenchError("the linear part needs at least one branch and at most one "
                                "marked mass; mark the branch the forces act on")
        self.branches = tuple(branches)
        names: list[str] = []
        where: list[tuple[int, str, int]] = []  # (branch, "num" | "den", index in its tuple)
        for j, b in enumerate(self.branches):
            pre = "lin." if j == 0 else f"lin{j}."
            m, n = len(b.num) - 1, len(b.den) - 1
            for k in range(m + 1):  # numerator coefficient of s^k: index m - k (descending)
                names.append(f"{pre}b{k}")
                where.append((j, "num", m - k))
            for k in range(n):  # denominator coefficient of s^k: index n - k
                names.append(f"{pre}a{k}")
                where.append((j, "den", n - k))
        self.names = tuple(names)
        self.where = tuple(where)

    @classmethod
    def tf(cls, num, den, mass: bool = True) -> LinearSpec:
        """One branch ``num(s)/den(s)`` (the forces at its highest derivative, as
        :meth:`LinearPart.from_tf`)."""
        return cls([_branch(num, den, mass)])

    @classmethod
    def mass(cls, a1: float, a0: float, b0: float) -> LinearSpec:
        """``y'' + a1 y' + a0 y = b0 v - w`` (``a0 = 0``: a free mass)."""
        return cls.tf([b0], [1.0, a1, a0])

    def parallel(self, num, den) -> LinearSpec:
        """This part plus an unmarked branch ``num(s)/den(s)`` driven by the same input (a
        flexible mode)."""
        return LinearSpec(self.branches + (_branch(num, den, False),))

    @property
    def values(self) -> np.ndarray:
        out = []
        for j, kind, i in self.where:
            b = self.branches[j]
            out.append((b.num if kind == "num" else b.den)[i])
        return np.array(out, dtype=float)

    def is_numerator(self, k: int) -> bool:
        return self.where[k][1] == "num"

    def branch_of(self, k: int) -> int:
        return self.where[k][0]

    def bounds(self, k: int) -> tuple[float, float]:
        """``(0, inf)`` for a denominator coefficient, free for a numerator's."""
        return (-math.inf, math.inf) if self.is_numerator(k) else (0.0, math.inf)

    def with_values(self, values: Sequence[float]) -> LinearSpec:
        """The same branches with the coefficients ``values`` (in :attr:`names` order)."""
        nums = [list(b.num) for b in self.branches]
        dens = [list(b.den) for b in self.branches]
        for (j, kind, i), v in zip(self.where, values, strict=True):
            (nums if kind == "num" else dens)[j][i] = float(v)
        return LinearSpec([Branch(tuple(n), tuple(d), b.mass)
                           for n, d, b in zip(nums, dens, self.branches, strict=True)])

    def branch_part(self, j: int, num: Sequence[float] | None = None) -> LinearPart:
        """Branch ``j`` as a :class:`LinearPart` (``num``: another numerator, descending)."""
        b = self.branches[j]
        return LinearPart.from_tf(b.num if num is None else num, b.den, mass=b.mass)

    def part(self) -> LinearPart:
        """The state space of (1): the branches in parallel, in order."""
        out = self.branch_part(0)
        for j in range(1, len(self.branches)):
            out = out.parallel(self.branch_part(j))
        return out

    def __repr__(self) -> str:
        terms = " + ".join(f"{list(b.num)}/{list(b.den)}{'*' if b.mass else ''}"
                           for b in self.branches)
        return f"LinearSpec({terms})"
