"""The grey-box simulator against solve_ivp: every effect at its place, alone and in pairs.

The reference is written here from the physics, not from morbench's matrices: the equations of
motion of each structure (a phase-variable chain ``y^(n) + ... + a0 y = b0 F - w``, a mass
beside a flexible mode, an actuator lag ``F' = p (v - F)``, a sensor lag ``ys' = q (y - ys)``,
Bouc-Wen ``z' = alpha y' - beta (gamma |y'| |z|^(nu-1) z + delta y' |z|^nu)``) integrated by
``solve_ivp`` (DOP853, rtol 1e-10) sample interval by sample interval, the input held (ZOH) or
linear (FOH) inside the right-hand side, with terminal events for Coulomb friction: a velocity
zero while sliding (then Karnopp: slide on where the net force exceeds fc, else stick) and,
while stuck, the net force reaching fc.  Tolerance: 1e-6 of the output's peak, at 50, 8 and 5
samples per period of the dominant mode (omega = 2 rad/s unless said).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pytest
from scipy import signal
from scipy.integrate import solve_ivp

from morbench.core.errors import MorbenchError
from morbench.diagnosis.lfr import (
    ActuatorLag,
    BoucWen,
    CoulombFriction,
    CubicSpring,
    GreyBox,
    InputBias,
    LinearPart,
    OutputOffset,
    QuadraticSpring,
    Saturation,
    SensorLag,
    simulate,
)

TOL = 1e-6  # of the output's peak
OMEGA = 2.0
STEP = 2 * math.pi / OMEGA / 100  # the reference's largest step while sliding (sees dips)


@dataclass
class Physics:
    """The reference's structure: a plant (``den`` phase-variable chain with gain ``b0``, or
    with ``mode = (w, zeta, r0, r1)`` a mass beside a flexible mode) and the effects' values."""

    den: tuple[float, ...]
    b0: float
    mode: tuple[float, float, float, float] | None = None
    p: dict[str, float] = field(default_factory=dict)

    # states: [F (lag)] + plant + [q, q' (mode)] + [z (Bouc-Wen)] + [ys (sensor)]
    def layout(self):
        i = 0
        idx = {}
        if "lag" in self.p:
            idx["F"], i = i, i + 1
        n = len(self.den) - 1
        idx["plant"], i = slice(i, i + n), i + n
        if self.mode:
            idx["q"], i = i, i + 2
        if "alpha" in self.p:
            idx["z"], i = i, i + 1
        if "sensor" in self.p:
            idx["ys"], i = i, i + 1
        return idx, i

    def v_of(self, u):
        v = u + self.p.get("bias", 0.0)
        lv = self.p.get("level", math.inf)
        return min(max(v, -lv), lv)

    def parts(self, X):
        idx, _ = self.layout()
        y = X[idx["plant"]]
        n = len(self.den) - 1
        pos = y[0] if n >= 2 else 0.0
        vel = y[1] if n >= 2 else y[0]
        return idx, y, pos, vel

    def smooth_force(self, X, pos):
        idx, _ = self.layout()
        p = self.p
        w = p.get("k2", 0.0) * pos**2 + p.get("k3", 0.0) * pos**3
        if "alpha" in p:
            w += X[idx["z"]]
        return w

    def plant_force(self, X, v):
        idx, _ = self.layout()
        return X[idx["F"]] if "lag" in self.p else v

    def rhs(self, X, v, s):
        """dX/dt with the friction direction s (0: stuck)."""
        idx, y, pos, vel = self.parts(X)
        p = self.p
        n = len(self.den) - 1
        a = np.asarray(self.den[::-1][:-1]) / self.den[0]
        F = self.plant_force(X, v)
        d = np.zeros_like(X)
        if "lag" in p:
            d[idx["F"]] = p["lag"] * (v - F)
        w = self.smooth_force(X, pos) + p.get("fc", 0.0) * s
        dy = np.r_[y[1:], -a @ y + self.b0 * F - w]
        if s == 0.0:  # stuck: the velocity (and so the position) held
            dy[1 if n >= 2 else 0] = 0.0
        d[idx["plant"]] = dy
        out = y[0]
        if self.mode:
            om, ze, r0, r1 = self.mode
            q, qd = X[idx["q"]], X[idx["q"] + 1]
            d[idx["q"]], d[idx["q"] + 1] = qd, F - 2 * ze * om * qd - om * om * q
            out = out + r0 * q + r1 * qd
        if "alpha" in p:
            zz = X[idx["z"]]
            d[idx["z"]] = p["alpha"] * vel - p["beta"] * (
                p["gamma"] * abs(vel) * abs(zz) ** (p["nu"] - 1) * zz
                + p["delta"] * vel * abs(zz) ** p["nu"])
        if "sensor" in p:
            d[idx["ys"]] = p["sensor"] * (out - X[idx["ys"]])
        return d

    def output(self, X):
        idx, y, _, _ = self.parts(X)
        out = y[0]
        if self.mode:
            om, ze, r0, r1 = self.mode
            out = out + r0 * X[idx["q"]] + r1 * X[idx["q"] + 1]
        if "sensor" in self.p:
            out = X[idx["ys"]]
        return out + self.p.get("offset", 0.0)

    def net(self, X, v):
        """The net force on the mass at rest (friction excluded)."""
        idx, y, pos, _ = self.parts(X)
        a = np.asarray(self.den[::-1][:-1]) / self.den[0]
        return float(self.b0 * self.plant_force(X, v) - a @ y - self.smooth_force(X, pos))


