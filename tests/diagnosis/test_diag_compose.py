"""Any set of effects: the combinations of effects, each against a
simulation morbench did not write, and each fitted jointly.

Friction references: ``solve_ivp`` (DOP853, rtol 1e-10) over the *full* state
``[w, y, y', q, q', ys]`` (actuator lag, mass, parallel mode, sensor) run sample interval by
sample interval with terminal events: at every velocity zero (the stick / slip decision there,
Karnopp: slide on when the net force exceeds fc) and, while stuck, where the net force -- which
moves with the lag's state -- reaches fc.  morbench integrates the lag exactly, superposes the
mode, and carries the sensor as a passive state: a different method.
"""

import math

import numpy as np
import pytest
from scipy import signal
from scipy.integrate import solve_ivp

from morbench.diagnosis import model_from_spec

A1, A0, B0 = 0.8, 4.0, 4.0
TOL = 1e-6  # of the output's peak, as for the friction-only and restoring-force cases


def _chain_ref(u, dt, fc, hold, *, k3=0.0, lag=None, mode=None, sensor=None, width=0.0,
               x0=(0.0, 0.0)):
    """y'' + A1 y' + A0 y + k3 y^3 + fc sign(y') = B0 w, w the lagged input (through a play of
    half-width ``width`` first), plus the mode (r1 s + r0)/(s^2 + 2 zeta omega s + omega^2)
    driven by w, through the sensor lag."""
    N = u.size
    up = np.r_[u, u[-1]]
    om, ze, r1, r0 = mode if mode is not None else (1.0, 1.0, 0.0, 0.0)
    # the play at the samples; inside a sample the drive is monotone, so the driven side is
    # clip(p[k], d(t) - width, d(t) + width) (closed form)
    p = np.empty(N)
    last = 0.0
    for k in range(N):
        last = min(max(last, u[k] - width), u[k] + width)
        p[k] = last

    def v_at(k, t):
        d = u[k] if hold == "zoh" else up[k] + (up[k + 1] - up[k]) * t / dt
        return d if not width else min(max(p[k], d - width), d + width)

    def drive(k, t, z):
        return z[0] if lag is not None else v_at(k, t)

    def net(k, t, z):
        return B0 * drive(k, t, z) - A0 * z[1] - k3 * z[1] ** 3

    def rhs(k, s):
        def f(t, z):
            d = np.zeros(6)
            d[0] = lag * (v_at(k, t) - z[0]) if lag is not None else 0.0
            if s != 0.0:
                d[1] = z[2]
                d[2] = net(k, t, z) - A1 * z[2] - fc * s
            if mode is not None:
                d[3] = z[4]
                d[4] = -om * om * z[3] - 2 * ze * om * z[4] + drive(k, t, z)
            if sensor is not None:
                d[5] = sensor * (z[1] + r0 * z[3] + r1 * z[4] - z[5])
            return d
        return f

    y0 = float(x0[0])
    w0 = (A0 * y0 + k3 * y0**3) / B0 if lag is not None else 0.0
    z = np.array([w0, y0, float(x0[1]), 0.0, 0.0, y0])
    out = np.zeros(N)
    kw = dict(method="DOP853", rtol=1e-10, atol=1e-13, max_step=dt / 20)

    def output(z):
        return z[5] if sensor is not None else z[1] + r0 * z[3] + r1 * z[4]

    s = 0.0 if z[2] == 0 else math.copysign(1.0, z[2])
    if s == 0.0 and abs(net(0, 0.0, z)) > fc:
        s = math.copysign(1.0, net(0, 0.0, z))
    out[0] = output(z)
    for k in range(N - 1):
        t = 0.0
        for _ in range(30):
            if t >= dt * (1 - 1e-13):
                break
            if s == 0.0 and abs(net(k, t, z)) > fc:
                s = math.copysign(1.0, net(k, t, z))
            if s == 0.0:
                def brk(tt, zz, k=k):
                    return abs(net(k, tt, zz)) - fc
                brk.terminal = True
                sol = solve_ivp(rhs(k, 0.0), (t, dt), z, events=brk, **kw)
                z = sol.y[:, -1].copy()
                if sol.status == 1 and sol.t_events[0].size:
                    t = float(sol.t_events[0][0])
                    z = sol.y_events[0][0].copy()
                    s = math.copysign(1.0, net(k, t, z))
                    t1 = min(t + 1e-6 * dt, dt)  # leave the rest point before events again
                    z = solve_ivp(rhs(k, s), (t, t1), z, **kw).y[:, -1]
                    t = t1
                    continue
                break

            def vzero(tt, zz):
                return zz[2]
            vzero.terminal = True
            vzero.direction = -s
            sol = solve_ivp(rhs(k, s), (t, dt), z, events=vzero, **kw)
            z = sol.y[:, -1].copy()
            if sol.status == 1 and sol.t_events[0].size and sol.t_events[0][0] > t:
                t = float(sol.t_events[0][0])
                z = sol.y_events[0][0].copy()
                z[2] = 0.0
                F = net(k, t, z)
                s = math.copysign(1.0, F) if abs(F) > fc else 0.0
                continue
            break
        out[k + 1] = output(z)
    return out


