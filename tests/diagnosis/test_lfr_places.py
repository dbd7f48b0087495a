"""The grey-box places added beside the springs and friction, against solve_ivp.

Input side: a dead time, a structural mode in series, a dead band, a piecewise-linear
Hammerstein map, a play (backlash); internal: square-root outflow of a tank and of a two-tank
cascade (a force on a chosen state, a flow from one store into the next); output: a Wiener
polynomial.  Alone and in pairs at different places, on linear parts of order 1-4 and a free
mass, under ZOH and FOH at 50, 8 and 5 samples per period (omega = 2 rad/s, or the tanks'
linearized pole).

The reference is written here from the physics, not from morbench's knots or matrices: the
held input ``u(t)`` (zero before the record, as the core's delayed discretization), delayed
(``u(t - tau)``), through the static maps in closed form, then the play operator (on each
piece where its drive is monotone, ``v(t) = clip(v_start, w(t) - b, w(t) + b)``), drives the
plant's equations of motion (phase-variable chains, a series mode ``q'' + 2 zeta omega q' +
omega^2 q = omega^2 v`` with its zeros read from ``q, q', q''``, a sensor lag, the tanks'
Torricelli outflows), integrated by ``solve_ivp`` (DOP853, rtol 1e-10, atol 1e-13) piece by
piece: the sample times, the delayed sample times, the times where a map's argument crosses a
breakpoint and where the play takes up contact are located by ``brentq`` on the physics'
functions of time, and the integration restarts there.  Tolerance: 1e-6 of the output's peak.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import pytest
from scipy import signal
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from morbench.core.errors import MorbenchError
from morbench.diagnosis.lfr import (
    ActuatorLag,
    Backlash,
    CubicSpring,
    Deadzone,
    Delay,
    GreyBox,
    Hammerstein,
    LevelCap,
    LinearPart,
    Saturation,
    SensorLag,
    SeriesMode,
    SqrtOutflow,
    Wiener,
    WienerMap,
    simulate,
    simulate_states,
)

TOL = 1e-6  # of the output's peak
OMEGA = 2.0
OPTS = dict(method="DOP853", rtol=1e-10, atol=1e-13)


# --- the physics of the input path -------------------------------------------------------------
def dead(u, d):
    return np.sign(u) * np.maximum(np.abs(u) - d, 0.0)


def five_knots(u, lo, hi, t1, t2, t3):
    """The monotone piecewise-linear map through five knots equally spaced over [lo, hi],
    slopes e^t1, e^t2, e^t3, e^-(t1+t2+t3), the centre knot fixed, the end slopes continued."""
    x = lo + (hi - lo) * np.arange(5) / 4.0
    g = np.exp([t1, t2, t3, -(t1 + t2 + t3)])
    v = np.empty(5)
    v[2] = x[2]
    for i in (3, 4):
        v[i] = v[i - 1] + g[i - 1] * (x[i] - x[i - 1])
    for i in (1, 0):
        v[i] = v[i + 1] - g[i] * (x[i + 1] - x[i])
    u = np.asarray(u, dtype=float)
    return np.where(u < x[0], v[0] + g[0] * (u - x[0]),
                    np.where(u > x[4], v[4] + g[3] * (u - x[4]), np.interp(u, x, v)))


@dataclass
class Ref:
    """A plant ``X' = rhs(X, F)`` driven by ``F(t)`` = the held input delayed by ``tau``,
    through ``maps`` (each ``(f, breakpoints)``), then a play of half-width ``play``;
    ``y = out(X)``."""

    n: int
    rhs: Callable[[np.ndarray, float], np.ndarray]
    out: Callable[[np.ndarray], float]
    tau: float = 0.0
    maps: list = field(default_factory=list)
    play: float | None = None
    x0: tuple[float, ...] | None = None


def _u_of(u, dt, hold, k):
    """The held input on the sample interval k (zero before the record) as a function of t."""
    def uk(j):
        return u[j] if 0 <= j < u.size else (u[-1] if j >= u.size else 0.0)
    if hold == "zoh":
        return lambda t: uk(k)
    return lambda t: uk(k) + (uk(k + 1) - uk(k)) * (t / dt - k)


def _roots(g, a, b, n=64):
    """The sign changes of g on (a, b), by a scan and brentq."""
    ts = np.linspace(a, b, n + 1)
    gs = np.array([g(t) for t in ts])
    out = []
    for i in range(n):
        if gs[i] * gs[i + 1] < 0:
            out.append(brentq(g, ts[i], ts[i + 1], xtol=1e-15 * max(1.0, abs(b))))
    return out


def reference(ref: Ref, u: np.ndarray, dt: float, hold: str) -> np.ndarray:
    """The sampled output by solve_ivp, piece by piece (module docstring)."""
    N = u.size
    t0 = -(math.ceil(ref.tau / dt) + 1) * dt  # the play's state from rest before the record
    edges = np.r_[np.arange(t0, (N - 1) * dt + 0.5 * dt, dt),
                  np.arange(t0, (N - 1) * dt, dt) + ref.tau]
    end = (N - 1) * dt
    edges = np.unique(np.r_[np.round(edges[edges < end - 1e-9 * dt], 13), end])
    X = np.zeros(ref.n) if ref.x0 is None else np.array(ref.x0, dtype=float)
    y = np.full(N, np.nan)
    y[0] = ref.out(X)
    vplay = 0.0
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        k = math.floor(((a + b) / 2 - ref.tau) / dt)  # the delayed sample interval
        uf = _u_of(u, dt, hold, k)

        def w(t, uf=uf, m=None):
            s = uf(t - ref.tau)
            for f, _ in ref.maps[:m]:
                s = f(s)
            return float(s)
        cuts = [a, b]
        for i, (_, bps) in enumerate(ref.maps):
            for bp in bps:
                cuts += _roots(lambda t, i=i, bp=bp: w(t, m=i) - bp, a, b)
        cuts = sorted(set(cuts))
        for a2, b2 in zip(cuts[:-1], cuts[1:], strict=True):
            pieces = [(a2, b2)]
            vs = None
            if ref.play is not None:
                pb = ref.play
                vs = min(max(vplay, w(a2) - pb), w(a2) + pb)
                tc = _roots(lambda t, pb=pb, vs=vs: (w(t) - pb - vs) * (w(t) + pb - vs), a2, b2)
                if tc:
                    pieces = [(a2, tc[0]), (tc[0], b2)]
                vplay = min(max(vs, w(b2) - pb), w(b2) + pb)

            def F(t, vs=vs):
                return w(t) if vs is None else min(max(vs, w(t) - ref.play), w(t) + ref.play)
            for p, q in pieces:
                if q <= 0.0 or q - p < 1e-15:
                    continue
                X = solve_ivp(lambda t, z: ref.rhs(z, F(t)), (max(p, 0.0), q), X,
                              **OPTS).y[:, -1]
        j = round(b / dt)
        if abs(b - j * dt) < 1e-9 * dt and j >= 1:
            y[j] = ref.out(X)
    return y


# --- the plants ----------------------------------------------------------------------------------
def chain(den, b0, force=None):
    """``y^(n) + ... + a0 y = b0 F - force(y, y')``: states y, y', ..., y^(n-1)."""
    a = np.asarray(den[::-1][:-1], dtype=float) / den[0]

    def rhs(y, F):
        w = 0.0 if force is None else force(y[0], y[1] if y.size > 1 else y[0])
        return np.r_[y[1:], -a @ y + b0 * F - w]
    return rhs


def series_mode(om, ze, omz=None, zez=0.0):
    """``q'' + 2 ze om q' + om^2 q = om^2 v``; its output ``q`` or, with zeros,
    ``(q'' + 2 zez omz q' + omz^2 q) / omz^2``: returns (rates, output) of (q, q') and v."""
    def rates(q, v):
        return np.array([q[1], om * om * (v - q[0]) - 2 * ze * om * q[1]])

    def out(q, v):
        if omz is None:
            return q[0]
        return (rates(q, v)[1] + 2 * zez * omz * q[1] + omz * omz * q[0]) / (omz * omz)
    return rates, out


MASS = (1.0, 0.8, 4.0)  # y'' + 0.8 y' + 4 y = 4 F


def case_plain(den, b0, force=None, **kw):
    n = len(den) - 1
    return Ref(n, chain(den, b0, force), lambda X: X[0], **kw)


def case_mode(den, b0, mode, force=None, sensor=None, **kw):
    """A series mode (states q, q') before the chain; an optional sensor lag after it."""
    rates, mout = series_mode(*mode)
    n = len(den) - 1
    pl = chain(den, b0, force)

    def rhs(X, v):
        F = mout(X[:2], v)
        d = np.r_[rates(X[:2], v), pl(X[2:2 + n], F)]
        if sensor is not None:
            d = np.r_[d, sensor * (X[2] - X[-1])]
        return d
    extra = 1 if sensor is not None else 0
    return Ref(2 + n + extra, rhs, (lambda X: X[-1]) if sensor else (lambda X: X[2]), **kw)


def case_sensor(den, b0, pole, force=None, **kw):
    n = len(den) - 1
    pl = chain(den, b0, force)
    return Ref(n + 1, lambda X, v: np.r_[pl(X[:n], v), pole * (X[0] - X[n])],
               lambda X: X[n], **kw)


def case_beside(den, b0, mode, **kw):
    """The chain beside a flexible mode (r1 s + r0) / (s^2 + 2 zeta omega s + omega^2)."""
    om, ze, r0, r1 = mode
    n = len(den) - 1
    pl = chain(den, b0)

    def rhs(X, v):
        q = X[n:]
        return np.r_[pl(X[:n], v), q[1], v - 2 * ze * om * q[1] - om * om * q[0]]
    return Ref(n + 2, rhs, lambda X: X[0] + r0 * X[n] + r1 * X[n + 1], **kw)


TANK = dict(b=1.0, k1=2.0, k2=1.5)  # at u = 1: h1 = 0.25, h2 = 0.444, poles 2 and 1.125


def case_cascade():
    b, k1, k2 = TANK["b"], TANK["k1"], TANK["k2"]

    def rhs(h, v):
        q1, q2 = k1 * math.sqrt(max(h[0], 0.0)), k2 * math.sqrt(max(h[1], 0.0))
        return np.array([b * v - q1, q1 - q2])
    return Ref(2, rhs, lambda h: h[1], x0=((b / k1) ** 2, (b / k2) ** 2))


def case_tank():
    b, k = 2.0, 2.0  # h' = 2 u - 0.5 h - 2 sqrt(h)

    def rhs(h, v):
        return np.array([b * v - 0.5 * h[0] - k * math.sqrt(max(h[0], 0.0))])
    return Ref(1, rhs, lambda h: h[0], x0=(0.6,))


TAU = 0.13  # s: 2.07, 0.33 and 0.21 samples at 50, 8 and 5 samples per period
HAM = dict(u_lo=-1.2, u_hi=0.9, t1=0.6, t2=-0.5, t3=-0.4)  # saturating, asymmetric
WIE = dict(y_lo=-0.8, y_hi=1.0, t1=-0.4, t2=0.3, t3=0.5, shift=0.1)
SMODE = (7.0, 0.1)
ZMODE = (6.0, 0.05, 4.0, 0.1)
FREE = (1.0, 0.0, 0.0)


def cases() -> dict[str, tuple[Callable[[], GreyBox], Callable[[], Ref], bool]]:
    """name -> (model, reference, positive input)."""
    mass = LinearPart.mass(0.8, 4.0, 4.0)
    o1 = LinearPart.from_tf([2.0], [1.0, 2.0])
    ham = (lambda s: five_knots(s, *HAM.values()),
           tuple(HAM["u_lo"] + (HAM["u_hi"] - HAM["u_lo"]) * np.arange(1, 4) / 4.0))
    c = {
        # alone
        "o1_delay": (lambda: GreyBox(o1, [Delay(tau=TAU)]),
                     lambda: case_plain((1.0, 2.0), 2.0, tau=TAU), False),
        "o2_series_mode": (lambda: GreyBox(mass, [SeriesMode(omega=7.0, zeta=0.1)]),
                           lambda: case_mode(MASS, 4.0, SMODE), False),
        "o3_series_mode_zeros": (
            lambda: GreyBox(o1, [SeriesMode(omega=6.0, zeta=0.05, omega_z=4.0, zeta_z=0.1)]),
            lambda: case_mode((1.0, 2.0), 2.0, ZMODE), False),
        "o2_deadzone": (lambda: GreyBox(mass, [Deadzone(width=0.3)]),
                        lambda: case_plain(MASS, 4.0, maps=[(lambda s: dead(s, 0.3),
                                                             (-0.3, 0.3))]), False),
        "o2_hammerstein": (lambda: GreyBox(mass, [Hammerstein(**HAM)]),
                           lambda: case_plain(MASS, 4.0, maps=[ham]), False),
        "o2_wiener_pwl": (lambda: GreyBox(mass, [Wiener(**WIE)]),
                          lambda: _wiener_pwl(case_plain(MASS, 4.0)), False),
        "hammerstein_cubic_wiener": (
            lambda: GreyBox(mass, [Hammerstein(**HAM), CubicSpring(k3=2.0), Wiener(**WIE)]),
            lambda: _wiener_pwl(case_plain(MASS, 4.0, lambda y, v: 2.0 * y ** 3, maps=[ham])),
            False),
        "o2_backlash": (lambda: GreyBox(mass, [Backlash(width=0.3)]),
                        lambda: case_plain(MASS, 4.0, play=0.3), False),
        "o1_wiener": (lambda: GreyBox(o1, [WienerMap(c2=0.3, c3=-0.2)]),
                      lambda: _wiener(case_plain((1.0, 2.0), 2.0), 0.3, -0.2), False),
        "o1_tank_sqrt": (lambda: GreyBox(LinearPart.from_tf([2.0], [1.0, 0.5]),
                                         [SqrtOutflow(k=2.0)]), case_tank, True),
        "o2_cascade_sqrt": (
            lambda: GreyBox(LinearPart.stores(TANK["b"], [0.0, 0.0]),
                            [SqrtOutflow(k=TANK["k1"], state=0, into=1),
                             SqrtOutflow(k=TANK["k2"], state=1)]), case_cascade, True),
        "o4_delay_beside_mode": (
            lambda: GreyBox(mass.parallel(LinearPart.from_tf([0.2, 3.0], [1.0, 0.7, 49.0],
                                                             mass=False)), [Delay(tau=TAU)]),
            lambda: case_beside(MASS, 4.0, (7.0, 0.05, 3.0, 0.2), tau=TAU), False),
        "free_hammerstein": (lambda: GreyBox(LinearPart.from_tf([1.0], FREE),
                                             [Hammerstein(**HAM)]),
                             lambda: case_plain(FREE, 1.0, maps=[ham]), False),
    }
    return {**c, **pair_cases(mass, ham)}


def pair_cases(mass: LinearPart, ham) -> dict:
    """Effects in pairs (and a triple) at different places."""
    return {
        "delay_cubic": (lambda: GreyBox(mass, [Delay(tau=TAU), CubicSpring(k3=2.0)]),
                        lambda: case_plain(MASS, 4.0, lambda y, v: 2.0 * y ** 3, tau=TAU),
                        False),
        "series_mode_saturation": (
            lambda: GreyBox(mass, [Saturation(level=0.6), SeriesMode(omega=7.0, zeta=0.1)]),
            lambda: case_mode(MASS, 4.0, SMODE, maps=[(lambda s: np.clip(s, -0.6, 0.6),
                                                       (-0.6, 0.6))]), False),
        "series_mode_cubic": (
            lambda: GreyBox(mass, [SeriesMode(omega=7.0, zeta=0.1), CubicSpring(k3=2.0)]),
            lambda: case_mode(MASS, 4.0, SMODE, lambda y, v: 2.0 * y ** 3), False),
        "backlash_sensor_lag": (lambda: GreyBox(mass, [Backlash(width=0.3), SensorLag(pole=4.0)]),
                                lambda: case_sensor(MASS, 4.0, 4.0, play=0.3), False),
        "deadzone_cubic_free": (
            lambda: GreyBox(LinearPart.from_tf([1.0], FREE), [Deadzone(width=0.2),
                                                              CubicSpring(k3=4.0)]),
            lambda: case_plain(FREE, 1.0, lambda y, v: 4.0 * y ** 3,
                               maps=[(lambda s: dead(s, 0.2), (-0.2, 0.2))]), False),
        "delay_backlash_wiener": (
            lambda: GreyBox(mass, [Delay(tau=TAU), Backlash(width=0.2),
                                   WienerMap(c2=0.3, c3=-0.2)]),
            lambda: _wiener(case_plain(MASS, 4.0, tau=TAU, play=0.2), 0.3, -0.2), False),
        "backlash_cubic": (lambda: GreyBox(mass, [Backlash(width=0.3), CubicSpring(k3=2.0)]),
                           lambda: case_plain(MASS, 4.0, lambda y, v: 2.0 * y ** 3, play=0.3),
                           False),
        "delay_cascade_sqrt": (
            lambda: GreyBox(LinearPart.stores(TANK["b"], [0.0, 0.0]),
                            [Delay(tau=TAU), SqrtOutflow(k=TANK["k1"], state=0, into=1),
                             SqrtOutflow(k=TANK["k2"], state=1)]),
            lambda: _delayed(case_cascade(), TAU), True),
        "o3_lag_chain_delay_cubic": (
            lambda: GreyBox(LinearPart.from_tf([20.0], [1.0, 5.8, 8.0, 20.0]),
                            [Delay(tau=TAU), CubicSpring(k3=2.0)]),
            lambda: case_plain((1.0, 5.8, 8.0, 20.0), 20.0, lambda y, v: 2.0 * y ** 3,
                               tau=TAU), False),
    }


def _delayed(ref: Ref, tau: float) -> Ref:
    ref.tau = tau
    return ref


def _wiener_pwl(ref: Ref) -> Ref:
    out = ref.out
    w = dict(WIE)
    shift = w.pop("shift")
    ref.out = lambda X: float(five_knots(out(X), *w.values())) + shift
    return ref


def _wiener(ref: Ref, c2, c3) -> Ref:
    out = ref.out
    ref.out = lambda X: out(X) + c2 * out(X) ** 2 + c3 * out(X) ** 3
    return ref


CASES = cases()
SLOW: set[str] = set()  # every case runs in about a second (the first spring compiles ~10 s)


def record(spp: int, positive: bool, seed: int = 3):
    """dt for ``spp`` samples per period of omega = 2 rad/s; a low-passed random input of unit
    deviation (positive: ``exp(0.3 n)``, a pump's flow)."""
    dt = 2 * math.pi / (OMEGA * spp)
    n = int({50: 1.2, 8: 3, 5: 4}[spp] * spp)
    rng = np.random.default_rng(seed)
    a = math.exp(-OMEGA * dt)
    u = signal.lfilter([1 - a], [1, -a], rng.standard_normal(n))
    u = u / np.std(u)
    return (np.exp(0.3 * u) if positive else u), dt


def error(name: str, hold: str, spp: int) -> tuple[float, np.ndarray]:
    model_f, ref_f, positive = CASES[name]
    u, dt = record(spp, positive)
    ref = ref_f()
    x0 = None if ref.x0 is None else list(ref.x0)
    got = simulate(model_f(), u, dt, hold, x0=x0)
    want = reference(ref, u, dt, hold)
    return float(np.max(np.abs(got - want)) / np.max(np.abs(want))), want


def _params(names):
    return [pytest.param(n, marks=pytest.mark.slow) if n in SLOW else n for n in names]


@pytest.mark.parametrize("spp", [50, 8, 5])
@pytest.mark.parametrize("hold", ["zoh", "foh"])
@pytest.mark.parametrize("name", _params(sorted(CASES)))
def test_places_within_1e6_of_solve_ivp(name, hold, spp):
    err, want = error(name, hold, spp)
    assert err < TOL, (name, hold, spp, err)
    assert np.ptp(want) > 0.01  # the record moves


CAPS = dict(level1=0.3, share=0.5, level2=0.5)  # steady levels at u = 1: 0.25 and 0.444


def reference_caps(u, dt, hold, level1, share, level2):
    """The two-tank cascade with overflow by solve_ivp, with terminal events where a level
    reaches its cap (``h_i - level_i`` rising) and, while capped, where the net inflow turns
    negative (checked at every restart too: a held input jumps); at a cap the level is held
    and the net inflow spills (a share into tank 2)."""
    b, k1, k2 = TANK["b"], TANK["k1"], TANK["k2"]
    h = np.array([(b / k1) ** 2, (b / k2) ** 2])
    on = [False, False]

    def flows(z, v, on):
        q1, q2 = k1 * math.sqrt(max(z[0], 0.0)), k2 * math.sqrt(max(z[1], 0.0))
        n1 = b * v - q1
        spill = n1 if on[0] else 0.0
        n2 = q1 - q2 + share * spill
        return n1, n2

    def rhs(z, v, on):
        n1, n2 = flows(z, v, on)
        return np.array([0.0 if on[0] else n1, 0.0 if on[1] else n2])
    y = np.zeros(u.size)
    y[0] = h[1]
    up = np.r_[u, u[-1]]
    levels = (level1, level2)
    for k in range(u.size - 1):
        def v_at(t, k=k):
            return up[k] if hold == "zoh" else up[k] + (up[k + 1] - up[k]) * t / dt
        t = 0.0
        for _ in range(20):
            for i in (0, 1):  # a held input that jumps down releases a cap at once
                if on[i] and flows(h, v_at(t), on)[i] < 0.0:
                    on[i] = False
            evs = []
            for i in (0, 1):
                if on[i]:
                    def g(tt, z, i=i):
                        return flows(z, v_at(tt), on)[i]  # the net inflow, the cap free
                    g.direction = -1
                else:
                    def g(tt, z, i=i):
                        return z[i] - levels[i]
                    g.direction = 1
                g.terminal = True
                evs.append(g)
            sol = solve_ivp(lambda tt, z: rhs(z, v_at(tt), on), (t, dt), h, events=evs, **OPTS)
            h = sol.y[:, -1].copy()
            hits = [(sol.t_events[i][0], i) for i in (0, 1) if sol.t_events[i].size
                    and sol.t_events[i][0] > t]
            if sol.status != 1 or not hits:
                break
            t, i = min(hits)
            h = sol.y_events[i][0].copy()
            if on[i]:
                on[i] = False
            else:
                h[i] = levels[i]
                on[i] = flows(h, v_at(t), on)[i] > 0.0
        y[k + 1] = h[1]
    return y


@pytest.mark.parametrize("spp", [50, 8, 5])
@pytest.mark.parametrize("hold", ["zoh", "foh"])
def test_cascade_with_level_caps_within_1e6_of_solve_ivp(hold, spp):
    """Square-root outflow on a two-tank cascade with both tanks overflowing (the upper one
    spilling half into the lower one): both caps are reached and left in the record."""
    u, dt = record(spp, True, seed=5)
    u = 1.6 * u  # fill the tanks up to their caps
    b, k1, k2 = TANK["b"], TANK["k1"], TANK["k2"]
    model = GreyBox(LinearPart.stores(b, [0.0, 0.0]),
                    [SqrtOutflow(k=k1, state=0, into=1), SqrtOutflow(k=k2, state=1),
                     LevelCap(level=CAPS["level1"], share=CAPS["share"], state=0, into=1),
                     LevelCap(level=CAPS["level2"], state=1)])
    X, got = simulate_states(model, u, dt, hold, x0=[(b / k1) ** 2, (b / k2) ** 2])
    want = reference_caps(u, dt, hold, **CAPS)
    assert np.max(np.abs(got - want)) < TOL * np.max(np.abs(want))
    assert np.mean(X[:, 0] >= CAPS["level1"] - 1e-12) > 0.1  # the upper tank overflows
    assert np.mean(X[:, 1] >= CAPS["level2"] - 1e-12) > 0.05  # and so does the lower one
    assert np.mean(X[:, 1] < CAPS["level2"] - 1e-3) > 0.05  # and it drains again


def test_the_effects_matter():
    """Each new effect changes the output well above the tolerance (the cases test something)."""
    mass = LinearPart.mass(0.8, 4.0, 4.0)
    u, dt = record(8, False)
    lin = simulate(GreyBox(mass), u, dt, "foh")
    peak = np.max(np.abs(lin))
    for e in (Delay(tau=TAU), SeriesMode(omega=7.0, zeta=0.1), Deadzone(width=0.3),
              Hammerstein(**HAM), Backlash(width=0.3), WienerMap(c2=0.3, c3=-0.2),
              Wiener(**WIE)):
        y = simulate(GreyBox(mass, [e]), u, dt, "foh")
        assert np.max(np.abs(y - lin)) > 0.01 * peak, e


@pytest.mark.parametrize("hold", ["zoh", "foh"])
def test_neutral_values_are_the_linear_part(hold):
    """Every new effect at its neutral value leaves the linear part's exact response."""
    mass = LinearPart.mass(0.8, 4.0, 4.0)
    u, dt = record(8, False)
    lin = simulate(GreyBox(mass), u, dt, hold)
    kinds = (Delay, SeriesMode, Deadzone, Hammerstein, Backlash, WienerMap, Wiener)
    y = simulate(GreyBox(mass, [k.at_neutral() for k in kinds]), u, dt, hold)
    assert np.max(np.abs(y - lin)) < 1e-12 * np.max(np.abs(lin))
    y = simulate(GreyBox(mass, [k.at_neutral() for k in kinds] + [CubicSpring(k3=0.0)]), u,
                 dt, hold)
    assert np.max(np.abs(y - lin)) < 1e-11 * np.max(np.abs(lin))


@pytest.mark.parametrize("samples", [2.5, 2.0, 0.3])
@pytest.mark.parametrize("hold", ["zoh", "foh"])
def test_delay_equals_the_cores_delayed_discretization(hold, samples):
    """A delay of 2.5, 2 and 0.3 samples on a linear part: the core's exact delayed
    discretization (``linear_response(tau=...)``) to rounding (measured 2e-16 to 7e-16)."""
    from morbench.core.outputerror.simulate import linear_response

    mass = LinearPart.mass(0.8, 4.0, 4.0)
    u, dt = record(8, False)
    got = simulate(GreyBox(mass, [Delay(tau=samples * dt)]), u, dt, hold)
    X = linear_response(mass.A, mass.B[:, None], u, dt, tau=samples * dt, hold=hold)[0]
    assert np.max(np.abs(got - X @ mass.C)) < 1e-12 * np.max(np.abs(got))


def test_refusals_name_the_problem():
    mass = LinearPart.mass(0.8, 4.0, 4.0)
    with pytest.raises(MorbenchError, match="not a state"):
        GreyBox(mass, [SqrtOutflow(k=1.0, state=2)])
    with pytest.raises(MorbenchError, match="internal force only"):
        Delay(tau=0.1, state=0)
    with pytest.raises(MorbenchError, match="needs 'state'"):
        SqrtOutflow(k=1.0, into=1)
    with pytest.raises(MorbenchError, match="smooth"):
        GreyBox(mass, [CubicSpring(k3=1.0, state=0)])
    with pytest.raises(MorbenchError, match="outside"):
        Backlash(width=-0.1)
    with pytest.raises(MorbenchError, match="one finite pole"):
        LinearPart.stores(1.0, [])
    assert SqrtOutflow(k=1.0, state=0, into=1).to_spec() == {
        "kind": "sqrt_outflow", "params": {"k": 1.0}, "state": 0, "into": 1}


@pytest.mark.parametrize("hold", ["zoh", "foh"])
def test_cascade_equals_the_tank_kernel(hold):
    """Without caps the engine's square-root cascade and the tank kernel
    (``morbench.diagnosis.tanksim.cascade_states``, RK4 on the same equations) agree to the
    kernel's own error (RK4 at its substeps: 1e-7 of the level); with caps the kernel's
    projection after each substep is off by about 1e-4 of the peak (the engine's events: 1e-8,
    the test above)."""
    from morbench.diagnosis.tanksim import cascade_states

    u, dt = record(8, True, seed=5)
    u = 1.6 * u
    b, k1, k2 = TANK["b"], TANK["k1"], TANK["k2"]
    x0 = [(b / k1) ** 2, (b / k2) ** 2]
    model = GreyBox(LinearPart.stores(b, [0.0, 0.0]),
                    [SqrtOutflow(k=k1, state=0, into=1), SqrtOutflow(k=k2, state=1)])
    got = simulate(model, u, dt, hold, x0=x0)
    kernel = cascade_states(u, dt, [k1, k2], b, x0, hold=hold)[:, 1]
    assert np.max(np.abs(got - kernel)) < 1e-7 * np.max(np.abs(got))


def test_the_new_core_modules_name_no_effect_kind():
    """The knot intervals and the clamps call the effects' hooks only."""
    from pathlib import Path

    import morbench.diagnosis.lfr as lfr
    from morbench.diagnosis.lfr.effect import Effect

    root = Path(lfr.__file__).parent
    kinds = {c.kind for c in Effect.__subclasses__()}
    assert {"delay", "backlash", "level_cap", "sqrt_outflow", "wiener"} <= kinds
    for f in ("knots.py", "clamps.py", "model.py", "simulate.py", "linear.py"):
        text = (root / f).read_text()
        assert not [k for k in kinds if f'"{k}"' in text or f"'{k}'" in text], f


def test_the_maps_equal_the_old_diagnosis_maps():
    """``hammerstein`` and ``wiener`` are the old diagnosis's five-knot maps
    (``morbench.diagnosis.effects.maps``), to rounding; the preimage inverts the map."""
    from morbench.diagnosis.effects.maps import Hammerstein as OldH
    from morbench.diagnosis.effects.maps import Wiener as OldW

    z = np.linspace(-3.0, 3.0, 601)
    assert np.max(np.abs(Hammerstein(**HAM).map(z) - OldH(**HAM).input_map(z))) < 1e-14
    assert np.max(np.abs(Wiener(**WIE).map(z) - OldW(**WIE).output_map(z))) < 1e-14
    h = Hammerstein(**HAM)
    for q in (-2.5, -1.0, 0.1, 0.7, 2.0):
        assert abs(h.preimage(float(h.map(np.array([q]))[0])) - q) < 1e-14
    with pytest.raises(MorbenchError, match="u_hi > u_lo"):
        Hammerstein(u_lo=1.0, u_hi=0.0)


def test_sites_and_lfr_of_forces_on_chosen_states():
    """A force on a chosen state is listed at its own site, shifted past an input block's
    states; the LFR's E and G describe the mass's forces only."""
    model = GreyBox(LinearPart.stores(1.0, [0.0, 0.5]),
                    [ActuatorLag(pole=5.0), SqrtOutflow(k=1.0, state=0, into=1),
                     LevelCap(level=2.0, state=1)])
    assert model.sites == [(None, 1, 1, 2), (None, 2, 2, None)]
    m = model.lfr()
    assert not np.any(m.E) and not np.any(m.G)
    mass = GreyBox(LinearPart.mass(0.8, 4.0, 4.0), [CubicSpring(k3=1.0)]).lfr()
    assert list(mass.E) == [0.0, -1.0] and mass.G.tolist() == [[1.0, 0.0], [0.0, 1.0]]