def reference(ph: Physics, u, dt, hold):
    """The sampled output by solve_ivp, interval by interval, with the friction's events."""
    N = u.size
    up = np.r_[u, u[-1]]
    _, k = ph.layout()
    X = np.zeros(k)
    # events at the velocity's zeros where a force is not smooth there (friction, Bouc-Wen)
    fc = ph.p.get("fc", 0.0 if "alpha" in ph.p else None)
    y = np.zeros(N)
    y[0] = ph.output(X)
    opts = dict(method="DOP853", rtol=1e-10, atol=1e-13)
    s = 1.0
    if fc is not None:
        s = 0.0 if abs(ph.net(X, ph.v_of(up[0]))) <= fc and fc > 0 else math.copysign(
            1.0, ph.net(X, ph.v_of(up[0])))
    for i in range(N - 1):
        def v_at(t, i=i):
            uu = up[i] if hold == "zoh" else up[i] + (up[i + 1] - up[i]) * t / dt
            return ph.v_of(uu)
        t = 0.0
        for _ in range(60):
            if t >= dt * (1 - 1e-13):
                break
            if fc is None:
                X = solve_ivp(lambda tt, z: ph.rhs(z, v_at(tt), 1.0), (t, dt), X,
                              **opts).y[:, -1]
                break
            if s == 0.0 and abs(ph.net(X, v_at(t))) > fc:
                s = math.copysign(1.0, ph.net(X, v_at(t)))
            if s == 0.0:
                def brk(tt, z):
                    return abs(ph.net(z, v_at(tt))) - fc
                brk.terminal = True
                sol = solve_ivp(lambda tt, z: ph.rhs(z, v_at(tt), 0.0), (t, dt), X,
                                events=brk, **opts)
                X = sol.y[:, -1].copy()
                if sol.status == 1 and sol.t_events[0].size:
                    t = float(sol.t_events[0][0])
                    X = sol.y_events[0][0].copy()
                    s = math.copysign(1.0, ph.net(X, v_at(t)))
                    t1 = min(t + 1e-6 * dt, dt)  # leave the rest point without events
                    X = solve_ivp(lambda tt, z, s=s: ph.rhs(z, v_at(tt), s), (t, t1), X,
                                  **opts).y[:, -1]
                    t = t1
                    continue
                break
            vi = ph.layout()[0]["plant"].start + (1 if len(ph.den) - 1 >= 2 else 0)
            if X[vi] == 0.0:  # sliding on from rest: leave it without events first
                t1 = min(t + 1e-6 * dt, dt)
                X = solve_ivp(lambda tt, z, s=s: ph.rhs(z, v_at(tt), s), (t, t1), X,
                              **opts).y[:, -1]
                t = t1

            def vzero(tt, z, vi=vi):
                return z[vi]
            vzero.terminal = True
            vzero.direction = -s
            events = [vzero]
            if "alpha" in ph.p:  # Bouc-Wen's |z|^nu bends at z = 0
                zi = ph.layout()[0]["z"]

                def zzero(tt, z, zi=zi):
                    return z[zi]
                zzero.terminal = True
                events.append(zzero)
            sol = solve_ivp(lambda tt, z, s=s: ph.rhs(z, v_at(tt), s), (t, dt), X,
                            events=events, max_step=min(dt, STEP), **opts)
            X = sol.y[:, -1].copy()
            if sol.status == 1 and len(events) > 1 and sol.t_events[1].size \
                    and sol.t_events[1][0] > t:
                t = float(sol.t_events[1][0])
                X = sol.y_events[1][0].copy()
                t1 = min(t + 1e-6 * dt, dt)  # leave z = 0 without events
                X = solve_ivp(lambda tt, z, s=s: ph.rhs(z, v_at(tt), s), (t, t1), X,
                              **opts).y[:, -1]
                t = t1
                continue
            if sol.status == 1 and sol.t_events[0].size and sol.t_events[0][0] > t:
                t = float(sol.t_events[0][0])
                X = sol.y_events[0][0].copy()
                X[vi] = 0.0
                F = ph.net(X, v_at(t))
                s = math.copysign(1.0, F) if abs(F) > fc or fc == 0.0 else 0.0
                continue
            break
        y[i + 1] = ph.output(X)
    return y


