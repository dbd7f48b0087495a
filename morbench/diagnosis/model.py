"""Model specs with effects: ``{"num": [...], "den": [...], "effects": [...]}``.

The linear part is any spec :func:`morbench.core.systems.system_from_spec` accepts (transfer
function
or state space).  ``effects`` is a list of ``{"kind": ..., "params": {...}}`` from the catalogue in
:mod:`morbench.diagnosis.effects`.  :meth:`Model.to_spec` writes a spec that :func:`load_model`
(and so ``--model``) reads back, so the diagnose/add loop can continue from a saved file.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import control as ct
import numpy as np

from morbench.core.errors import MorbenchError
from morbench.core.systems import check_spec_keys, coefficients, poles, system_from_spec
from morbench.reduction.modelspec import resolve_model

from .effects import Effect, effect_from_spec, path_key
from .simulate import (
    Mechanical,
    check_hold,
    friction_response,
    linear_response,
    mechanical_realization,
    realize,
    restoring_response,
)

__all__ = ["Model", "load_model", "model_from_spec", "path_kinks"]


@dataclass
class Model:
    """A continuous-time SISO model ``num/den`` plus effects (or a fixed MIMO state space)."""

    num: np.ndarray | None = None
    den: np.ndarray | None = None
    effects: list[Effect] = field(default_factory=list)
    ss: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None = None
    label: str = "model"

    # --- construction -----------------------------------------------------------------------
    @classmethod
    def from_system(
        cls, sys: ct.LTI, effects: Sequence[Effect] = (), label: str = "model"
    ) -> Model:
        if sys.ninputs == 1 and sys.noutputs == 1:
            num, den = coefficients(sys)
            num = np.trim_zeros(num, "f")
            if num.size == 0:
                num = np.array([0.0])
            m = cls(num=num, den=den, effects=list(effects), label=label)
        else:
            if effects:
                raise MorbenchError("effects need a SISO model; this model has several channels")
            s = ct.ss(sys)
            m = cls(ss=(s.A, s.B, s.C, s.D), label=label)
        m._check()
        return m

    def _check(self) -> None:
        kinds = [e.kind for e in self.effects]
        for k in set(kinds):
            if kinds.count(k) > 1:
                raise MorbenchError(f"the model lists effect '{k}' twice; give each effect once")
        self.effects.sort(key=path_key)
        if self.num is not None and self.num.size > self.den.size:
            raise MorbenchError("the model is improper (numerator degree above denominator); "
                                "give a proper transfer function")
        for e in self.effects:  # each effect's applicability rule, on the model it sits in
            why = type(e).applies(self)
            if why is not None:
                raise MorbenchError(f"{e.kind} {why}; this model is {self.describe()}")

    # --- queries ----------------------------------------------------------------------------
    @property
    def siso(self) -> bool:
        return self.ss is None

    @property
    def order(self) -> int:
        if self.ss is not None:
            return int(self.ss[0].shape[0])
        return int(self.den.size - 1)

    def effect(self, kind: str) -> Effect | None:
        return next((e for e in self.effects if e.kind == kind), None)

    @property
    def nonlinear_state(self) -> bool:
        """True when an effect acts inside the dynamics (a restoring force): the model is then
        simulated by :meth:`simulate_nonlinear`, its initial state fitted by iteration."""
        return any(e.place == "restoring" for e in self.effects)

    def restoring(self) -> tuple[float, float]:
        """(r2, r3) of the restoring force rho(y) = r2 y^2 + r3 y^3 (summed over effects)."""
        r2 = sum(e.restoring()[0] for e in self.effects)
        r3 = sum(e.restoring()[1] for e in self.effects)
        return float(r2), float(r3)

    @property
    def output_mapped(self) -> bool:
        """True when a static map acts on the linear part's output (Wiener): :meth:`simulate`
        returns the linear part's response, :meth:`apply_output` maps it."""
        return any(type(e).output_map is not Effect.output_map for e in self.effects)

    def apply_output(self, y: np.ndarray) -> np.ndarray:
        for e in self.effects:
            y = e.output_map(y)
        return y

    def invert_output(self, y: np.ndarray) -> np.ndarray:
        for e in reversed(self.effects):
            y = e.output_inverse(y)
        return y

    @property
    def kinds(self) -> list[str]:
        return [e.kind for e in self.effects]

    def describe(self) -> str:
        if self.ss is not None:
            A, B, C, _ = self.ss
            return f"state space, {A.shape[0]} states, {B.shape[1]} inputs, {C.shape[0]} outputs"
        s = f"order {self.order} (numerator degree {self.num.size - 1})"
        if self.effects:
            s += " + " + " + ".join(repr(e) for e in self.effects)
        return s

    def linear_system(self) -> ct.LTI:
        """The linear part as a python-control system (without effects)."""
        if self.ss is not None:
            return ct.ss(*self.ss)
        return ct.tf(self.num, self.den)

    def to_spec(self) -> dict[str, Any]:
        if self.ss is not None:
            A, B, C, D = self.ss
            return {"A": A.tolist(), "B": B.tolist(), "C": C.tolist(), "D": D.tolist()}
        spec: dict[str, Any] = {"num": [float(v) for v in self.num],
                                "den": [float(v) for v in self.den]}
        if self.effects:
            spec["effects"] = [e.to_spec() for e in self.effects]
        return spec

    def with_effects(self, effects: Sequence[Effect]) -> Model:
        return Model(num=self.num.copy(), den=self.den.copy(), effects=list(effects),
                     label=self.label)

    # --- simulation -------------------------------------------------------------------------
    def input_path(self, u: np.ndarray) -> np.ndarray:
        """Static input effects (input bias, deadzone, saturation) applied to the samples."""
        v = np.asarray(u, dtype=float)
        for e in self.effects:
            v = e.input_map(v)
        return v

    def input_kinks(self):
        """The kinks function of the input path when it holds a map with memory (backlash,
        after the static maps), or None (:func:`path_kinks`)."""
        return path_kinks(self.effects)

    def input_breakpoints(self) -> list[float]:
        """Inputs u at which the static input path bends (each effect's breakpoints carried
        back through the effects before it)."""
        out: list[float] = []
        for i, e in enumerate(self.effects):
            for b in e.breakpoints():
                for prev in reversed(self.effects[:i]):
                    b = prev.preimage(b)
                out.append(float(b))
        return out

    def output_row(self) -> tuple[np.ndarray, float, Any]:
        """Output coefficients on the realization's states, direct feedthrough of the (delayed,
        mapped) input, and the realization.  With a lag the base's feedthrough acts on the lag
        state and is part of the row."""
        lag = self.effect("lag")
        res = self.effect("resonance")
        R = realize(self.den, lag.params["pole"] if lag else None,
                    (res.params["omega"], res.params["zeta"]) if res else None)
        n = self.order
        num = np.zeros(n + 1)
        num[n + 1 - self.num.size:] = self.num
        b_asc = num[::-1]
        bn = b_asc[n]
        c = np.zeros(R.A.shape[0])
        c[R.base] = b_asc[:n] - bn * R.a_asc
        dfeed = bn
        if R.lag is not None:
            c[R.lag] += bn
            dfeed = 0.0
        if res is not None:
            c[R.res] = [res.params["r0"], res.params["r1"]]
        return c, dfeed, R

    def simulate(self, u: np.ndarray, dt: float,
                 hold: str = "zoh") -> tuple[np.ndarray, np.ndarray]:
        """Zero-state response (N x p) and the free-response matrix Ob (N*p x nstates).

        ``y = y_forced + Ob @ x0`` for an initial state ``x0`` of the model's realization (for SISO
        models: [lag state], the companion states z, z', ... of 1/den, [resonance states]).
        ``hold`` is the input's inter-sample behaviour, ``"zoh"`` or ``"foh"``
        (:mod:`morbench.diagnosis.simulate`).
        """
        hold = check_hold(hold)
        u = np.asarray(u, dtype=float)
        if u.ndim == 1:
            u = u[:, None]
        N = u.shape[0]
        if self.ss is not None:
            A, B, C, D = self.ss
            if B.shape[1] != u.shape[1]:
                raise MorbenchError(f"the model has {B.shape[1]} inputs, the data {u.shape[1]}")
            n = A.shape[0]
            X = np.zeros((N, n))
            W = np.zeros_like(u)
            Phi = np.eye(n)
            for j in range(B.shape[1]):
                Xj, W[:, j], Phi = linear_response(A, B[:, [j]], u[:, j], dt, hold=hold)
                X = X + Xj
            y = X @ C.T + W @ D.T
            Ob = _free_matrix(Phi, C, N)
            return y, Ob
        if u.shape[1] != 1:
            raise MorbenchError(f"the model has 1 input, the data {u.shape[1]}")
        off = self.effect("offset")
        yoff = off.params["output"] if off else 0.0
        if self.nonlinear_state:
            raise MorbenchError("internal: use simulate_nonlinear for a restoring-force model")
        delay = self.effect("delay")
        tau = delay.params["tau"] if delay else 0.0
        c, dfeed, R = self.output_row()
        X, w, Phi = linear_response(R.A, R.B, u[:, 0], dt, tau=tau, hold=hold,
                                    input_map=self.input_path,
                                    breakpoints=self.input_breakpoints(),
                                    input_kinks=self.input_kinks())
        y = X @ c + yoff
        if dfeed:
            y = y + dfeed * w
        Ob = _free_matrix(Phi, c[None, :], N)
        return y[:, None], Ob

    def simulate_nonlinear(self, u: np.ndarray, dt: float, x0=(0.0, 0.0),
                           hold: str = "zoh", ymax: float = 0.0) -> np.ndarray:
        """A restoring-force model's output from the initial (position, velocity) ``x0``:
        ``y'' + a1 y' + a0 y + rho(y) = b0 f(u(t - tau))`` plus the output offset, through the
        output map (Wiener) if there is one."""
        own = next((e for e in self.effects if e.simulates_model), None)
        if own is not None:  # an effect that simulates the model itself (sqrt_outflow)
            return own.simulate_model(self, u, dt, x0, hold)
        return self.apply_output(self._nonlinear_output(u, dt, x0, hold, ymax))

    def _nonlinear_output(self, u, dt, x0, hold, ymax) -> np.ndarray:
        off = self.effect("offset")
        yoff = off.params["output"] if off else 0.0
        fc = sum(e.coulomb() for e in self.effects)
        lag, res = self.effect("lag"), self.effect("resonance")
        sensor, delay = self.effect("sensor_lag"), self.effect("delay")
        if fc and (lag or res or sensor):
            # stick-slip with a lag, a mode or a sensor lag: the event-aware chain
            return friction_response(
                float(self.den[1]), float(self.den[2]), float(self.num[-1]), self.restoring(),
                fc, u, dt, x0, tau=delay.params["tau"] if delay else 0.0, hold=hold,
                input_map=self.input_path, breakpoints=self.input_breakpoints(),
                input_kinks=self.input_kinks(),
                lag_pole=lag.params["pole"] if lag else None,
                res=tuple(res.params[k] for k in ("omega", "zeta", "r1", "r0")) if res else None,
                sensor_pole=sensor.params["pole"] if sensor else None, ymax=ymax) + yoff
        if lag is not None or res is not None:
            X, R = self.nonlinear_states(u, dt, x0, hold, ymax)
            return X @ R.cout + yoff
        a1, a0 = float(self.den[1]), float(self.den[2])
        b0 = float(self.num[-1])
        A = np.array([[0.0, 1.0], [-a0, -a1]])
        B = np.array([[0.0], [1.0]])
        c = np.array([1.0, 0.0])
        x0 = tuple(float(v) for v in x0)
        if sensor is not None:  # a third state, the sensor's, starting at the position
            p = sensor.params["pole"]
            A = np.array([[0.0, 1.0, 0.0], [-a0, -a1, 0.0], [p, 0.0, -p]])
            B = np.array([[0.0], [1.0], [0.0]])
            c = np.array([1.0, 0.0, 0.0])
            x0 = (x0[0], x0[1], x0[0])
        f = self.input_path

        def fmap(z: np.ndarray) -> np.ndarray:
            return b0 * f(z)

        X, _ = restoring_response(A, B, c, self.restoring(),
                                  np.asarray(u, dtype=float).reshape(-1), dt, x0,
                                  tau=delay.params["tau"] if delay else 0.0, hold=hold,
                                  input_map=fmap, breakpoints=self.input_breakpoints(),
                                  ymax=ymax, coulomb=fc, input_kinks=self.input_kinks())
        return X[:, -1 if sensor is not None else 0] + yoff

    simulate_duffing = simulate_nonlinear  # the name of the cubic-only version

    def nonlinear_states(self, u: np.ndarray, dt: float, x0=(0.0, 0.0), hold: str = "zoh",
                         ymax: float = 0.0) -> tuple[np.ndarray, Mechanical]:
        """A restoring-force model with an actuator lag and/or a parallel mode: the states at
        the samples and the realization (:func:`~morbench.diagnosis.simulate.
        mechanical_realization`; the output, before the offset, is ``X @ R.cout``)."""
        lag, res = self.effect("lag"), self.effect("resonance")
        sensor, delay = self.effect("sensor_lag"), self.effect("delay")
        rho = self.restoring()
        R = mechanical_realization(
            float(self.den[1]), float(self.den[2]), float(self.num[-1]), x0, rho,
            lag.params["pole"] if lag else None,
            tuple(res.params[k] for k in ("omega", "zeta", "r1", "r0")) if res else None,
            sensor.params["pole"] if sensor else None)
        X, _ = restoring_response(R.A, R.B, R.cpos, rho, np.asarray(u, dtype=float).reshape(-1),
                                  dt, R.x0, tau=delay.params["tau"] if delay else 0.0,
                                  hold=hold, input_map=self.input_path,
                                  breakpoints=self.input_breakpoints(), ymax=ymax, bf=R.bf,
                                  input_kinks=self.input_kinks())
        return X, R


