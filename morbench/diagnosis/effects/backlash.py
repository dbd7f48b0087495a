"""Backlash (play) in the input path: a gear train's or linkage's dead travel.

The driven side ``v`` follows the drive ``u`` only when pushed at either end of a gap of total
width ``2 width``: ``v`` stays where it is while ``|u - v| < width`` and moves with the drive
(``v = u - width`` pushing up, ``v = u + width`` pushing down) otherwise; at rest before the
record (``v = 0``).  A map with memory, so not a static characteristic: under ZOH the held
samples give ``v[k] = clip(v[k-1], u[k] - width, u[k] + width)`` exactly; under FOH the drive
is linear inside a sample (monotone), the driven side is piecewise linear with at most one
kink, where contact is taken up, and the kink is integrated exactly like a static map's
(:func:`~morbench.diagnosis.simulate.kink_injections`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from morbench.core.errors import MorbenchError

from .base import Effect

__all__ = ["Backlash", "play"]


def play(u: np.ndarray, width: float, v0: float = 0.0) -> np.ndarray:
    """The driven side at the samples of a drive ``u`` (held or linear between samples: the
    sample values are the same), starting from ``v0``."""
    u = np.asarray(u, dtype=float)
    v = np.empty_like(u)
    last = float(v0)
    lo, hi = (u - width).tolist(), (u + width).tolist()
    for k in range(u.size):  # a recursion: each sample depends on the one before
        last = min(max(last, lo[k]), hi[k])
        v[k] = last
    return v


def _grid(ev: Any) -> list[float]:
    return [q * ev.umax for q in (0.02, 0.05, 0.1, 0.2, 0.35)]


class Backlash(Effect):
    """Play of total width ``2 width`` between the input and the model (see the module
    docstring).  It acts after the static input maps (a saturating amplifier or a valve's
    characteristic drives a gear with play: the static map first) and combines with a restoring
    force and friction (the play's kinks are knots of the Runge-Kutta integration).

    Evidence: the residual correlates with the linear model's response to the part of u lost
    in the play, ``play(u) - u``, scanned over a few widths.
    """

    kind = "backlash"
    summary = "play (backlash) of half-width 'width' in the input path"
    place = "input"
    rank = 4
    names = ("width",)
    nl = ("width",)
    units = {"width": "input units"}

    def check(self) -> None:
        if self.params["width"] < 0:
            raise MorbenchError("effect 'backlash' parameter 'width' must be >= 0")

    @classmethod
    def bounds(cls, name, ctx):
        return (0.0, 0.95 * ctx["umax"])

    @classmethod
    def applies(cls, model):
        return None

    def input_map(self, u: np.ndarray) -> np.ndarray:
        return play(u, self.params["width"])

    def input_kinks(self, v: np.ndarray, pre=None, breakpoints=()):
        """The kinks of the driven side for a drive linear between the samples ``v``, seen
        through a static map ``pre`` first (a saturating amplifier, a deadzone, a Hammerstein
        map: the static maps act before the play, their ``breakpoints`` carried back to ``v``).

        The drive ``pre(v(t))`` is piecewise linear with nodes at the samples and where ``v``
        crosses a breakpoint, and monotone inside each sample (the static maps are monotone);
        on each of its pieces the driven side has at most one kink, where contact is taken up.
        """
        from ..simulate import Kinks, find_kinks

        u = np.asarray(v, dtype=float)
        w = self.params["width"]
        N = u.size
        if N < 2 or w == 0:
            return Kinks(np.zeros(0, int), np.zeros((0, 3)), np.zeros((0, 3)))
        T = np.arange(N, dtype=float)
        if pre is not None and len(breakpoints):
            K0 = find_kinks(u, pre, breakpoints)
            inner = K0.nodes[:, 1:-1] + K0.rows[:, None]
            T = np.unique(np.r_[T, inner[(K0.nodes[:, 1:-1] > 0) & (K0.nodes[:, 1:-1] < 1)]])
        uz = np.interp(T, np.arange(N), u)
        z = uz if pre is None else np.asarray(pre(uz), dtype=float)
        out = play(z, w)
        a, b = z[:-1], z[1:]
        prev = out[:-1]  # the driven side at the start of each piece
        up = b > a
        # contact taken up inside the piece: where the drive -/+ width reaches prev
        target = np.where(up, prev + w, prev - w)
        with np.errstate(divide="ignore", invalid="ignore"):
            th = (target - a) / (b - a)
        hit = np.flatnonzero((b != a) & (th > 1e-12) & (th < 1 - 1e-12))
        tn = np.r_[T, T[hit] + th[hit] * (T[hit + 1] - T[hit])]
        pv = np.r_[out, prev[hit]]  # at a take-up the driven side is still where it was
        order = np.argsort(tn, kind="stable")
        tn, pv = tn[order], pv[order]
        m = np.floor(tn + 1e-12).astype(int)
        interior = (tn - m > 1e-12) & (m < N - 1)
        if not interior.any():
            return Kinks(np.zeros(0, int), np.zeros((0, 3)), np.zeros((0, 3)))
        mi, fi, vi = m[interior], (tn - m)[interior], pv[interior]
        line = out[np.searchsorted(T, np.arange(N))]  # the driven side at the samples
        dv = vi - (line[mi] + fi * (line[mi + 1] - line[mi]))
        rows, first, counts = np.unique(mi, return_index=True, return_counts=True)
        P = int(counts.max()) + 2
        nodes = np.ones((rows.size, P))
        nodes[:, 0] = 0.0
        delta = np.zeros((rows.size, P))
        col = np.arange(mi.size) - np.repeat(first, counts) + 1
        r_of = np.repeat(np.arange(rows.size), counts)
        nodes[r_of, col] = fi
        delta[r_of, col] = dv
        return Kinks(rows, nodes, delta)

    @classmethod
    def signature(cls, ev: Any):
        _, g = ev.static_scan(lambda w: play(ev.u, w), _grid(ev), "play")
        return ev.filt(play(ev.u, g) - ev.u)

    @classmethod
    def screen(cls, ev: Any, model):
        """Fitted by the default ranking only where the residual points to the play more than
        to a static input map or another signature (:meth:`~morbench.diagnosis.rank.
        Evidence.points_to`): the part of u lost in it follows the sign of u', a memory no
        static map has."""
        return ev.points_to(cls)

    @classmethod
    def evidence(cls, ev: Any):
        grid = _grid(ev)
        text, g = ev.static_scan(lambda w: play(ev.u, w), grid,
                                 "part of u lost in the play")
        return text, [{"backlash": {"width": v}} for v in [g] + grid]
