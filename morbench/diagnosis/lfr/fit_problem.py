"""The output-error problem of a grey-box fit: which parameters are iterated, which projected.

The model (:mod:`~morbench.diagnosis.lfr.model`) with the linear part written as branches
(:class:`~morbench.diagnosis.lfr.fit_parts.LinearSpec`).  Its sampled output splits as::

    y_hat = a (y_loop(theta) + sum_k c_k m_k(theta) + sum_i d_i f_i(theta)) + y_0(theta)
            + sum_l e_l 1                                                               (1)

* ``y_loop(theta)``: the simulated output (:func:`~morbench.diagnosis.lfr.simulate.
  simulate_states`, the hold of the record) of the model with the projected parameters at zero;
* ``m_k``: the responses, exact under the hold, of ``s^k / D_j(s)`` of a branch ``j`` the forces
  do not act on (with the input maps and blocks before it and the output blocks after it): the
  output is linear in that branch's numerator ``c``;
* ``f_i``: the free-response sequences (:func:`~morbench.core.outputerror.simulate.mode_basis`)
  of the states off the forces' loop (those that do not drive the mass: a parallel mode, a
  sensor lag; every state when there is no internal force): their initial state enters
  linearly;
* ``e_l``: constants added at the output (an output offset): the output maps are ``h(s) = a s +
  y_0 + sum_l e_l``, checked numerically on the record's scale (a map that is not affine in
  its signal, or a parameter that is not a constant there, is iterated instead).

For fixed ``theta`` the least-squares ``(c, d, e)`` is solved inside the residual (variable
projection, Golub and Pereyra 1973; :mod:`morbench.core.outputerror.varpro`, eq. 2), so the
search runs over ``theta`` only: the denominators, the mass branch's numerator, the effects'
parameters and (``x0="free"``) the initial state of the loop's states (the mass's position and
velocity, an actuator lag's state, the memory states ``xi``), which enter nonlinearly.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm

from morbench.core.errors import MorbenchError
from morbench.core.outputerror import lsq, mode_basis

from .effect import Effect
from .fit_parts import LinearSpec
from .model import GreyBox
from .simulate import simulate, simulate_states

__all__ = ["FitProblem", "Param", "effect_names"]

X0_MODES = ("free", "rest")


@dataclass(frozen=True)
class Param:
    """One parameter: ``owner`` is ``("lin", k)``, ``("eff", j, name)``, ``("x0", i)`` (a
    path state), ``("xi0", i)`` (a memory state); ``role``: ``iter``, ``proj`` or ``fixed``."""

    name: str
    value: float
    lo: float
    hi: float
    owner: tuple
    role: str


def effect_names(effects: Sequence[Effect]) -> list[str]:
    """``kind`` per effect, ``kind#2``, ``kind#3`` for repeats (the parameter name prefixes)."""
    seen: dict[str, int] = {}
    out = []
    for e in effects:
        seen[e.kind] = seen.get(e.kind, 0) + 1
        out.append(e.kind if seen[e.kind] == 1 else f"{e.kind}#{seen[e.kind]}")
    return out


def _rebuilt(e: Effect, values: dict[str, float]) -> Effect:
    """``e`` with ``values`` for some parameters, at the same place (its ``state``/``into``)."""
    where = {k: v for k, v in (("state", e.state), ("into", e.into)) if v is not None}
    return type(e)(**where, **{**e.params, **values})


def _loop_states(model: GreyBox, pattern: np.ndarray) -> np.ndarray:
    """The path states that drive the forces' inputs (the velocity, and the position where a
    force reads it) through ``pattern`` (``pattern[i, j]``: state j drives state i); none
    without an internal force."""
    p = model.path
    on = np.zeros(p.order, dtype=bool)
    if not model.forces:
        return on
    on[p.vel] = True
    if p.pos is not None and any(e.needs_position for e in model.forces):
        on[p.pos] = True
    for _ in range(p.order):
        on = on | pattern[on, :].any(axis=0)
    return on