def _u(n, seed, scale=1.0):
    rng = np.random.default_rng(seed)
    return scale * signal.lfilter([0.3], [1, -0.7], rng.standard_normal(n)), rng


FRICTION_CASES = {
    "lag": dict(lag=6.0),
    "sensor": dict(sensor=8.0, k3=2.0),
    "mode": dict(mode=(9.0, 0.03, 0.4, 3.0)),
    "lag+mode+sensor": dict(lag=6.0, mode=(9.0, 0.03, 0.4, 3.0), sensor=8.0, k3=2.0),
    "backlash": dict(width=0.15),
    "backlash+lag+mode": dict(width=0.15, lag=6.0, mode=(9.0, 0.03, 0.4, 3.0)),
}


def _friction_model(fc, case):
    effects = [{"kind": "coulomb_friction", "params": {"fc": fc}}]
    if case.get("k3"):
        effects.append({"kind": "cubic_stiffness", "params": {"k3": case["k3"]}})
    if case.get("lag"):
        effects.append({"kind": "lag", "params": {"pole": case["lag"]}})
    if case.get("sensor"):
        effects.append({"kind": "sensor_lag", "params": {"pole": case["sensor"]}})
    if case.get("width"):
        effects.append({"kind": "backlash", "params": {"width": case["width"]}})
    if case.get("mode"):
        om, ze, r1, r0 = case["mode"]
        effects.append({"kind": "resonance",
                        "params": {"omega": om, "zeta": ze, "r1": r1, "r0": r0}})
    return model_from_spec({"num": [B0], "den": [1.0, A1, A0], "effects": effects})


@pytest.mark.parametrize("hold", ["zoh", "foh"])
@pytest.mark.parametrize("name", sorted(FRICTION_CASES))
def test_friction_chain_matches_solve_ivp_with_events(name, hold):
    dt, fc = 0.05, 1.5
    u, _ = _u(300, 3)
    case = FRICTION_CASES[name]
    x0 = (0.2, 0.0)
    got = _friction_model(fc, case).simulate_nonlinear(u, dt, x0, hold=hold)
    ref = _chain_ref(u, dt, fc, hold, x0=x0, **case)
    peak = float(np.max(np.abs(ref)))
    assert np.max(np.abs(got - ref)) < TOL * peak, np.max(np.abs(got - ref)) / peak
    # the record sticks and slides (the mass alone: 25-55 % of the samples held)
    mass = _chain_ref(u, dt, fc, hold, x0=x0, **{**case, "mode": None, "sensor": None})
    assert 0.1 < np.mean(np.abs(np.diff(mass)) < 1e-12) < 0.9


# --- backlash after a static map, beside a restoring force; the Wiener map after one ----------
# References: the drive on a grid of 4000 points per sample (ZOH: held; FOH: linear), the static
# map written out with numpy, the play as its own loop on that grid, and solve_ivp (DOP853,
# rtol 1e-10) of the full ODE with the played force interpolated on the grid.
NUM, DEN = [2.0, 4.0], [1.0, 0.8, 4.0]
P = 4000


