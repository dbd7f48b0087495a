"""One simulator of the grey-box model: the linear part exact under the hold, the forces by ETDRK4.

The model (:mod:`~morbench.diagnosis.lfr.model`) in its LFR form, with the memory states
appended to the state, ``X = (x, xi)``::

    X' = L X + b v(t) + N(X),   L = diag(A, 0),   b = (B, 0),
    N(X) = (E phi(G x, xi), g(G x, xi))                                                 (1)

and the input ``v(t) = f(u(t))``: ``u`` held constant between samples (``"zoh"``) or linear
(``"foh"``), ``f`` the static input maps.  Under FOH ``f(u(t))`` bends where ``u(t)`` crosses a
breakpoint of ``f`` (the core's :func:`~morbench.core.outputerror.simulate.find_kinks`); the samples
and those kinks are the *knots*, between which ``v`` is exactly constant or linear.

* **No internal force**: (1) is linear and the core engine simulates it exactly
  (:func:`~morbench.core.outputerror.simulate.linear_response`, the ZOH/FOH discretization of
  :func:`~morbench.core.outputerror.simulate.hold_taps`), plus the free response of ``x0``.
* **Internal forces**: the exponential Runge-Kutta scheme ETDRK4 of Cox & Matthews (2002,
  J. Comput. Phys. 176, 430-455, their ETD4RK) on each knot interval, split into equal
  substeps of length ``h``.  The linear flow ``e^{Lh}`` and the input (linear inside a
  substep, through ``phi_1(Lh) b`` and ``phi_2(Lh) b``: the core's FOH discretization
  :func:`~morbench.core.outputerror.simulate.hold_taps` over the substep) are exact; only ``N`` is
  approximated, by the scheme's polynomial in time.  With ``N = 0`` the result is the exact
  sampled linear response.  On the memory states (``L = 0`` there) ETDRK4 is classical RK4.
  Why ETDRK4 and not RK4 on the whole state: an actuator lag, a sensor lag or a flexible mode
  may be much faster than the force's loop; in ETDRK4 they are exact and set no substep.
* **Substeps** are set by the loop the forces close: ``|lambda| h <= 0.05`` for the fastest
  eigenvalue of the Jacobian ``L + dN/dX`` (finite differences of ``N``) restricted to the
  states on the loop (reached from where ``N`` writes and reaching where it reads), at the
  states the run reaches (re-run with more substeps when they ask for them, or with four
  times as many when the run diverged: a free mass has no linear rate to start from).  With
  events the whole Jacobian counts (the events use RK4 partial steps, below).
* **Events** (a force that :attr:`~morbench.diagnosis.lfr.effect.Effect.switches` at a
  velocity zero, Bouc-Wen's ``|y'|``, or :attr:`~morbench.diagnosis.lfr.effect.Effect.sticks`,
  Coulomb friction): each substep is taken with the direction ``s`` frozen.  When the velocity
  changes sign inside it (checked at its end and, when the velocity is small against the
  acceleration, at :data:`SCAN` points inside), the crossing is located by bisection to 1e-13
  of the substep (classical RK4 partial steps from the substep's start, accurate to about
  1e-10 at ``|lambda| h <= 0.05``), the velocity set to zero there, and Karnopp's rule
  decides: slide on in the direction of the net force ``F`` of everything else on the mass
  where ``|F|`` exceeds the stick band, else stick (without a sticking force: on, in the
  direction of ``F``).  While stuck, the velocity equation is
  frozen (``x_vel = 0``, the friction takes ``F``), the rest of the state moves on, and the
  break-away where ``|F|`` reaches the band is located by bisection in the same way.  A kink
  of a force or a rate elsewhere (a sign change of an effect's ``kinks``, Bouc-Wen's ``xi``)
  ends the step there by the same bisection, and the integration restarts from it.

An input effect that acts in time (a delay, a play) makes the knots those of the input path
as a piecewise-linear signal (:meth:`~morbench.diagnosis.lfr.model.GreyBox.input_knots`,
:mod:`~morbench.diagnosis.lfr.knots`); without forces the linear path is then integrated
exactly over each knot interval (:func:`_linear_knots`).  Forces on chosen states
(:attr:`~morbench.diagnosis.lfr.model.GreyBox.sites`) and clamps (level caps, with their
events: :mod:`~morbench.diagnosis.lfr.clamps`) run the numpy sweep.

Without events the sweep over the knot intervals is compiled
(:mod:`~morbench.diagnosis.lfr.compiled`, where every internal effect offers its compiled
force and rate), with stick-slip events too where no effect has kinks
(:mod:`~morbench.diagnosis.lfr.compiled_events`); the rest runs in Python and numpy.
Accuracy against ``scipy.integrate.solve_ivp`` (DOP853, rtol 1e-10, events for the friction):
``tests/diagnosis/test_lfr_simulate.py`` and ``docs/greybox.md``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from scipy.linalg import expm

from morbench.core.errors import MorbenchError
from morbench.core.outputerror.simulate import check_hold, find_kinks, hold_taps, linear_response

from .clamps import Clamps
from .compiled import right_hand_side, sweep_smooth
from .compiled_events import sweep_events
from .model import GreyBox

__all__ = ["RATE_STEP", "SCAN", "simulate", "simulate_states"]

RATE_STEP = 0.05  # |lambda| h of the fastest eigenvalue on the forces' loop, per substep
SCAN = 16  # points at which a substep is checked for a velocity dipping through zero and back
MAX_EVENTS = 8  # events handled inside one substep (a guard against chattering)
#: a timed model's knot intervals' lengths (in samples) are rounded to this many digits, so
#: that the intervals a delay shifts share their matrices (the knot times' rounding at t ~ 1e4
#: is 1e-12)
LENGTH_DIGITS = 10


def simulate(model: GreyBox, u: np.ndarray, dt: float, hold: str = "zoh",
             x0: Sequence[float] | None = None, xi0: Sequence[float] | None = None,
             max_substeps: int = 2000, compiled: bool = True) -> np.ndarray:
    """The sampled output ``y[k]`` of ``model`` driven by ``u[k]`` under ``hold``.

    ``x0``: the linear path's state at the first sample (blocks included, default zero);
    ``xi0``: the memory states' (default zero).  NaN from a sample where the state left 1e150.
    ``compiled``: the sweep of :mod:`~morbench.diagnosis.lfr.compiled` where every internal
    effect offers one and none has events; False: the pure-Python sweep (the reference).
    """
    return simulate_states(model, u, dt, hold, x0, xi0, max_substeps, compiled)[1]


def simulate_states(model: GreyBox, u: np.ndarray, dt: float, hold: str = "zoh",
                    x0: Sequence[float] | None = None, xi0: Sequence[float] | None = None,
                    max_substeps: int = 2000, compiled: bool = True
                    ) -> tuple[np.ndarray, np.ndarray]:
    """``(X, y)``: the states ``(x, xi)`` at the samples (N x (n + m)) and the output."""
    hold = check_hold(hold)
    u = np.asarray(u, dtype=float).reshape(-1)
    if u.size < 2 or not np.all(np.isfinite(u)):
        raise MorbenchError("the input needs at least 2 finite samples; remove NaN/inf values")
    if not (math.isfinite(dt) and dt > 0):
        raise MorbenchError(f"the sample time dt = {dt} must be finite and > 0")
    lfr = model.lfr()
    n, m = model.order, model.n_memory
    X0 = np.zeros(n + m)
    for name, given, sl, size in (("x0", x0, slice(0, n), n), ("xi0", xi0, slice(n, n + m), m)):
        if given is not None:
            g = np.asarray(given, dtype=float).reshape(-1)
            if g.size != size or not np.all(np.isfinite(g)):
                raise MorbenchError(f"{name} needs {size} finite values (the model has {size} "
                                    f"such states), got {g.size}")
            X0[sl] = g
    if model.timed:  # an input effect in time: the input path as knot intervals
        v_samples = model.input_knots(u, hold, dt)[3]
    else:
        v_samples = model.input_map(u)
    if not model.forces:
        X = _linear(model, u, dt, hold, X0[:n])
    else:
        X = _Engine(model, dt, max_substeps, compiled).run(u, hold, X0)
    y = model.output_map(X[:, :n] @ lfr.C + lfr.D * v_samples)
    return X, y


def _linear(model: GreyBox, u, dt, hold, x0) -> np.ndarray:
    """The exact response of the linear path (no internal force) from ``x0``."""
    lfr = model.lfr()
    if model.timed:
        return _linear_knots(lfr.A, lfr.B, model.input_knots(u, hold, dt)[:3], dt, x0, u.size)
    X, _, Phi = linear_response(lfr.A, lfr.B[:, None], u, dt, hold=hold,
                                input_map=model.input_map,
                                breakpoints=model.input_breakpoints())
    if np.any(x0):
        x = x0.copy()
        for k in range(u.size):
            X[k] += x
            x = Phi @ x
    return X


def _linear_knots(A: np.ndarray, B: np.ndarray, knots, dt: float, x0: np.ndarray,
                  N: int) -> np.ndarray:
    """The exact response of ``x' = A x + B v(t)`` from ``x0`` to the knot intervals ``(t,
    va, vb)`` (linear inside each: the core's FOH discretization over its length,
    :func:`~morbench.core.outputerror.simulate.hold_taps`); the states at the samples."""
    t, va, vb = knots
    taps: dict[float, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
    out = np.empty((N, A.shape[0]))
    x = np.asarray(x0, dtype=float).copy()
    out[0] = x
    for q in range(va.size):
        h = round(float(t[q + 1] - t[q]), LENGTH_DIGITS) * dt
        c = taps.get(h)
        if c is None:
            Phi, tp, _ = hold_taps(A, B[:, None], h, 0.0, "foh")
            c = taps[h] = (Phi, tp[1], tp[0])
        x = c[0] @ x + c[1] * va[q] + c[2] * vb[q]
        r = round(t[q + 1])
        if abs(t[q + 1] - r) < 1e-9:
            out[int(r)] = x
    return out


def _knots(model: GreyBox, u: np.ndarray, hold: str, dt: float = 1.0):
    """Knot times (in samples) and the mapped input at each knot interval's start and end."""
    if model.timed:
        return model.input_knots(u, hold, dt)[:3]
    N = u.size
    if hold == "zoh":
        v = model.input_map(u)
        return np.arange(N, dtype=float), v[:-1], v[:-1]
    t = np.arange(N, dtype=float)
    bps = model.input_breakpoints()
    if bps:
        k = find_kinks(u, model.input_map, bps)
        if not k.empty:
            inner = (k.nodes[:, 1:-1] + k.rows[:, None])[k.nodes[:, 1:-1] < 1.0]
            t = np.unique(np.r_[t, inner.ravel()])
    v = model.input_map(np.interp(t, np.arange(N), u))
    return t, v[:-1], v[1:]