def model_of(ph: Physics) -> GreyBox:
    """The same structure built with the grey-box model's parts."""
    if ph.mode:
        om, ze, r0, r1 = ph.mode
        lin = LinearPart.from_tf([ph.b0], ph.den).parallel(
            LinearPart.from_tf([r1, r0], [1.0, 2 * ze * om, om * om], mass=False))
    else:
        lin = LinearPart.from_tf([ph.b0], ph.den)
    p = ph.p
    eff = []
    if "bias" in p:
        eff.append(InputBias(b=p["bias"]))
    if "level" in p:
        eff.append(Saturation(level=p["level"]))
    if "lag" in p:
        eff.append(ActuatorLag(pole=p["lag"]))
    if "k2" in p:
        eff.append(QuadraticSpring(k2=p["k2"]))
    if "k3" in p:
        eff.append(CubicSpring(k3=p["k3"]))
    if "fc" in p:
        eff.append(CoulombFriction(fc=p["fc"]))
    if "alpha" in p:
        eff.append(BoucWen(**{k: p[k] for k in ("alpha", "beta", "gamma", "delta", "nu")}))
    if "sensor" in p:
        eff.append(SensorLag(pole=p["sensor"]))
    if "offset" in p:
        eff.append(OutputOffset(c=p["offset"]))
    return GreyBox(lin, eff)


def record(spp: int, seed: int = 3, omega: float = OMEGA, periods: float | None = None,
           scale: float = 1.0):
    """dt for ``spp`` samples per period of ``omega``; a low-passed random input of standard
    deviation ``scale``."""
    dt = 2 * math.pi / (omega * spp)
    if periods is None:
        periods = {50: 1.2, 8: 3, 5: 4}[spp]
    n = int(periods * spp)
    rng = np.random.default_rng(seed)
    a = math.exp(-omega * dt)  # a first-order filter at about the mode's frequency
    u = signal.lfilter([1 - a], [1, -a], rng.standard_normal(n))
    return scale * u / np.std(u), dt


MASS = (1.0, 0.8, 4.0)  # y'' + 0.8 y' + 4 y = 4 v
BW = {"alpha": 2.0, "beta": 0.5, "gamma": 0.8, "delta": -1.1, "nu": 1.0}
CASES = {
    # order 1: the state is a velocity
    "o1_bias": Physics((1.0, 2.0), 2.0, p={"bias": 0.3}),
    "o1_saturation": Physics((1.0, 2.0), 2.0, p={"level": 0.5}),
    "o1_actuator_lag": Physics((1.0, 2.0), 2.0, p={"lag": 5.0}),
    "o1_coulomb": Physics((1.0, 2.0), 2.0, p={"fc": 1.0}),
    "o1_sensor_lag": Physics((1.0, 2.0), 2.0, p={"sensor": 3.0}),
    "o1_offset": Physics((1.0, 2.0), 2.0, p={"offset": -0.7}),
    "o1_sensor_offset": Physics((1.0, 2.0), 2.0, p={"sensor": 30.0, "offset": 0.2}),
    # order 2: a mass with a spring
    "o2_quadratic": Physics(MASS, 4.0, p={"k2": 0.5}),
    "o2_cubic": Physics(MASS, 4.0, p={"k3": 2.0}),
    "o2_coulomb": Physics(MASS, 4.0, p={"fc": 2.0}),
    "o2_bouc_wen": Physics(MASS, 4.0, p=dict(BW)),
    # order 2: a free mass (poles at zero), force in, position out
    "free_coulomb_bias": Physics((1.0, 0.0, 0.0), 1.0, p={"fc": 0.6, "bias": 0.2}),
    "free_cubic": Physics((1.0, 0.0, 0.0), 1.0, p={"k3": 4.0}),
    # order 3: a chain with the force at the highest derivative; a lag before the mass
    "o3_cubic": Physics((1.0, 5.8, 8.0, 20.0), 20.0, p={"k3": 2.0}),
    "o3_lag_coulomb": Physics(MASS, 4.0, p={"lag": 6.0, "fc": 1.5}),
    "o3_lag_quadratic": Physics(MASS, 4.0, p={"lag": 6.0, "k2": 0.5}),
    # order 4: a mass beside a flexible mode
    "o4_cubic_mode": Physics(MASS, 4.0, mode=(7.0, 0.05, 3.0, 0.2), p={"k3": 2.0}),
    "o4_coulomb_mode": Physics(MASS, 4.0, mode=(7.0, 0.05, 3.0, 0.2), p={"fc": 1.5}),
    # pairs at different places
    "bias_cubic": Physics(MASS, 4.0, p={"bias": 0.4, "k3": 2.0}),
    "saturation_cubic_mode": Physics(MASS, 4.0, mode=(7.0, 0.05, 3.0, 0.2),
                                     p={"level": 0.6, "k3": 2.0}),
    "saturation_coulomb": Physics(MASS, 4.0, p={"level": 0.7, "fc": 1.0}),
    "bouc_wen_sensor": Physics(MASS, 4.0, p={**BW, "sensor": 4.0}),
    "coulomb_cubic": Physics(MASS, 4.0, p={"fc": 1.5, "k3": 2.0}),
}