def path_kinks(effects: Sequence[Effect]):
    """``u -> Kinks`` of an input path (effects in signal-path order) holding a map with memory
    (backlash): the static input maps before it (input bias, deadzone, saturation, Hammerstein)
    act first, the play last; None when the path has no memory (its breakpoints say where it
    bends)."""
    inp = [e for e in effects if e.place == "input"]
    mem = [e for e in inp if e.input_kinks(np.zeros(1)) is not None]
    if not mem:
        return None
    before = inp[:inp.index(mem[0])]
    bps: list[float] = []
    for i, e in enumerate(before):
        for b in e.breakpoints():
            for prev in reversed(before[:i]):
                b = prev.preimage(b)
            bps.append(float(b))

    def pre(z: np.ndarray) -> np.ndarray:
        for e in before:
            z = e.input_map(z)
        return z

    def kinks(u: np.ndarray):
        return mem[0].input_kinks(u, pre if before else None, bps)
    return kinks


def _free_matrix(Phi: np.ndarray, C: np.ndarray, N: int) -> np.ndarray:
    """O with rows C Phi^k (stacked per output) so that y_free = O x0."""
    n = Phi.shape[0]
    p = C.shape[0]
    if n == 0:
        return np.zeros((N * p, 0))
    Ob = np.empty((N, p, n))
    M = np.eye(n)
    # doubling blocks keep it vectorised: rows k in [0, 1), [1, 2), [2, 4) ...
    Ob[0] = C
    filled = 1
    P = Phi.copy()
    while filled < N:
        m = min(filled, N - filled)
        Ob[filled:filled + m] = Ob[:m] @ P
        filled += m
        P = P @ P
    del M
    return Ob.reshape(N * p, n) if p > 1 else Ob[:, 0, :]