def _phis(Lm: np.ndarray, h: float) -> tuple[np.ndarray, ...]:
    """``e^{Lh}, phi_1(Lh), phi_2(Lh), phi_3(Lh)`` from one exponential of the block matrix
    ``[[L h, I, 0, 0], [0, 0, I, 0], [0, 0, 0, I], [0, 0, 0, 0]]`` (its first block row)."""
    k = Lm.shape[0]
    M = np.zeros((4 * k, 4 * k))
    M[:k, :k] = Lm * h
    for j in range(3):
        M[j * k:(j + 1) * k, (j + 1) * k:(j + 2) * k] = np.eye(k)
    with np.errstate(over="ignore", invalid="ignore"):
        top = expm(M)[:k]
    return tuple(top[:, j * k:(j + 1) * k] for j in range(4))


class _Engine:
    """ETDRK4 with events on the state ``X = (x, xi)`` of (1); see the module docstring."""

    def __init__(self, model: GreyBox, dt: float, max_substeps: int,
                 compiled: bool = True) -> None:
        lfr = model.lfr()
        jit = not model.targeted and all(
            e.jit_force is not None and e.jit_rate is not None for e in model.forces)
        self.smooth = not model.switches and jit  # the compiled sweep can take it
        self.fast = compiled and self.smooth
        self.fast_events = compiled and jit and model.switches and not any(
            e.has_kinks for e in model.forces)
        self.model, self.dt, self.cap = model, float(dt), int(max_substeps)
        self.n = n = model.order
        self.k = k = n + model.n_memory
        path = model.path
        self.pos, self.vel, self.row = path.pos, path.vel, path.row
        L = np.zeros((k, k))
        L[:n, :n] = lfr.A
        b = np.zeros(k)
        b[:n] = lfr.B
        Ls, bs = L.copy(), b.copy()  # stuck: the velocity equation frozen
        if self.vel is not None:
            Ls[self.vel], bs[self.vel] = 0.0, 0.0
        self.ops = {1: (L, b), 0: (Ls, bs)}
        self.limit = model.hold_limit()
        self.cache: dict[tuple[float, object], tuple[np.ndarray, ...]] = {}
        caps = [(site[2], site[3], e.clamp_share(), e.clamp_level())
                for e, site in zip(model.forces, model.sites, strict=True) if e.clamps]
        self.clamps = Clamps(self, caps) if caps else None

    def operator(self, key) -> tuple[np.ndarray, np.ndarray]:
        """``(L, b)`` of the mode ``key``: 1 sliding, 0 stuck, or a tuple of the clamps on
        (:mod:`~morbench.diagnosis.lfr.clamps`)."""
        op = self.ops.get(key)
        if op is None:
            L, b = self.ops[1]
            op = self.ops[key] = (self.clamps.apply(L, key), self.clamps.apply(b, key))
        return op

    # --- the right-hand side ----------------------------------------------------------------
    def N(self, X: np.ndarray, s: float, key=None) -> np.ndarray:
        """``N(X)`` of (1) with the sliding direction ``s`` (0: stuck, the velocity row 0);
        ``key``: a tuple of the clamps on (their rows moved, as in :meth:`operator`)."""
        if isinstance(key, tuple):
            return self.clamps.apply(self.N(X, s), key)
        n = self.n
        if self.model.targeted:
            return self.N_sites(X, s)
        pos = X[self.pos] if self.pos is not None else 0.0
        out = np.zeros(self.k)
        xi = X[n:]
        if s != 0.0 or not self.model.sticks:
            out[self.row] = -self.model.force(pos, X[self.vel], xi, s)
        if self.k > n:
            out[n:] = self.model.rates(pos, X[self.vel], xi, s)
        return out

    def N_sites(self, X: np.ndarray, s: float) -> np.ndarray:
        """``N(X)`` with every force at its own site (:attr:`~.model.GreyBox.sites`)."""
        n, out, xi = self.n, np.zeros(self.k), X[self.n:]
        md = self.model
        for e, sl, (p, v, r, into) in zip(md.forces, md.memory, md.sites, strict=True):
            pos = X[p] if p is not None else 0.0
            if e.sticks and s == 0.0:
                w = 0.0
            else:
                w = e.force(pos, X[v], xi[sl], s)
            out[r] -= w
            if into is not None:
                out[into] += w
            if e.memory:
                out[n + sl.start:n + sl.stop] = e.rate(pos, X[v], xi[sl], s)
        return out

    def net_force(self, X: np.ndarray, v: float) -> float:
        """The net force on the mass at rest from everything but the sticking forces."""
        L, b = self.ops[1]
        pos = X[self.pos] if self.pos is not None else 0.0
        return float(L[self.row] @ X + b[self.row] * v
                     - self.model.force(pos, 0.0, X[self.n:], 0.0, skip_sticking=True))

    def from_rest(self, X: np.ndarray, v: float) -> float:
        """Karnopp: the direction the mass slides from rest, or 0 (it sticks); without a
        sticking force, the direction of the net force."""
        F = self.net_force(X, v)
        if not self.model.sticks:
            return -1.0 if F < 0 else 1.0
        return math.copysign(1.0, F) if abs(F) > self.limit else 0.0

    # --- steps ------------------------------------------------------------------------------
    def coefficients(self, h: float, mode: int) -> tuple[np.ndarray, ...]:
        """ETDRK4's matrices for a substep ``h`` (``phi_k`` of ``L h`` and ``L h / 2`` for
        ``N``) and the input's exact share: the core's FOH discretization over ``h`` and
        ``h / 2`` (:func:`~morbench.core.outputerror.simulate.hold_taps`: ``x(h) = Phi x + taps[1]
        v0 + taps[0] v1``, i.e. ``h phi_1 b v0 + h phi_2 b (v1 - v0)``)."""
        key = (round(h, 15), mode)
        c = self.cache.get(key)
        if c is None:
            L, b = self.operator(mode)
            _, p1, p2, p3 = _phis(L, h)
            _, q1, _, _ = _phis(L, 0.5 * h)
            E, taps, _ = hold_taps(L, b[:, None], h, 0.0, "foh")
            Eh, half, _ = hold_taps(L, b[:, None], 0.5 * h, 0.0, "foh")
            c = (E, Eh, 0.5 * h * q1, h * (p1 - 3 * p2 + 4 * p3), h * (2 * p2 - 4 * p3),
                 h * (4 * p3 - p2), taps[1] + taps[0], taps[0], half[1] + half[0], half[0])
            self.cache[key] = c
        return c

    def etd(self, X: np.ndarray, v0: float, dv: float, h: float, s: float,
            key=None) -> np.ndarray:
        """One ETDRK4 step of length ``h``, the input from ``v0`` to ``v0 + dv`` (``key``: the
        mode, default from ``s``)."""
        key = (0 if s == 0 else 1) if key is None else key
        E, Eh, P, W0, W1, W2, b1, b2, bh1, bh2 = self.coefficients(h, key)
        Nx = self.N(X, s, key)
        half = Eh @ X + bh1 * v0 + bh2 * (0.5 * dv)
        a = half + P @ Nx
        Na = self.N(a, s, key)
        bb = half + P @ Na
        Nb = self.N(bb, s, key)
        c = Eh @ a + bh1 * (v0 + 0.5 * dv) + bh2 * (0.5 * dv) + P @ (2.0 * Nb - Nx)
        Nc = self.N(c, s, key)
        return E @ X + b1 * v0 + b2 * dv + W0 @ Nx + W1 @ (Na + Nb) + W2 @ Nc

    def rk4(self, X: np.ndarray, v0: float, rate: float, t: float, s: float,
            key=None) -> np.ndarray:
        """A classical RK4 step of length ``t`` (events: partial steps), input ``v0 + rate t``."""
        key = (0 if s == 0 else 1) if key is None else key
        L, b = self.operator(key)

        def f(Z, tt):
            return L @ Z + b * (v0 + rate * tt) + self.N(Z, s, key)

        k1 = f(X, 0.0)
        k2 = f(X + 0.5 * t * k1, 0.5 * t)
        k3 = f(X + 0.5 * t * k2, 0.5 * t)
        k4 = f(X + t * k3, t)
        return X + t / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)

    # --- substeps ---------------------------------------------------------------------------
    def jacobian(self, X: np.ndarray) -> np.ndarray:
        """``L + dN/dX`` at ``X`` (central differences, the sliding direction frozen)."""
        s = 1.0 if self.vel is None or X[self.vel] >= 0 else -1.0
        J = self.ops[1][0].copy()
        for j in range(self.k):
            d = 1e-6 * max(1.0, abs(X[j]))
            Xp, Xm = X.copy(), X.copy()
            Xp[j] += d
            Xm[j] -= d
            J[:, j] += (self.N(Xp, s) - self.N(Xm, s)) / (2 * d)
        return J

    def substeps(self, states: np.ndarray) -> int:
        """Substeps per sample: ``|lambda| h <= RATE_STEP`` on the loop (module docstring)."""
        Js = [self.jacobian(X) for X in states]
        pattern = np.any([J != 0.0 for J in Js], axis=0)
        loop = np.ones(self.k, dtype=bool) if self.model.switches else _loop(pattern, self)
        fast = 1e-12
        for J in Js + [self.ops[1][0]]:
            sub = J[np.ix_(loop, loop)]
            if sub.size and np.all(np.isfinite(sub)):
                fast = max(fast, float(np.max(np.abs(np.linalg.eigvals(sub)))))
        return int(min(self.cap, max(1, math.ceil(fast * self.dt / RATE_STEP))))

    def run(self, u: np.ndarray, hold: str, X0: np.ndarray) -> np.ndarray:
        knots, va, vb = _knots(self.model, u, hold, self.dt)
        m = self.substeps(X0[None, :])
        if not self.smooth and np.all(np.linalg.eigvals(self.model.lfr().A).real < 0):
            # a stable linear path: its exact response (no forces) is the first guess of the
            # states reached (an integrator's drift would be no guess: the forces bound it);
            # it saves a sweep where sweeps are slow (a hardening spring's guess is too
            # large: where the compiled sweep can run, either sweep starts from x0 and re-runs at
            # the states reached)
            guess = np.zeros((u.size, self.k))
            guess[:, :self.n] = _linear(self.model, u, self.dt, hold, X0[:self.n])
            guess[:, self.n:] = X0[self.n:]
            ok = np.all(np.isfinite(guess), axis=1)
            m = max(m, self.substeps(_extremes(guess[ok], self)))
        for _ in range(8):
            with np.errstate(over="ignore", invalid="ignore"):  # a divergence is NaN, below
                X = self.sweep(knots, va, vb, m, X0, u.size)
            if np.all(np.isfinite(X)):
                m2 = self.substeps(_extremes(X, self))
            else:  # diverged: too few substeps (retried), or a diverging model (at the cap)
                m2 = min(self.cap, 4 * m)
            if m2 <= m:
                break
            m = m2
        return X

    def sweep(self, knots, va, vb, m: int, X0: np.ndarray, N: int) -> np.ndarray:
        """Every knot interval in ``ceil(length * m)`` substeps; the states at the samples."""
        if self.fast or self.fast_events:
            return self.sweep_compiled(knots, va, vb, m, X0, N)
        return self.sweep_python(knots, va, vb, m, X0, N)

    def sweep_compiled(self, knots, va, vb, m: int, X0: np.ndarray, N: int) -> np.ndarray:
        """:meth:`sweep_python` without events, by :func:`~.compiled.sweep_smooth`."""
        ln = np.diff(knots)
        if self.model.timed:  # shifted knots: equal lengths up to the rounding of the times
            ln = np.round(ln, LENGTH_DIGITS)
        ns = np.maximum(1, np.ceil(ln * m - 1e-9)).astype(np.int64)
        hs = ln * self.dt / ns
        keys, which = np.unique(np.round(hs, 15), return_inverse=True)
        first = [int(np.flatnonzero(which == i)[0]) for i in range(keys.size)]
        modes = (0, 1) if self.fast_events else (1,)
        coef = [self.coefficients(float(hs[q]), mode) for q in first for mode in modes]
        C = np.ascontiguousarray([c[:6] for c in coef])
        V = np.ascontiguousarray([c[6:] for c in coef])
        r = np.round(knots[1:])
        sample = np.where(np.abs(knots[1:] - r) < 1e-9, r, -1).astype(np.int64)
        pieces, P, idx = [], [], []
        pi = 0
        for e, sl in zip(self.model.forces, self.model.memory, strict=True):
            pieces.append((e.jit_force, e.jit_rate))
            p = e.param_vector()
            idx += [self.n + sl.start, pi, int(e.sticks)]
            P.append(p)
            pi += p.size
        lay = np.array([self.n, self.row, -1 if self.pos is None else self.pos, self.vel,
                        int(self.model.sticks)], dtype=np.int64)
        args = (right_hand_side(pieces), np.concatenate(P), np.array(idx, dtype=np.int64), lay)
        va, vb = np.asarray(va, dtype=float), np.asarray(vb, dtype=float)
        X0 = np.asarray(X0, dtype=float)
        if not self.fast_events:
            return sweep_smooth(*args, C, V, which.astype(np.int64), ns, va, vb, sample, X0, N)
        s = math.copysign(1.0, X0[self.vel]) if X0[self.vel] != 0.0 else \
            self.from_rest(X0, va[0] if va.size else 0.0)
        Ls = np.ascontiguousarray([self.ops[0][0], self.ops[1][0]])
        bs = np.ascontiguousarray([self.ops[0][1], self.ops[1][1]])
        return sweep_events(*args, Ls, bs, float(self.limit), C, V, which.astype(np.int64), ns,
                            hs, va, vb, sample, X0, N, s)

    def sweep_python(self, knots, va, vb, m: int, X0: np.ndarray, N: int) -> np.ndarray:
        """Every knot interval in ``ceil(length * m)`` substeps; the states at the samples."""
        out = np.full((N, self.k), np.nan)
        X = X0.copy()
        out[0] = X
        s = 1.0
        if self.model.switches:
            s = math.copysign(1.0, X[self.vel]) if X[self.vel] != 0.0 else \
                self.from_rest(X, va[0] if va.size else 0.0)
        if self.clamps is not None:
            X, key = self.clamps.start(X, va[0] if va.size else 0.0)
            out[0] = X
        for q in range(knots.size - 1):
            ln = knots[q + 1] - knots[q]
            if self.model.timed:
                ln = round(ln, LENGTH_DIGITS)
            ns = max(1, math.ceil(ln * m - 1e-9))
            h = ln * self.dt / ns
            dv = (vb[q] - va[q]) / ns
            for j in range(ns):
                v0 = va[q] + dv * j
                if self.clamps is not None:
                    X, key = self.clamps.step(X, v0, dv / h, h, key)
                elif self.model.switches:
                    X, s = self.event_step(X, v0, dv / h, h, s)
                else:
                    X = self.etd(X, v0, dv, h, s)
            if not np.all(np.abs(X) < 1e150):
                return out
            r = round(knots[q + 1])
            if abs(knots[q + 1] - r) < 1e-9:
                out[int(r)] = X
        return out

    def event_step(self, X, v0, rate, h, s):
        """One substep with events (module docstring); returns ``(X, s)``."""
        rem, vs, full = h, v0, True
        for _ in range(MAX_EVENTS):
            if rem <= 1e-15 * h:
                break
            if s == 0.0:
                s = self.from_rest(X, vs)
                if s != 0.0:
                    continue
            step = self.etd(X, vs, rate * rem, rem, s) if full else \
                self.rk4(X, vs, rate, rem, s)
            full = False
            hit, kink = self.find_event(X, step, vs, rate, rem, s)
            if hit is None:
                return step, s
            X = self.rk4(X, vs, rate, hit, s)
            vs += rate * hit
            rem -= hit
            if kink:  # a kink of a force or a rate: the step restarts there, nothing changes
                continue
            if s != 0.0:  # stopped: the velocity is zero, Karnopp decides
                X[self.vel] = 0.0
                s = self.from_rest(X, vs)
            else:  # broke away
                s = math.copysign(1.0, self.net_force(X, vs))
        return X, s

    def kinks(self, X: np.ndarray) -> np.ndarray:
        pos = X[self.pos] if self.pos is not None else 0.0
        return self.model.kinks(pos, X[self.vel], X[self.n:])

    def find_event(self, X, Xn, vs, rate, rem, s) -> tuple[float | None, bool]:
        """The first event inside the step ``X -> Xn`` of length ``rem``: its time (None: no
        event) and whether it is a kink (else a velocity zero while sliding, or ``|F|``
        reaching the band while stuck)."""
        t_motion = self.motion_event(X, Xn, vs, rate, rem, s)
        t_kink = None
        k0 = self.kinks(X)
        if k0.size and np.any(k0 * self.kinks(Xn) < 0.0):
            t_kink = self.bisect(X, vs, rate, s, 0.0, rem,
                                 lambda Z, t: bool(np.any(k0 * self.kinks(Z) < 0.0)))
        if t_kink is not None and (t_motion is None or t_kink < t_motion):
            return t_kink, True
        return t_motion, False

    def motion_event(self, X, Xn, vs, rate, rem, s) -> float | None:
        """A velocity sign change while sliding, ``|F|`` reaching the band while stuck."""
        if s == 0.0:
            def broke(Z, t):
                return abs(self.net_force(Z, vs + rate * t)) > self.limit
            return self.bisect(X, vs, rate, s, 0.0, rem, broke) if broke(Xn, rem) else None

        def crossed(Z, t):
            return Z[self.vel] * s < 0.0
        if crossed(Xn, rem):
            return self.bisect(X, vs, rate, s, 0.0, rem, crossed)
        acc = abs(self.ops[1][0][self.vel] @ X + self.ops[1][1][self.vel] * vs
                  + self.N(X, s)[self.vel])
        if min(X[self.vel] * s, Xn[self.vel] * s) >= acc * rem:
            return None
        hi = next((rem * i / SCAN for i in range(1, SCAN)
                   if crossed(self.rk4(X, vs, rate, rem * i / SCAN, s), 0.0)), None)
        return None if hi is None else self.bisect(X, vs, rate, s, hi - rem / SCAN, hi,
                                                   crossed)

    def bisect(self, X, vs, rate, s, lo, hi, crossed, key=None) -> float:
        """The first time in ``(lo, hi]`` at which ``crossed(state, t)`` holds, to 1e-13 of the
        step (RK4 partial steps from ``X``; ``key`` the mode, default from ``s``)."""
        span = hi
        while hi - lo > 1e-13 * span:
            mid = 0.5 * (lo + hi)
            if crossed(self.rk4(X, vs, rate, mid, s, key), mid):
                hi = mid
            else:
                lo = mid
        return hi


def _loop(pattern: np.ndarray, eng: _Engine) -> np.ndarray:
    """The states on the forces' loop: reached from the rows ``N`` writes and reaching the
    states it reads, through the Jacobian's pattern (``pattern[i, j]``: j drives i)."""
    k, n = eng.k, eng.n
    write = np.zeros(k, dtype=bool)
    write[n:] = True
    read = np.zeros(k, dtype=bool)
    read[n:] = True
    for pos, vel, row, into in eng.model.sites:
        write[row] = True
        read[vel] = True
        if into is not None:
            write[into] = True
        if pos is not None:
            read[pos] = True
    for _ in range(k):
        write = write | pattern[:, write].any(axis=1)
        read = read | pattern[read, :].any(axis=0)
    return write & read


def _extremes(X: np.ndarray, eng: _Engine, count: int = 8) -> np.ndarray:
    """The sampled states where the forces' inputs are largest (where the loop is stiffest)."""
    cols = sorted({c for site in eng.model.sites for c in site[:2] if c is not None}
                  | set(range(eng.n, eng.k)))
    idx = set()
    for c in cols:
        idx |= set(np.argsort(-np.abs(X[:, c]))[:count].tolist())
    return X[sorted(idx)]