def _err(ph, spp, hold):
    u, dt = record(spp)
    got = simulate(model_of(ph), u, dt, hold)
    ref = reference(ph, u, dt, hold)
    return float(np.max(np.abs(got - ref)) / np.max(np.abs(ref))), ref


@pytest.mark.parametrize("spp", [50, 8, 5])
@pytest.mark.parametrize("hold", ["zoh", "foh"])
@pytest.mark.parametrize("name", sorted(CASES))
def test_simulator_within_1e6_of_solve_ivp(name, hold, spp):
    err, ref = _err(CASES[name], spp, hold)
    assert err < TOL, (name, hold, spp, err)
    assert np.ptp(ref) > 0.05  # the record moves


def test_the_friction_records_stick_and_slide():
    """The mass is stuck over whole sample intervals in some of the records (at 5 samples per
    period; where the output is the mass's position alone)."""
    for name in ("o2_coulomb", "o3_lag_coulomb", "free_coulomb_bias", "o1_coulomb",
                 "saturation_coulomb"):
        u, dt = record(5)
        ref = reference(CASES[name], u, dt, "zoh")
        stuck = np.mean(np.abs(np.diff(ref)) < 1e-12)
        assert 0.05 < stuck < 0.95, (name, stuck)


@pytest.mark.parametrize("hold", ["zoh", "foh"])
def test_every_effect_at_its_neutral_value_is_the_linear_part(hold):
    """All effects present at their neutral values: lsim (FOH) / cont2discrete + dlsim (ZOH).
    The smooth ones leave the exact linear response (ETDRK4 with N = 0: rounding); with the
    friction and Bouc-Wen too, the events at every velocity zero are located with RK4 partial
    steps (about 1e-10 of the substep's motion each): 1e-8 of the peak."""
    u, dt = record(8, periods=10)
    lin = LinearPart.from_tf([4.0], [1.0, 0.8, 4.0])
    smooth = (InputBias, Saturation, ActuatorLag, QuadraticSpring, CubicSpring, SensorLag,
              OutputOffset)
    sys = signal.tf2ss([4.0], [1.0, 0.8, 4.0])
    if hold == "foh":
        ref = signal.lsim(sys, u, np.arange(u.size) * dt, interp=True)[1]
    else:
        ref = signal.dlsim(signal.cont2discrete(sys, dt, "zoh"), u)[1][:, 0]
    peak = np.max(np.abs(ref))
    got = simulate(GreyBox(lin, [k.at_neutral() for k in smooth]), u, dt, hold)
    assert np.max(np.abs(got - ref)) < 1e-11 * peak
    every = smooth + (CoulombFriction, BoucWen)
    got = simulate(GreyBox(lin, [k.at_neutral() for k in every]), u, dt, hold)
    assert np.max(np.abs(got - ref)) < 1e-8 * peak


