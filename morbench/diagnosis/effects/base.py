"""The base class every effect derives from, and the places an effect can take in a model.

An effect owns its behaviour: its parameters (physical units) and their bounds, the fitted
coordinates of its nonlinear parameters, where it sits in the signal path (:attr:`Effect.place`),
how it acts there (a static map, a restoring force, ...), its evidence test (what in a linear
model's residual points to it, and where to start its fit) and its applicability rule (which
models it can be added to).  Writing a new effect: derive from :class:`Effect`, fill in the class
attributes and the methods of its place, add one line to the registry in
:mod:`morbench.diagnosis.effects` (or, from another package, an entry point in the group
``morbench.effects``).  ``docs/diagnosis.md`` shows one end to end.

Signal path of a model with effects (each part optional), in :data:`PLACES` order::

    u -> input (bias, static maps) -> delay -> actuator lag
      -> linear dynamics G(s) with a restoring force rho(y) inside (mechanical models)
      -> + parallel mode -> sensor lag -> + output offset -> y
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from morbench.core.errors import MorbenchError

if TYPE_CHECKING:  # pragma: no cover
    from ..model import Model

__all__ = ["PLACES", "Effect", "positive"]

#: where an effect may sit, input side first (the model sorts its effects by this order)
PLACES = ("input", "delay", "actuator", "restoring", "parallel", "sensor", "output")


class Effect:
    """Base class: ``params`` is a dict of floats (physical units).

    Class attributes
    ----------------
    kind : the name used in specs, ``--add`` and the JSON.
    summary : one line of physics.
    place : one of :data:`PLACES`.
    rank : order among effects of the same place (a smaller rank acts first).
    names : every parameter.  ``nl``: the ones iterated by nonlinear least squares (the others
        are linear in the output and solved inside the fit).  ``log_params``: the ones fitted
        as ``log(value)`` (positive scale parameters).  ``fixed``: set by the starting values
        (e.g. from the data's range) and kept through the fit.
    defaults, units : per parameter.
    """

    kind: ClassVar[str] = ""
    summary: ClassVar[str] = ""
    place: ClassVar[str] = "input"
    rank: ClassVar[int] = 0
    names: ClassVar[tuple[str, ...]] = ()
    nl: ClassVar[tuple[str, ...]] = ()
    log_params: ClassVar[tuple[str, ...]] = ()
    fixed: ClassVar[tuple[str, ...]] = ()  # set at the start (e.g. from the data), not fitted
    #: tried by diagnose/iterate unless ``kinds`` says otherwise (False: only when asked)
    default: ClassVar[bool] = True
    defaults: ClassVar[dict[str, float]] = {}
    units: ClassVar[dict[str, str]] = {}
    #: the simpler kinds this effect contains as a special case (a Wiener map with a linear
    #: shape is an ``offset``).  The ranking prefers this effect to a nested one only when it
    #: beats it by the significance margin on the effective sample size
    #: (:func:`~morbench.diagnosis.rank.prefer_nested`); else the simpler one is ranked first
    nests: ClassVar[tuple[str, ...]] = ()

    def __init__(self, **params: Any) -> None:
        unknown = set(params) - set(self.names)
        if unknown:
            raise MorbenchError(
                f"effect '{self.kind}' has no parameter(s) {sorted(unknown)}; "
                f"its parameters are {list(self.names)}"
            )
        p: dict[str, float] = {}
        for k in self.names:
            v = params.get(k, self.defaults.get(k))
            if v is None:
                raise MorbenchError(f"effect '{self.kind}' needs parameter '{k}'")
            if isinstance(v, bool | np.bool_):  # float(True) is 1.0: a typo, not a value
                raise MorbenchError(
                    f"effect '{self.kind}' parameter '{k}' must be a number, got {v!r}")
            try:
                fv = float(v)
            except (TypeError, ValueError):
                raise MorbenchError(
                    f"effect '{self.kind}' parameter '{k}' must be a number") from None
            if not math.isfinite(fv):
                raise MorbenchError(f"effect '{self.kind}' parameter '{k}' must be finite")
            p[k] = fv
        self.params = p
        self.check()

    # --- parameters -------------------------------------------------------------------------
    def check(self) -> None:
        """Raise :class:`MorbenchError` for physically meaningless values."""

    @classmethod
    def bounds(cls, name: str, ctx: dict[str, float]) -> tuple[float, float]:
        """Bounds of the fitted coordinate of nonlinear parameter ``name``.

        ``ctx`` holds ``umax`` (largest |u|), ``ymax`` (largest |y|), ``dt`` and ``T`` (record
        length, s).  Default: unbounded.
        """
        return (-math.inf, math.inf)

    @classmethod
    def to_fitted(cls, name: str, value: float) -> float:
        """A parameter value in the coordinate the fit iterates (log for ``log_params``)."""
        return math.log(value) if name in cls.log_params else value

    @classmethod
    def from_fitted(cls, name: str, t: float) -> float:
        return math.exp(t) if name in cls.log_params else t

    # --- the diagnosis side -----------------------------------------------------------------
    @classmethod
    def applies(cls, model: Model) -> str | None:
        """None if the effect can be added to ``model``; else why not (one clause)."""
        return None

    @classmethod
    def accepts(cls, kind: str) -> str | None:
        """An effect already in a model may refuse another kind beside it (its fitter's
        structure): None if ``kind`` may be added, else why not (one clause)."""
        return None

    @classmethod
    def evidence(cls, ev: Any) -> tuple[str, list[dict[str, dict[str, float]]]]:
        """What the linear refit's residual says about this effect.

        ``ev`` is a :class:`morbench.diagnosis.rank.Evidence` (data, residual, frequency
        response ratio, helpers).  Returns a sentence and a list of starting values
        ``[{kind: {param: value}}, ...]`` for the fit (best guess first).
        """
        return "no evidence test", [{cls.kind: {k: cls.defaults.get(k, 0.0) for k in cls.nl}}]

    @classmethod
    def screen(cls, ev: Any, model: Model) -> str | None:
        """The default ranking's gate: None to fit this effect, else why its evidence does not
        point to it (one clause).  Only the default catalogue is screened; a kind named in
        ``kinds`` is always fitted.  Default: always fitted."""
        return None

    @classmethod
    def signature(cls, ev: Any) -> np.ndarray | None:
        """The residual this effect would leave in a linear model (N x p columns, e.g. the linear
        model's response to y^3), or None.  The screens weigh the signatures against each other
        (:meth:`~morbench.diagnosis.rank.Evidence.points_to`)."""
        return None

    def fitted_note(self) -> str | None:
        """A clause the evidence gains once the effect is fitted (e.g. a map's shape), or None."""
        return None

    def special_case_note(self, uncertainty: dict[str, float]) -> str | None:
        """A clause saying that the fitted effect is, within its standard errors
        (``uncertainty``: parameter -> sd), a simpler one it nests (:attr:`nests`), or None."""
        return None

    def reported(self, model: Model) -> dict[str, float | None]:
        """The parameters as the diagnosis reports them (derived quantities may be added)."""
        return dict(self.params)

    # --- the simulation side (each place uses its own hooks) --------------------------------
    def input_map(self, u: np.ndarray) -> np.ndarray:
        """place ``input``: the static map applied to the input samples."""
        return u

    def breakpoints(self) -> tuple[float, ...]:
        """Inputs at which :meth:`input_map` bends (a static map is piecewise linear)."""
        return ()

    def preimage(self, v: float) -> float:
        """An input that :meth:`input_map` sends to ``v`` (to carry breakpoints upstream)."""
        return v

    def input_kinks(self, v: np.ndarray, pre: Any = None, breakpoints: Any = ()) -> Any:
        """place ``input``, a map with memory (backlash): the kinks of its output for an input
        linear between the samples ``v`` seen through the static map ``pre`` before it (whose
        ``breakpoints`` are given on ``v``; a :class:`~morbench.diagnosis.simulate.Kinks`), or
        None for a static map (its :meth:`breakpoints` say where it bends)."""
        return None

    def restoring(self) -> tuple[float, float]:
        """place ``restoring``: this effect's (r2, r3) in rho(y) = r2 y^2 + r3 y^3."""
        return (0.0, 0.0)

    def output_map(self, y: np.ndarray) -> np.ndarray:
        """place ``output``: a static map on the linear part's output (identity here)."""
        return y

    def output_inverse(self, y: np.ndarray) -> np.ndarray:
        """The inverse of :meth:`output_map` (to estimate the initial state)."""
        return y

    def coulomb(self) -> float:
        """place ``restoring``: this effect's Coulomb friction level fc in fc sign(y')."""
        return 0.0

    # --- an effect that brings its own fitter and simulator ---------------------------------
    #: True where the effect simulates the whole model itself (:meth:`simulate_model`)
    simulates_model: ClassVar[bool] = False

    @classmethod
    def fitter(cls) -> Callable[..., Any] | None:
        """The effect's own fitter, called as ``fitter(u, y, dt, base, kinds, starts=...,
        max_nfev=..., label=..., hold=...)`` and returning a
        :class:`~morbench.diagnosis.fit_result.FitResult`; None (the default): the output-error
        fit of :func:`morbench.diagnosis.oefit.fit`."""
        return None

    def simulate_model(self, model: Model, u: np.ndarray, dt: float, x0: Any = (0.0, 0.0),
                       hold: str = "zoh") -> np.ndarray:
        """With :attr:`simulates_model`: the model's output from the initial (output, output
        rate) ``x0``."""
        raise MorbenchError(f"effect '{self.kind}' does not simulate a model by itself")

    # --- specs ------------------------------------------------------------------------------
    def to_spec(self) -> dict[str, Any]:
        return {"kind": self.kind, "params": dict(self.params)}

    def copy(self, **changes: float) -> Effect:
        return type(self)(**{**self.params, **changes})

    def __repr__(self) -> str:
        inner = ", ".join(f"{k}={v:.4g}" for k, v in self.params.items())
        return f"{self.kind}({inner})"


def positive(e: Effect, *keys: str) -> None:
    """Refuse zero or negative values of ``keys``."""
    for k in keys:
        if e.params[k] <= 0:
            raise MorbenchError(f"effect '{e.kind}' parameter '{k}' must be > 0")


def mechanical(model: Model) -> str | None:
    """None for a second-order model b0/(s^2 + a1 s + a0); else why not."""
    if model.order != 2 or np.trim_zeros(model.num, "f").size != 1:
        return "needs a second-order mechanical model b0/(s^2 + a1 s + a0)"
    return None