class FitProblem:
    """The residual of (1) as a function of the iterated parameters (module docstring).

    Parameters
    ----------
    linear : the linear part's branches and start coefficients.
    effects : the effects, at their start values.
    u, y, dt, hold : the record (1-D input and output, interval, ``"zoh"`` or ``"foh"``).
    fixed : parameter names held at their start values.
    x0 : ``"free"`` (every initial state estimated) or ``"rest"`` (the record starts at rest).
    """

    def __init__(self, linear: LinearSpec, effects: Sequence[Effect], u: np.ndarray,
                 y: np.ndarray, dt: float, hold: str, fixed: Iterable[str] = (),
                 x0: str = "free") -> None:
        if x0 not in X0_MODES:
            raise MorbenchError(f"x0 = {x0!r}: give one of {X0_MODES}")
        self.linear, self.effects = linear, tuple(effects)
        self.u, self.y, self.dt, self.hold, self.x0_mode = u, y, dt, hold, x0
        self.model0 = GreyBox(linear.part(), self.effects)
        self.prefix = effect_names(self.effects)
        fixed = set(fixed)
        self.params = self._layout(fixed)
        unknown = fixed - {p.name for p in self.params}
        if unknown:
            raise MorbenchError(f"fixed names {sorted(unknown)} are not parameters of this "
                                f"model; its parameters are {[p.name for p in self.params]}")
        self.iter = [p for p in self.params if p.role == "iter"]
        self.proj = [p for p in self.params if p.role == "proj"]
        for p in self.iter:
            if not math.isfinite(p.value):
                raise MorbenchError(f"parameter '{p.name}' starts at {p.value}; give a finite "
                                    "start or fix it")
        self.scale = self._scales()

    # --- the layout -------------------------------------------------------------------------
    def _layout(self, fixed: set[str]) -> list[Param]:
        model = self.model0
        self.affine = self._output_affine()
        # the pattern of A wherever the iterated coefficients may go (each moved off zero)
        moved = [v if n in fixed else v + 1.0
                 for n, v in zip(self.linear.names, self.linear.values, strict=True)]
        wide = GreyBox(self.linear.with_values(moved).part(), self.effects).path.A
        loop = _loop_states(model, (wide != 0.0) | (model.path.A != 0.0))
        forced = bool(model.forces)
        out: list[Param] = []
        for k, (name, v) in enumerate(zip(self.linear.names, self.linear.values, strict=True)):
            j = self.linear.branch_of(k)
            off_loop = not forced or not self.linear.branches[j].mass
            proj = self.affine and off_loop and self.linear.is_numerator(k)
            role = "fixed" if name in fixed else ("proj" if proj else "iter")
            out.append(Param(name, float(v), *self.linear.bounds(k), ("lin", k), role))
        for j, (e, pre) in enumerate(zip(self.effects, self.prefix, strict=True)):
            for nm in e.names:
                full = f"{pre}.{nm}"
                role = "fixed" if full in fixed else (
                    "proj" if self._is_constant(j, nm) else "iter")
                out.append(Param(full, e.params[nm], *e.bounds(nm), ("eff", j, nm), role))
        self.free_states = np.zeros(model.order, dtype=bool)
        if self.x0_mode == "free":
            iterated = loop if self.affine else np.ones(model.order, dtype=bool)
            self.free_states = ~iterated
            for i in np.flatnonzero(iterated):
                name = f"x0[{i}]"
                out.append(Param(name, 0.0, -math.inf, math.inf, ("x0", int(i)),
                                 "fixed" if name in fixed else "iter"))
            for i in range(model.n_memory):
                name = f"xi0[{i}]"
                out.append(Param(name, 0.0, -math.inf, math.inf, ("xi0", i),
                                 "fixed" if name in fixed else "iter"))
        return out

    def _probe(self) -> tuple[np.ndarray, np.ndarray]:
        rng = np.random.default_rng(0)
        s = float(np.std(self.y)) or 1.0
        return s * rng.standard_normal(64), s * rng.standard_normal(64)

    def _output_affine(self) -> bool:
        """The output maps are ``a s + b`` in their signal, ``a`` a constant."""
        h = self.model0.output_map
        s1, s2 = self._probe()
        z = h(np.zeros(64))
        a = h(np.ones(64)) - z
        tol = 1e-9 * (np.max(np.abs(h(s1))) + 1.0)
        return bool(np.ptp(a) <= tol and np.max(np.abs(h(s1 + s2) - h(s1) - h(s2) + z)) <= tol
                    and np.max(np.abs(h(2 * s1) - 2 * h(s1) + z)) <= tol)

    def _is_constant(self, j: int, name: str) -> bool:
        """An unbounded parameter of a static output map that adds a constant there."""
        e = self.effects[j]
        if e.place != "output" or e.block() is not None or e.bounds(name) != (-math.inf,
                                                                               math.inf):
            return False
        if not self.affine:
            return False
        s1, s2 = self._probe()
        v = e.params[name]
        d1 = _rebuilt(e, {name: v + 1.0}).map(s1) - e.map(s1)
        d2 = _rebuilt(e, {name: v + 1.0}).map(s2) - e.map(s2)
        d3 = _rebuilt(e, {name: v + 2.5}).map(s1) - e.map(s1)
        tol = 1e-9 * (np.max(np.abs(s1)) + abs(v) + 1.0)
        return bool(np.ptp(d1) <= tol and np.max(np.abs(d1 - d2)) <= tol
                    and np.max(np.abs(d3 - 2.5 * d1)) <= tol)

    def _scales(self) -> np.ndarray:
        """The iterated parameters' units: their start's size; a state's, its RMS at the
        start (the search runs on ``theta / scale``)."""
        X, _ = simulate_states(self.model0, self.u, self.dt, self.hold)
        rms = np.sqrt(np.mean(np.where(np.isfinite(X), X, 0.0) ** 2, axis=0))
        out = []
        for p in self.iter:
            if p.owner[0] == "x0":
                s = rms[p.owner[1]]
            elif p.owner[0] == "xi0":
                s = rms[self.model0.order + p.owner[1]]
            else:
                s = abs(p.value)
            out.append(s if s > 0 and math.isfinite(s) else 1.0)
        return np.array(out)

    # --- the model at given parameters --------------------------------------------------------
    @property
    def names_free(self) -> list[str]:
        """The estimated parameters: iterated, projected, then the free-response ones."""
        return ([p.name for p in self.iter] + [p.name for p in self.proj]
                + [f"free[{i}]" for i in range(int(self.free_states.sum()))])

    def values(self, theta: np.ndarray, coef: np.ndarray | None = None) -> dict[str, float]:
        """Every parameter by name: the iterated ones from ``theta`` (in units of
        :attr:`scale`), the projected ones from ``coef`` (zero when None)."""
        vals = {p.name: p.value for p in self.params}
        for p, t, s in zip(self.iter, theta, self.scale, strict=True):
            vals[p.name] = float(t * s)
        for i, p in enumerate(self.proj):
            vals[p.name] = 0.0 if coef is None else float(coef[i])
        return vals

    def build(self, vals: dict[str, float]) -> tuple[LinearSpec, list[Effect], np.ndarray,
                                                     np.ndarray]:
        """The linear part, the effects and the loop's initial states ``(x0, xi0)``."""
        lin = self.linear.with_values([vals[n] for n in self.linear.names])
        effs = [_rebuilt(e, {nm: vals[f"{pre}.{nm}"] for nm in e.names})
                for e, pre in zip(self.effects, self.prefix, strict=True)]
        x0 = np.zeros(self.model0.order)
        xi0 = np.zeros(self.model0.n_memory)
        for p in self.params:
            if p.owner[0] == "x0":
                x0[p.owner[1]] = vals[p.name]
            elif p.owner[0] == "xi0":
                xi0[p.owner[1]] = vals[p.name]
        return lin, effs, x0, xi0

    def _branch_column(self, lin: LinearSpec, effs: list[Effect], k: int) -> np.ndarray:
        """``m_k`` of (1): the response of ``s^i / D_j`` through the input and output blocks."""
        j, _, idx = lin.where[k]
        num = np.zeros(len(lin.branches[j].num))
        num[idx] = 1.0
        around = [e for e in effs if e.place == "input"] + \
            [e for e in effs if e.place == "output" and e.block() is not None]
        part = lin.branch_part(j, num)
        return simulate(GreyBox(part, around), self.u, self.dt, self.hold)

    def design(self, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(y_loop + y_0, M)`` of (1) at ``theta``: the output with the projected parameters
        at zero, and the columns of the projected ones, then the free responses."""
        lin, effs, x0, xi0 = self.build(self.values(theta))
        model = GreyBox(lin.part(), effs)
        yb = simulate(model, self.u, self.dt, self.hold, x0=x0, xi0=xi0)
        h = model.output_map
        a = float(h(np.ones(1))[0] - h(np.zeros(1))[0])
        cols = []
        for p in self.proj:
            if p.owner[0] == "lin":
                cols.append(a * self._branch_column(lin, effs, p.owner[1]))
            else:
                j, nm = p.owner[1], p.owner[2]
                one = GreyBox(model.linear, effs[:j] + [_rebuilt(effs[j], {nm: 1.0})]
                              + effs[j + 1:]).output_map(np.zeros(1))[0]
                cols.append(np.full(self.y.size, float(one - h(np.zeros(1))[0])))
        F = self.free_states
        if F.any():
            Phi = expm(model.path.A[np.ix_(F, F)] * self.dt)
            cols += list((a * mode_basis(Phi, self.y.size)).T)
        M = np.column_stack(cols) if cols else np.zeros((self.y.size, 0))
        return yb, M

    def solve(self, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                                np.ndarray]:
        """``(r, coef, y_base, M)``: the projected residual, the least-squares coefficients."""
        yb, M = self.design(theta)
        coef = lsq(M, self.y - yb) if M.shape[1] else np.zeros(0)
        return self.y - yb - M @ coef, coef, yb, M

    def residual(self, theta: np.ndarray) -> np.ndarray:
        """The projected residual; a constant ``1e6 (1 + max |y|)`` where the model cannot
        be simulated (non-finite output, a parameter the model refuses)."""
        try:
            with np.errstate(all="ignore"):
                r = self.solve(theta)[0]
        except (MorbenchError, np.linalg.LinAlgError, ValueError, OverflowError):
            r = None
        if r is None or not np.all(np.isfinite(r)):
            return np.full(self.y.size, 1e6 * (1.0 + float(np.max(np.abs(self.y)))))
        return r

    def fitted(self, theta: np.ndarray, coef: np.ndarray) -> tuple[GreyBox, LinearSpec,
                                                                   np.ndarray, np.ndarray]:
        """The model at ``(theta, coef)`` and its initial state ``(x0, xi0)``: the off-loop
        states' from the fitted free response (least squares on the observability
        sequence ``a C_F Phi_FF^k``)."""
        vals = self.values(theta, coef)
        lin, effs, x0, xi0 = self.build(vals)
        model = GreyBox(lin.part(), effs)
        F = self.free_states
        if F.any():
            _, M = self.design(theta)
            d = coef[len(self.proj):]
            yf = M[:, M.shape[1] - d.size:] @ d
            h = model.output_map
            a = float(h(np.ones(1))[0] - h(np.zeros(1))[0])
            Phi = expm(model.path.A[np.ix_(F, F)] * self.dt)
            obs = np.empty((self.y.size, int(F.sum())))
            row = a * model.path.C[F]
            for k in range(self.y.size):
                obs[k] = row
                row = row @ Phi
            x0[F] = np.linalg.lstsq(obs, yf, rcond=None)[0]
        return model, lin, x0, xi0
