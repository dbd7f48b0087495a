"""The effect protocol of the grey-box model: one class per effect, attached at a declared place.

The model (:mod:`~morbench.diagnosis.lfr.model`) is the nonlinear LFR form (Schoukens,
Vanbeylen, Pintelon)::

    x'  = A x + B v + E w,     y = C x + F w,     z = G x + H v,     w = phi(z, xi; theta)   (1)
    xi' = g(z, xi; theta)                                                                  (2)

with ``v`` the input after the input-side effects and ``xi`` the internal states of the effects
with memory.  An effect says where it sits (:attr:`Effect.place`, one of :data:`PLACES`) and
fills in the hooks of that place:

* ``"input"``: a static map on the input, ``v = f(u)`` (:meth:`Effect.map`, with the inputs at
  which it bends, :meth:`Effect.breakpoints`, and a preimage to carry a later map's
  breakpoints upstream, :meth:`Effect.preimage`), or a linear block in series before the linear
  part (:meth:`Effect.block`, e.g. an actuator lag);
* ``"internal"``: a force on the model's mass (:meth:`Effect.force`, the ``phi`` of (1); it
  reads ``z = (position, velocity)`` of the mass and its memory states ``xi``, whose rates are
  :meth:`Effect.rate`, the ``g`` of (2)).  The force is per unit mass and *opposes*: it enters
  the mass equation as ``- w`` (``y'' + a1 y' + a0 y = b0 v - w``);
* ``"output"``: a linear block in series after the linear part (a sensor lag) or a static map
  on its output (an offset).

A force or a memory rate that is not smooth where the velocity is zero says so with
:attr:`Effect.switches` and uses ``s``, the sign of the velocity frozen inside a step, for
``sign(y')`` and ``|y'| = s y'`` (Bouc-Wen); the simulator ends a step at every velocity zero.
Dry friction also :attr:`Effect.sticks`: while sliding its force is ``force(z, xi, s)``; at rest
it takes any value in ``[-hold_limit, hold_limit]`` and the simulator locates the stops and the
break-aways as events.  Nothing in the model or the simulator names an effect kind: they call
these hooks only.

Two generic capabilities serve the effects that are neither a static map nor a force on the
mass: an input-side effect that acts on the held input *in time* (a dead time, a play with
memory) says :attr:`Effect.acts_in_time` and transforms the input as a piecewise-linear signal
over knot intervals (:meth:`Effect.signal`, :mod:`~morbench.diagnosis.lfr.knots`); an internal
force may act on a chosen state of the linear part instead of the mass (``state=i``: it reads
state ``i`` and enters its equation as ``- w``; ``into=j``: the same ``w`` enters state ``j``'s
equation as ``+ w``, a flow from one store into the next).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from morbench.core.errors import MorbenchError

if TYPE_CHECKING:  # pragma: no cover
    from .linear import LinearPart

__all__ = ["PLACES", "Effect"]

#: where an effect may sit, in signal order
PLACES = ("input", "internal", "output")


class Effect:
    """Base class of a grey-box effect; ``params`` is a dict of floats (physical units).

    Class attributes
    ----------------
    kind : the effect's name (specs, reports).
    place : one of :data:`PLACES`.
    names : every parameter.
    start : start values of a fit, per parameter.
    neutral : the values at which the effect does nothing (the model is then its linear part).
    limits : ``(low, high)`` bounds per parameter (default unbounded); a bound may be infinite,
        and a parameter may take an infinite value (a lag's pole: no lag) only where its limits
        are declared here and reach it.
    memory : the number of internal states ``xi`` of this effect.
    needs_position : an internal force that reads the mass's position (a spring): the linear
        part needs a position state (order >= 2).
    switches : a force or memory rate that is not smooth where the velocity changes sign
        (it uses ``|y'|`` or ``sign(y')``, written with the frozen direction ``s``): the
        simulator ends the substep at every velocity zero (an event).
    has_kinks : a force or rate that bends where one of :meth:`kinks` changes sign (Bouc-Wen's
        ``|xi|^nu`` at ``xi = 0``): the simulator ends the substep there (an event).
    sticks : a force that is set-valued at zero velocity (dry friction): the simulator locates
        stick / slip events; the mass must take the force in its velocity equation.
    clamps : an internal effect on a chosen state that holds it at most at
        :meth:`clamp_level`, spilling :meth:`clamp_share` of the excess rate into ``into``
        (events where it reaches the level and where it is released:
        :mod:`~morbench.diagnosis.lfr.clamps`); it needs ``state`` and adds no force.
    acts_in_time : an input-side effect that transforms the held input as a signal in time
        (:meth:`signal`: a delay, a play); the other input effects are maps or blocks.
    jit_force, jit_rate : the compiled path (optional, both or neither, as
        ``staticmethod(njit(...))``): :meth:`force` as ``w = jit_force(pos, vel, xi, i, s, p,
        j)`` and :meth:`rate` as ``jit_rate(pos, vel, xi, i, s, p, j, dxi)`` writing
        ``dxi[i:i + memory]``, over flat float arrays: the memory states are ``xi[i:]``, the
        parameters ``p[j:]`` in :attr:`names` order
        (:mod:`~morbench.diagnosis.lfr.compiled`).  Without them the model runs the
        pure-Python path.
    """

    kind: ClassVar[str] = ""
    place: ClassVar[str] = "input"
    names: ClassVar[tuple[str, ...]] = ()
    start: ClassVar[dict[str, float]] = {}
    neutral: ClassVar[dict[str, float]] = {}
    limits: ClassVar[dict[str, tuple[float, float]]] = {}
    memory: ClassVar[int] = 0
    needs_position: ClassVar[bool] = False
    switches: ClassVar[bool] = False
    has_kinks: ClassVar[bool] = False
    sticks: ClassVar[bool] = False
    acts_in_time: ClassVar[bool] = False
    clamps: ClassVar[bool] = False
    jit_force: ClassVar[Callable[..., float] | None] = None
    jit_rate: ClassVar[Callable[..., None] | None] = None

    def __init__(self, *, state: int | None = None, into: int | None = None,
                 **params: Any) -> None:
        for nm, idx in (("state", state), ("into", into)):
            if idx is not None and (self.place != "internal" or not isinstance(idx, int)
                                    or isinstance(idx, bool) or idx < 0):
                raise MorbenchError(f"effect '{self.kind}': '{nm}' is the index (an int >= 0) "
                                    "of a state of the linear part, for an internal force only")
        if into is not None and state is None:
            raise MorbenchError(f"effect '{self.kind}': 'into' needs 'state' (the state the "
                                "flow leaves)")
        #: the state of the linear part this internal force acts on (None: the mass), and the
        #: state whose equation takes the same force with a plus sign (a flow into the next
        #: store), or None
        self.state, self.into = state, into
        unknown = set(params) - set(self.names)
        if unknown:
            raise MorbenchError(f"effect '{self.kind}' has no parameter(s) {sorted(unknown)}; "
                                f"its parameters are {list(self.names)}")
        p: dict[str, float] = {}
        for k in self.names:
            v = params.get(k, self.start.get(k))
            if v is None:
                raise MorbenchError(f"effect '{self.kind}' needs parameter '{k}'")
            try:
                fv = float(v)
            except (TypeError, ValueError):
                raise MorbenchError(
                    f"effect '{self.kind}' parameter '{k}' must be a number") from None
            lo, hi = self.bounds(k)
            if math.isnan(fv) or not lo <= fv <= hi or (math.isinf(fv) and k not in self.limits):
                raise MorbenchError(f"effect '{self.kind}' parameter '{k}' = {fv} is outside "
                                    f"[{lo}, {hi}]; give a value inside")
            p[k] = fv
        self.params = p

    @classmethod
    def bounds(cls, name: str) -> tuple[float, float]:
        """The bounds ``(low, high)`` of parameter ``name`` (:attr:`limits`, default free)."""
        return cls.limits.get(name, (-math.inf, math.inf))

    @classmethod
    def at_neutral(cls) -> Effect:
        """The effect at its neutral values (the model is then its linear part)."""
        return cls(**cls.neutral)

    # --- input and output places -----------------------------------------------------------
    def map(self, s: np.ndarray) -> np.ndarray:
        """A static map on the signal at this place (identity here)."""
        return s

    def breakpoints(self) -> tuple[float, ...]:
        """Where :meth:`map` bends (piecewise-linear maps); ``()`` for a smooth map."""
        return ()

    def preimage(self, v: float) -> float:
        """An input that :meth:`map` sends to ``v`` (carries breakpoints upstream)."""
        return v

    def block(self) -> LinearPart | None:
        """A linear block in series at this place (an actuator or sensor lag), or None."""
        return None

    def signal(self, t: np.ndarray, va: np.ndarray, vb: np.ndarray,
               dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """With :attr:`acts_in_time`: the input after this effect as knot intervals.

        ``t`` (K + 1 increasing knot times, in samples) and ``va``, ``vb`` (K values at each
        interval's start and end; the signal is linear inside an interval and may jump at a
        knot) in, the same out (:mod:`~morbench.diagnosis.lfr.knots`); ``dt`` the sample time.
        """
        return t, va, vb

    # --- the internal place ----------------------------------------------------------------
    def force(self, pos: float, vel: float, xi: np.ndarray, s: float) -> float:
        """``phi``: the force per unit mass on the mass (it enters as ``- w``); ``s`` is the
        sign of the velocity frozen inside a step (used by a force that :attr:`sticks`)."""
        return 0.0

    def rate(self, pos: float, vel: float, xi: np.ndarray, s: float) -> np.ndarray:
        """``g``: the rates of the memory states ``xi`` (:attr:`memory` of them); ``s`` as in
        :meth:`force`."""
        return np.zeros(self.memory)

    def kinks(self, pos: float, vel: float, xi: np.ndarray) -> tuple[float, ...]:
        """Values whose sign changes are kinks of :meth:`force` or :meth:`rate` (with
        :attr:`has_kinks`)."""
        return ()

    def hold_limit(self) -> float:
        """The largest force a sticking effect holds at rest (its stick band)."""
        return 0.0

    def clamp_level(self) -> float:
        """With :attr:`clamps`: the level the state is held at most at."""
        return float("inf")

    def clamp_share(self) -> float:
        """With :attr:`clamps`: the share of the excess rate that enters ``into``."""
        return 0.0

    def param_vector(self) -> np.ndarray:
        """The parameters in :attr:`names` order (the ``p`` of :attr:`jit_force`)."""
        return np.array([self.params[k] for k in self.names], dtype=float)

    # --- specs -----------------------------------------------------------------------------
    def to_spec(self) -> dict[str, Any]:
        spec: dict[str, Any] = {"kind": self.kind, "params": dict(self.params)}
        if self.state is not None:
            spec["state"] = self.state
        if self.into is not None:
            spec["into"] = self.into
        return spec

    def __repr__(self) -> str:
        inner = ", ".join(f"{k}={v:.4g}" for k, v in self.params.items())
        return f"{self.kind}({inner})"