@pytest.mark.parametrize("hold", ["zoh", "foh"])
def test_bouc_wen_benchmark_physics_against_solve_ivp(hold):
    """Noel & Schoukens (2016): m = 2, c = 10, k = 5e4, alpha = 5e4, beta = 1e3, gamma = 0.8,
    delta = -1.1, nu = 1 at 750 Hz (about 21 samples per period of the mode at 36 Hz); the
    force a low-passed random signal of about 50 N, 0.2 s."""
    m, c, k = 2.0, 10.0, 5e4
    bw = BoucWen.from_physical(m, 5e4, 1e3, 0.8, -1.1, 1.0)
    dt = 1 / 750
    rng = np.random.default_rng(7)
    u = signal.lfilter(*signal.butter(4, 150 / 375), 50 * rng.standard_normal(150))
    model = GreyBox(LinearPart.mass(c / m, k / m, 1 / m), [bw])
    got = simulate(model, u, dt, hold)
    ph = Physics((1.0, c / m, k / m), 1 / m, p=dict(bw.params))
    ref = reference(ph, u, dt, hold)
    assert np.max(np.abs(got - ref)) < TOL * np.max(np.abs(ref))
    # the hysteresis matters: a linear model with the initial stiffness k + alpha is far off
    lin = simulate(GreyBox(LinearPart.mass(c / m, (k + 5e4) / m, 1 / m)), u, dt, hold)
    assert np.max(np.abs(lin - ref)) > 0.05 * np.max(np.abs(ref))


def test_initial_state_is_the_free_response():
    lin = LinearPart.mass(0.8, 4.0, 4.0)
    u = np.zeros(200)
    dt = 0.05
    y_lin = simulate(GreyBox(lin), u, dt, x0=[1.0, 0.0])
    y_etd = simulate(GreyBox(lin, [CubicSpring(k3=0.0)]), u, dt, x0=[1.0, 0.0])
    t = np.arange(200) * dt
    ss = signal.StateSpace([[0, 1], [-4, -0.8]], [[0], [4]], [[1, 0]], [[0]])
    ref = signal.lsim(ss, u, t, X0=[1.0, 0.0])[1]
    assert np.max(np.abs(y_lin - ref)) < 1e-9 and np.max(np.abs(y_etd - ref)) < 1e-9


def test_refusals_name_the_problem():
    with pytest.raises(MorbenchError, match="position"):
        GreyBox(LinearPart.from_tf([1.0], [1.0, 2.0]), [CubicSpring(k3=1.0)])
    with pytest.raises(MorbenchError, match="sticking force"):
        GreyBox(LinearPart.from_tf([20.0], [1.0, 5.8, 8.0, 20.0]), [CoulombFriction(fc=1.0)])
    with pytest.raises(MorbenchError, match="no marked mass"):
        GreyBox(LinearPart.lag(3.0), [CubicSpring(k3=1.0)])
    with pytest.raises(MorbenchError, match="outside"):
        CoulombFriction(fc=-1.0)
    with pytest.raises(MorbenchError, match="outside"):
        InputBias(b=math.inf)
    assert ActuatorLag(pole=math.inf).block() is None  # an infinite pole: no lag
    with pytest.raises(MorbenchError, match="no parameter"):
        CubicSpring(k4=1.0)
    with pytest.raises(MorbenchError, match="proper"):
        LinearPart.from_tf([1.0, 0.0, 0.0], [1.0, 1.0])
    with pytest.raises(MorbenchError, match="choose zoh"):
        simulate(GreyBox(LinearPart.mass(1, 1, 1)), np.zeros(5), 0.1, "cubic")
    with pytest.raises(MorbenchError, match="x0 needs 2"):
        simulate(GreyBox(LinearPart.mass(1, 1, 1)), np.zeros(5), 0.1, x0=[1.0])
    with pytest.raises(MorbenchError, match="xi0 needs 1"):
        simulate(GreyBox(LinearPart.mass(1, 1, 1), [BoucWen()]), np.zeros(5), 0.1, xi0=[])
    with pytest.raises(MorbenchError, match="finite"):
        simulate(GreyBox(LinearPart.mass(1, 1, 1)), np.array([0.0, np.nan]), 0.1)
    with pytest.raises(MorbenchError, match="dt"):
        simulate(GreyBox(LinearPart.mass(1, 1, 1)), np.zeros(5), 0.0)


def test_the_engine_names_no_effect_kind():
    """The model and the simulator call the effects' hooks only (no kind as a string)."""
    from pathlib import Path

    import morbench.diagnosis.lfr as lfr
    from morbench.diagnosis.lfr.effect import Effect

    root = Path(lfr.__file__).parent
    kinds = {c.kind for c in Effect.__subclasses__()} | {
        c.kind for c in (BoucWen, CoulombFriction, CubicSpring, QuadraticSpring)}
    for f in ("model.py", "simulate.py", "linear.py"):
        text = (root / f).read_text()
        assert not [k for k in kinds if f'"{k}"' in text or f"'{k}'" in text], f