def _gap(drive, width, v=0.0):
    out = np.empty_like(drive)
    for i, d in enumerate(drive):
        if d - v > width:
            v = d - width
        elif v - d > width:
            v = d + width
        out[i] = v
    return out


def _pwl(lo, hi, t, z):
    """The Hammerstein / Wiener map written out (5 knots, slopes exp(t), centre fixed)."""
    s = np.exp(np.r_[t, -np.sum(t)])
    h = (hi - lo) / 4
    x = lo + h * np.arange(5)
    c = x[2]
    v = np.array([c - (s[0] + s[1]) * h, c - s[1] * h, c, c + s[2] * h, c + (s[2] + s[3]) * h])
    out = np.interp(z, x, v)
    out = np.where(z < x[0], v[0] + s[0] * (z - x[0]), out)
    return np.where(z > x[-1], v[-1] + s[-1] * (z - x[-1]), out)


def _fine_ref(u, dt, hold, *, width=0.0, pre=None, k3=None, lag=None, x0=(0.0, 0.0), grid=P):
    """Output of f(u) -> play -> [lag] -> linear NUM/DEN (k3 None) or the Duffing oscillator
    y'' + A1 y' + A0 y + k3 y^3 = B0 w (from x0); ``grid`` points per sample."""
    P = grid
    tf_ = np.arange((u.size - 1) * P + 1) * dt / P
    if hold == "zoh":
        drive = u[np.minimum(np.arange(tf_.size) // P, u.size - 1)]
    else:
        drive = np.interp(tf_, np.arange(u.size) * dt, u)
    if pre is not None:
        drive = pre(drive)
    v = _gap(drive, width) if width else drive
    if k3 is None:
        import control as ct
        sys = ct.ss(ct.tf(NUM, DEN))
        A, Bm, C, D = (np.asarray(m) for m in (sys.A, sys.B, sys.C, sys.D))

        def rhs(t, z, vt):
            return A @ z + Bm[:, 0] * vt
        z = np.zeros(A.shape[0])

        def out(z, vt):
            return float(C[0] @ z + D[0, 0] * vt)
    else:
        y0 = float(x0[0])

        def rhs(t, z, vt):
            w = z[2] if lag is not None else vt
            return [z[1], B0 * w - A0 * z[0] - A1 * z[1] - k3 * z[0] ** 3,
                    lag * (vt - z[2]) if lag is not None else 0.0]
        z = np.array([y0, float(x0[1]), (A0 * y0 + k3 * y0**3) / B0])

        def out(z, vt):
            return float(z[0])
    y = np.zeros(u.size)
    y[0] = out(z, v[0])
    for k in range(u.size - 1):
        seg_t, seg_v = tf_[k * P:(k + 1) * P + 1] - k * dt, v[k * P:(k + 1) * P + 1].copy()
        if hold == "zoh":
            seg_v[:] = seg_v[0]
        z = solve_ivp(lambda t, zz, st=seg_t, sv=seg_v: rhs(t, zz, np.interp(t, st, sv)),
                      (0.0, dt), z,
                      method="DOP853", rtol=1e-10, atol=1e-12, max_step=dt / 50).y[:, -1]
        y[k + 1] = out(z, seg_v[-1] if hold == "foh" else seg_v[0])
    return y


HAM = (-0.8, 0.9, (-0.5, 0.4, 0.3))  # u_lo, u_hi, (t1, t2, t3): a saturating, asymmetric map
MAP_CASES = {
    "backlash+cubic": dict(width=0.2, k3=2.0),
    "saturation+backlash": dict(width=0.2, level=0.5),
    "saturation+backlash+cubic": dict(width=0.15, level=0.5, k3=2.0),
    "hammerstein+backlash+lag+cubic": dict(width=0.15, ham=HAM, k3=2.0, lag=6.0),
}


def _map_model(case):
    eff = [{"kind": "backlash", "params": {"width": case["width"]}}]
    if "level" in case:
        eff.append({"kind": "saturation", "params": {"level": case["level"]}})
    if "ham" in case:
        lo, hi, t = case["ham"]
        eff.append({"kind": "hammerstein",
                    "params": {"u_lo": lo, "u_hi": hi, "t1": t[0], "t2": t[1], "t3": t[2]}})
    if "k3" in case:
        eff.append({"kind": "cubic_stiffness", "params": {"k3": case["k3"]}})
    if "lag" in case:
        eff.append({"kind": "lag", "params": {"pole": case["lag"]}})
    if "k3" in case:
        return model_from_spec({"num": [B0], "den": [1.0, A1, A0], "effects": eff})
    return model_from_spec({"num": NUM, "den": DEN, "effects": eff})


def _map_pre(case):
    if "level" in case:
        return lambda z: np.clip(z, -case["level"], case["level"])
    if "ham" in case:
        lo, hi, t = case["ham"]
        return lambda z: _pwl(lo, hi, np.array(t), z)
    return None


@pytest.mark.parametrize("hold", ["zoh", "foh"])
@pytest.mark.parametrize("name", sorted(MAP_CASES))
def test_backlash_combinations_match_solve_ivp(name, hold):
    rng = np.random.default_rng(2)
    dt = 0.1
    u = signal.lfilter([0.3], [1, -0.7], rng.standard_normal(120))
    case = MAP_CASES[name]
    m = _map_model(case)
    x0 = (0.1, 0.0)
    if m.nonlinear_state:
        got = m.simulate_nonlinear(u, dt, x0, hold=hold)
    else:
        got = m.simulate(u, dt, hold)[0][:, 0]
    ref = _fine_ref(u, dt, hold, width=case["width"], pre=_map_pre(case), k3=case.get("k3"),
                    lag=case.get("lag"), x0=x0)
    peak = float(np.max(np.abs(ref)))
    assert np.max(np.abs(got - ref)) < TOL * peak, np.max(np.abs(got - ref)) / peak
    # the play matters here: without it the model misses by far more than the tolerance
    m0 = _map_model({**case, "width": 0.0})
    y0 = m0.simulate_nonlinear(u, dt, x0, hold=hold) if m0.nonlinear_state else \
        m0.simulate(u, dt, hold)[0][:, 0]
    assert np.max(np.abs(y0 - ref)) > 1e3 * TOL * peak


@pytest.mark.parametrize("hold", ["zoh", "foh"])
def test_wiener_after_a_restoring_force_matches_solve_ivp(hold):
    rng = np.random.default_rng(4)
    dt = 0.1
    u = signal.lfilter([0.3], [1, -0.7], rng.standard_normal(200))
    p = {"y_lo": -0.6, "y_hi": 0.7, "t1": -0.7, "t2": 0.5, "t3": 0.4, "shift": 0.25}
    m = model_from_spec({"num": [B0], "den": [1.0, A1, A0],
                         "effects": [{"kind": "cubic_stiffness", "params": {"k3": 2.0}},
                                     {"kind": "wiener", "params": p}]})
    got = m.simulate_nonlinear(u, dt, (0.1, 0.0), hold=hold)
    ref = _pwl(p["y_lo"], p["y_hi"], np.array([p["t1"], p["t2"], p["t3"]]),
               _fine_ref(u, dt, hold, k3=2.0, x0=(0.1, 0.0))) + p["shift"]
    assert np.max(np.abs(got - ref)) < TOL * np.max(np.abs(ref))


# --- joint fits: two hidden effects at once, data by scipy, `diagnose --add A,B` ---------------
def _ode(u, dt, f, z0):
    """ZOH data: solve_ivp (DOP853, rtol 1e-9) sample interval by sample interval."""
    z = np.array(z0, dtype=float)
    out = [z.copy()]
    for k in range(u.size - 1):
        z = solve_ivp(lambda t, zz, uk=u[k]: f(zz, uk), (0.0, dt), z, method="DOP853",
                      rtol=1e-9, atol=1e-12).y[:, -1]
        out.append(z.copy())
    return np.array(out)


def _duffing(k3):
    return lambda z, v: [z[1], B0 * v - A0 * z[0] - A1 * z[1] - k3 * z[0] ** 3]


def _after(u, y, dt, base, add):
    from morbench.diagnosis import diagnose, from_arrays

    d = diagnose(from_arrays(u, y, dt=dt, intersample="zoh"), base, add=[add])
    assert d["after"]["significant"], d["after"]
    return d.fits["after"].model, d


MECH = {"num": [B0], "den": [1.0, A1, A0]}


def test_fit_friction_and_sensor_lag_jointly():
    dt, n, fc, pole = 0.05, 600, 0.5, 6.0
    u, rng = _u(n, 11, 1.5)
    y = _chain_ref(u, dt, fc, "zoh", sensor=pole)
    y = y + 0.01 * np.std(y) * rng.standard_normal(n)
    m, _ = _after(u, y, dt, MECH, "coulomb_friction,sensor_lag")
    assert m.effect("coulomb_friction").params["fc"] == pytest.approx(fc, rel=0.05)
    assert m.effect("sensor_lag").params["pole"] == pytest.approx(pole, rel=0.05)


def test_fit_friction_and_actuator_lag_jointly():
    dt, n, fc, pole = 0.05, 600, 0.5, 4.0
    u, rng = _u(n, 12, 1.5)
    y = _chain_ref(u, dt, fc, "zoh", lag=pole)
    y = y + 0.01 * np.std(y) * rng.standard_normal(n)
    m, _ = _after(u, y, dt, MECH, "coulomb_friction,lag")
    assert m.effect("coulomb_friction").params["fc"] == pytest.approx(fc, rel=0.05)
    assert m.effect("lag").params["pole"] == pytest.approx(pole, rel=0.05)


def test_fit_friction_and_backlash_jointly():
    dt, n, fc, width = 0.05, 600, 0.5, 0.15
    u, rng = _u(n, 13, 1.5)
    y = _chain_ref(u, dt, fc, "zoh", width=width)
    y = y + 0.01 * np.std(y) * rng.standard_normal(n)
    m, _ = _after(u, y, dt, MECH, "coulomb_friction,backlash")
    assert m.effect("coulomb_friction").params["fc"] == pytest.approx(fc, rel=0.05)
    assert m.effect("backlash").params["width"] == pytest.approx(width, rel=0.05)


def test_fit_friction_and_a_parallel_mode_jointly():
    dt, n, fc, (om, ze, r1, r0) = 0.05, 600, 0.5, (9.0, 0.03, 0.4, 3.0)
    u, rng = _u(n, 14, 1.5)
    y = _chain_ref(u, dt, fc, "zoh", mode=(om, ze, r1, r0))
    y = y + 0.01 * np.std(y) * rng.standard_normal(n)
    m, _ = _after(u, y, dt, MECH, "coulomb_friction,resonance")
    assert m.effect("coulomb_friction").params["fc"] == pytest.approx(fc, rel=0.05)
    res = m.effect("resonance").params
    assert (res["omega"], res["zeta"], res["r1"], res["r0"]) == pytest.approx(
        (om, ze, r1, r0), rel=0.05)


def test_fit_cubic_and_backlash_jointly():
    dt, n, width, k3 = 0.05, 600, 0.2, 2.0
    u, rng = _u(n, 11, 1.5)
    y = _ode(_gap(u, width), dt, _duffing(k3), (0.0, 0.0))[:, 0]  # held samples: exact play
    y = y + 0.01 * np.std(y) * rng.standard_normal(n)
    m, _ = _after(u, y, dt, MECH, "cubic_stiffness,backlash")
    assert m.effect("backlash").params["width"] == pytest.approx(width, rel=0.05)
    assert m.effect("cubic_stiffness").params["k3"] == pytest.approx(k3, rel=0.05)


def test_fit_saturation_and_backlash_jointly():
    dt, n, level, width = 0.05, 600, 1.0, 0.2
    u, rng = _u(n, 11, 1.5)
    A, B, C, D, _ = signal.cont2discrete(signal.tf2ss(NUM, DEN), dt, "zoh")
    y = signal.dlsim((A, B, C, D, dt), _gap(np.clip(u, -level, level), width))[1][:, 0]
    y = y + 0.01 * np.std(y) * rng.standard_normal(n)
    m, _ = _after(u, y, dt, {"num": NUM, "den": DEN}, "saturation,backlash")
    assert m.effect("saturation").params["level"] == pytest.approx(level, rel=0.05)
    assert m.effect("backlash").params["width"] == pytest.approx(width, rel=0.05)


def test_fit_saturation_backlash_and_cubic_jointly_under_foh():
    """Three hidden effects, the drive linear between samples: the record by solve_ivp fed with
    the play of the clipped drive on a 400-point grid per sample."""
    dt, n, level, width, k3 = 0.05, 500, 1.0, 0.15, 2.0
    u, rng = _u(n, 15, 1.5)
    y = _fine_ref(u, dt, "foh", width=width, pre=lambda z: np.clip(z, -level, level), k3=k3,
                  grid=400)
    y = y + 0.01 * np.std(y) * rng.standard_normal(n)
    from morbench.diagnosis import diagnose, from_arrays

    d = diagnose(from_arrays(u, y, dt=dt, intersample="foh"), MECH,
                 add=["saturation,backlash,cubic_stiffness"])
    m = d.fits["after"].model
    assert m.effect("saturation").params["level"] == pytest.approx(level, rel=0.05)
    assert m.effect("backlash").params["width"] == pytest.approx(width, rel=0.05)
    assert m.effect("cubic_stiffness").params["k3"] == pytest.approx(k3, rel=0.05)


def test_fit_cubic_and_wiener_saturation_jointly():
    dt, n, k3, t = 0.05, 600, 2.0, np.array([-0.7, 0.5, 0.4])  # saturating, asymmetric
    u, rng = _u(n, 11, 1.5)
    yl = _ode(u, dt, _duffing(k3), (0.0, 0.0))[:, 0]
    noise = 0.01 * rng.standard_normal(n)
    # the true map's knots where the fit puts them (the measured output's range): the truth is
    # in the model class (a fixed point, reached in a few passes)
    lo, hi = yl.min(), yl.max()
    for _ in range(30):
        y = _pwl(lo, hi, t, yl)
        y = y + np.std(y) * noise
        lo, hi = y.min(), y.max()
    m, d = _after(u, y, dt, MECH, "cubic_stiffness,wiener")
    e = m.effect("wiener")
    assert (e.params["y_lo"], e.params["y_hi"]) == pytest.approx((lo, hi), rel=1e-9)
    assert m.effect("cubic_stiffness").params["k3"] == pytest.approx(k3, rel=0.05)
    g = np.linspace(lo, hi, 400)
    gt = _pwl(lo, hi, t, g)
    err = np.linalg.norm(e.shape_map(g) - gt) / np.linalg.norm(gt - gt.mean())
    assert err < 0.05, err  # the shape within 5 % in L2
    assert "saturating" in e.shape()


def test_iterate_finds_cubic_stiffness_and_backlash():
    """--iterate on a gear with play driving a hardening spring (solve_ivp, iterate_cases): both
    found, parameters within 5 %, ending within 1 dB of the true noise ceiling."""
    from morbench.diagnosis.iterate import iterate
    from morbench.diagnosis.iterate_cases import cubic_backlash, true_ceiling_db

    data, model, truth = cubic_backlash(n=1000)
    res = iterate(data, model)
    final = {e["kind"]: e["params"] for e in res["model"]["effects"]}
    assert sorted(final) == sorted(truth), res["steps"]
    for kind, params in truth.items():
        for name, value in params.items():
            assert final[kind][name] == pytest.approx(value, rel=0.05), (kind, final)
    last = res.get("final") or res["steps"][-1]
    true = true_ceiling_db(cubic_backlash, n=1000)
    assert abs(last["ser_db"] - true) <= 1.0, (last["ser_db"], true)