def model_from_spec(spec: Mapping[str, Any], label: str = "model") -> Model:
    """A :class:`Model` from a spec dict (linear spec keys plus optional ``effects``)."""
    check_spec_keys(spec, extra=("effects", "name", "note", "x0"))
    lin = {k: v for k, v in spec.items() if k not in ("effects", "name", "note", "x0")}
    effects_spec = spec.get("effects", []) or []
    if not isinstance(effects_spec, list):
        raise MorbenchError("'effects' must be a list of {'kind': ..., 'params': {...}} objects")
    effects = [effect_from_spec(e) for e in effects_spec]
    return Model.from_system(system_from_spec(lin), effects, label=label)


def require_stable(model: Model, what: str) -> None:
    """Refuse an unstable model for a comparison with data: its simulation diverges."""
    p = np.asarray(poles(model.linear_system()))
    bad = p[p.real >= 0]
    if bad.size:
        raise MorbenchError(
            f"{what} needs a stable model; this one has a pole at {bad[0]:.4g} "
            "(a simulation from it diverges): fix the model or identify one first (morbench fit)"
        )


def load_model(text: str | Mapping[str, Any] | Model | ct.LTI) -> Model:
    """``--model``: inline JSON, a JSON file, ``CASE:published:NAME[:printed]``, or a
    spec/system/Model (the text forms are resolved by
    :func:`morbench.reduction.modelspec.resolve_model`).
    """
    if isinstance(text, Model):
        return text
    if isinstance(text, ct.LTI):
        return Model.from_system(text)
    from .modelfile import model_spec  # fit --json reports and fit --save files

    if isinstance(text, Mapping):
        return model_from_spec(model_spec(text))
    src = resolve_model(text)
    if src.system is not None:
        return Model.from_system(src.system, label=src.label)
    label = src.path.name if src.path is not None else src.label
    return model_from_spec(model_spec(src.spec), label=label)
