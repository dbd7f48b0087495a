"""Synthetic records with several hidden effects, generated without morbench's simulator,
and the table `morbench results` writes (results/diagnosis_iterate.md).

Each generator returns (Data, the linear model to start from, the truth).  The outputs come from
scipy: ``scipy.signal.lsim`` (linear parts; its default interpolation is first-order hold, so
the records declare ``foh``) and ``scipy.integrate.solve_ivp`` (DOP853, rtol 1e-10, interval by
interval, for the restoring-force oscillator).  Noise: white, seeded, a given fraction of the
output's standard deviation.
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import Any

import numpy as np
from scipy import signal
from scipy.integrate import solve_ivp

from morbench.core.score import ser_db

from .data import from_arrays

__all__ = ["CASES", "DT", "NOTES", "cubic_backlash", "cubic_sensor", "delay_offset", "oscillator",
           "saturation_lag", "springs_lag", "true_ceiling_db", "write_iterate"]

DT = 0.05


def _input(n: int, seed: int, wmax: float = 6.0, amp: float = 1.0) -> np.ndarray:
    """A random-phase multisine on [0.1, wmax] rad/s, unit peak times ``amp``."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) * DT
    w = np.linspace(0.1, wmax, 40)
    u = np.sum(np.sin(np.outer(t, w) + rng.uniform(0, 2 * np.pi, w.size)), axis=1)
    return amp * u / np.max(np.abs(u))


def _noisy(y: np.ndarray, noise: float, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed + 1000)
    return y + noise * float(np.std(y)) * rng.standard_normal(y.size)


def delay_offset(n: int = 3000, seed: int = 1, noise: float = 0.01):
    """2/(s^2 + 0.8 s + 4) behind a 0.3 s delay (6 samples), output offset 0.2."""
    u = _input(n, seed)
    t = np.arange(n) * DT
    ud = np.r_[np.zeros(6), u[:-6]]
    _, y, _ = signal.lsim(([2.0], [1.0, 0.8, 4.0]), ud, t)
    y = _noisy(y + 0.2, noise, seed)
    data = from_arrays(u, y, t=t, intersample="foh", source="delay+offset")
    return data, {"num": [2.0], "den": [1.0, 0.8, 4.0]}, {"delay": {"tau": 0.3},
                                                          "offset": {"output": 0.2}}


def saturation_lag(n: int = 3000, seed: int = 2, noise: float = 0.01):
    """clip(u, -0.7, 0.7) -> 2/(s^2 + 0.8 s + 4) -> a sensor lag 3/(s + 3).

    On a linear plant a sensor lag and an actuator lag behind the saturation give the same
    output (linear parts commute), so the truth is written as the actuator ``lag``; the
    catalogue's ``sensor_lag`` applies only beside a restoring force, where the two differ
    (:data:`NOTES`)."""
    u = _input(n, seed)
    t = np.arange(n) * DT
    # clipping a linearly interpolated input: evaluate on a 20x finer grid, lsim there
    tf = np.arange((n - 1) * 20 + 1) * DT / 20
    uf = np.clip(np.interp(tf, t, u), -0.7, 0.7)
    sys = signal.lti(*signal.zpk2tf([], [-3.0], 3.0))
    num, den = np.polymul([2.0], sys.num), np.polymul([1.0, 0.8, 4.0], sys.den)
    _, yf, _ = signal.lsim((num, den), uf, tf)
    y = _noisy(yf[::20], noise, seed)
    data = from_arrays(u, y, t=t, intersample="foh", source="saturation+lag")
    return data, {"num": [2.0], "den": [1.0, 0.8, 4.0]}, {"saturation": {"level": 0.7},
                                                          "lag": {"pole": 3.0}}


@functools.lru_cache(maxsize=8)
def _oscillator_clean(n: int, seed: int, k2: float, k3: float, amp: float,
                      sensor: float = 0.0, lag: float = 0.0) -> np.ndarray:
    """The noise-free oscillator output (solve_ivp, interval by interval); cached, so that the
    true noise ceiling (:func:`true_ceiling_db`) costs no second integration.  ``sensor``: the
    pole of a first-order sensor the position is read through; ``lag``: the pole of a
    first-order actuator the input drives the spring through (0: none)."""
    u = _input(n, seed, wmax=4.0, amp=amp)
    t = np.arange(n) * DT

    def f(tt, x):
        v = np.interp(tt, t, u)
        return [x[1], 4.0 * v - 0.8 * x[1] - 4.0 * x[0] - k2 * x[0] ** 2 - k3 * x[0] ** 3]

    def f_lagged(tt, x):  # states: position, velocity, actuator, sensor
        v = np.interp(tt, t, u)
        w = x[2] if lag else v
        return [x[1], 4.0 * w - 0.8 * x[1] - 4.0 * x[0] - k2 * x[0] ** 2 - k3 * x[0] ** 3,
                lag * (v - x[2]), sensor * (x[0] - x[3])]

    plain = not (sensor or lag)
    y = np.empty(n)
    x = np.zeros(2 if plain else 4)
    y[0] = 0.0
    for k in range(n - 1):  # interval by interval: the input is linear inside each
        sol = solve_ivp(f if plain else f_lagged, (t[k], t[k + 1]), x, method="DOP853",
                        rtol=1e-10, atol=1e-12)
        x = sol.y[:, -1]
        y[k + 1] = x[3] if sensor else x[0]
    y.flags.writeable = False
    return y


def _spring_record(n: int, seed: int, noise: float, amp: float, k2: float, k3: float,
                   offset: float, source: str, truth: dict[str, dict[str, float]],
                   sensor: float = 0.0, lag: float = 0.0):
    """(Data, the linear part 4/(s^2 + 0.8 s + 4), truth) of :func:`_oscillator_clean`'s
    record plus an output offset and the noise."""
    u = _input(n, seed, wmax=4.0, amp=amp)
    t = np.arange(n) * DT
    y = _noisy(_oscillator_clean(n, seed, k2, k3, amp, sensor=sensor, lag=lag) + offset,
               noise, seed)
    data = from_arrays(u, y, t=t, intersample="foh", source=source)
    return data, {"num": [4.0], "den": [1.0, 0.8, 4.0]}, truth


def oscillator(n: int = 3000, seed: int = 3, noise: float = 0.01, k2: float = 1.5,
               k3: float = 3.0, offset: float = 0.1, amp: float = 2.0):
    """y'' + 0.8 y' + 4 y + k2 y^2 + k3 y^3 = 4 u(t) (u linear between samples), y + offset."""
    truth = {"quadratic_stiffness": {"k2": k2}, "cubic_stiffness": {"k3": k3},
             "offset": {"output": offset}}
    return _spring_record(n, seed, noise, amp, k2, k3, offset, "oscillator", truth)


def cubic_sensor(n: int = 3000, seed: int = 4, noise: float = 0.01, k3: float = 3.0,
                 pole: float = 6.0, offset: float = 0.1, amp: float = 2.0):
    """A hardening spring read through a first-order sensor, plus an output offset (three
    states: solve_ivp, interval by interval): ``p'' + 0.8 p' + 4 p + k3 p^3 = 4 u(t)``,
    ``y' = pole (p - y)``, measured ``y + offset``."""
    truth = {"cubic_stiffness": {"k3": k3}, "sensor_lag": {"pole": pole},
             "offset": {"output": offset}}
    return _spring_record(n, seed, noise, amp, 0.0, k3, offset, "cubic+sensor lag+offset",
                          truth, sensor=pole)


def springs_lag(n: int = 3000, seed: int = 6, noise: float = 0.01, k2: float = 1.5,
                k3: float = 3.0, pole: float = 5.0, amp: float = 2.0):
    """An asymmetric spring (quadratic and cubic stiffness) driven through a first-order
    actuator (three states: solve_ivp, interval by interval): ``w' = pole (u - w)``,
    ``y'' + 0.8 y' + 4 y + k2 y^2 + k3 y^3 = 4 w``."""
    truth = {"quadratic_stiffness": {"k2": k2}, "cubic_stiffness": {"k3": k3},
             "lag": {"pole": pole}}
    return _spring_record(n, seed, noise, amp, k2, k3, 0.0, "quadratic+cubic+actuator lag",
                          truth, lag=pole)


def cubic_backlash(n: int = 2000, seed: int = 4, noise: float = 0.01, k3: float = 2.0,
                   width: float = 0.15, amp: float = 1.5):
    """A gear with play driving a hardening spring: ``v = play(u, width)`` (held samples: the
    play of a held drive is exact at them), ``y'' + 0.8 y' + 4 y + k3 y^3 = 4 v(t)``; ZOH,
    solve_ivp interval by interval."""
    u = _input(n, seed, wmax=4.0, amp=amp)
    t = np.arange(n) * DT
    v = np.empty(n)
    last = 0.0
    for k in range(n):  # the play written out (not morbench's)
        last = min(max(last, u[k] - width), u[k] + width)
        v[k] = last
    y = np.zeros(n)
    x = np.zeros(2)
    for k in range(n - 1):
        sol = solve_ivp(lambda tt, z, vk=v[k]: [z[1], 4.0 * vk - 0.8 * z[1] - 4.0 * z[0]
                                                 - k3 * z[0] ** 3],
                        (t[k], t[k + 1]), x, method="DOP853", rtol=1e-10, atol=1e-12)
        x = sol.y[:, -1]
        y[k + 1] = x[0]
    y = _noisy(y, noise, seed) if noise else y
    data = from_arrays(u, y, t=t, intersample="zoh", source="cubic+backlash")
    return data, {"num": [4.0], "den": [1.0, 0.8, 4.0]}, {"cubic_stiffness": {"k3": k3},
                                                          "backlash": {"width": width}}


def true_ceiling_db(make, **kwargs: Any) -> float:
    """The true noise ceiling of the record ``make(**kwargs)``: the SER of the true model on
    the noisy record, ``20 log10(||y|| / ||y - y_clean||)`` (``y_clean``: the same generator
    with ``noise=0``; the noise is seeded, so it is exactly what was added)."""
    noisy = make(**kwargs)[0].y[:, 0]
    clean = make(**{**kwargs, "noise": 0.0})[0].y[:, 0]
    return ser_db(noisy, noisy - clean)


CASES = {"delay + offset": delay_offset, "saturation + sensor lag": saturation_lag,
         "oscillator: quadratic + cubic stiffness + offset": oscillator,
         "cubic stiffness + sensor lag + offset": cubic_sensor,
         "quadratic + cubic stiffness + actuator lag": springs_lag,
         "cubic stiffness + backlash": cubic_backlash}


#: what a record's truth line needs said
NOTES = {"saturation + sensor lag": "A sensor lag on a linear plant gives the same output as "
         "an actuator lag behind the saturation (linear parts commute), so the truth is the "
         "catalogue's `lag`; `sensor_lag` applies only beside a restoring force, where the two "
         "differ (the cubic stiffness + sensor lag record below)."}


def _fmt(v: Any) -> str:
    return "n/a" if v is None else f"{v:.4g}"


def write_iterate(path: str | Path, figures: str | Path | None = None) -> Path:
    """Run ``diagnose --iterate`` on every case above; the markdown table goes to ``path`` (one
    row per step: the effect added, its parameters against the truth, SER against the noise
    ceiling, what stopped the loop), the figures of the oscillator into ``figures``."""
    from .iterate import iterate
    from .iterate_plots import iterate_figures

    lines = ["# diagnose --iterate on records with several hidden effects", "",
             "<!-- generated by `morbench results` (morbench.diagnosis.iterate_cases); do not "
             "edit -->", "",
             "Each record is made by scipy (lsim, solve_ivp), not by morbench's simulator, with "
             "1 % white noise (seeded); the loop starts from the true linear part. Parameters "
             "are the final model's (all refitted jointly), +/- the standard error of the step "
             "that added them (a step the backward check dropped shows its own values). The true "
             "noise ceiling is the SER of the true model on the "
             "noisy record (the noise is seeded: exactly what was added); the estimated one is "
             "`compare`'s (`morbench.diagnosis.compare.noise_floor`). (Run times are in "
             "`benchmarks/test_bench_diagnose.py`; the table "
             "carries none, so the same command writes the same bytes.)", ""]
    for name, make in CASES.items():
        data, model, truth = make()
        true = true_ceiling_db(make)
        res = iterate(data, model)
        final = {e["kind"]: e["params"] for e in res["model"]["effects"]}
        lines += [f"## {name}", "",
                  f"{data.n} samples, dt = {data.dt:g} s, truth: " + ", ".join(
                      f"{k} ({', '.join(f'{p} = {v:g}' for p, v in ps.items())})"
                      for k, ps in truth.items()) + "."
                  + (f" {NOTES[name]}" if name in NOTES else ""), "",
                  "| step | added | parameters (final model) | truth | SER dB | noise ceiling dB "
                  "(estimated) | true ceiling dB | note |", "|---|---|---|---|---|---|---|---|",
                  f"| 0 | (as given) | | | {_fmt(res['start']['ser_db'])} | "
                  f"{_fmt(res['start']['noise_ceiling_db'])} | {_fmt(true)} | |"]
        for s in res["steps"]:
            k = s["kind"]
            gone = k not in final  # dropped by the backward check: the step's own values
            shown = s["params"] if gone else final.get(k, {})
            par = ", ".join(f"{p} = {_fmt(shown.get(p))}"
                            + (f" +/- {s['uncertainty'][p]:.2g}" if s["uncertainty"].get(p)
                               else "")
                            for p in truth.get(k, shown))
            tr = ", ".join(f"{p} = {v:g}" for p, v in truth.get(k, {}).items()) or "(none)"
            lines.append(f"| {s['step']} | {k} | {par} | {tr} | {_fmt(s['ser_db'])} | "
                         f"{_fmt(s['noise_ceiling_db'])} | {_fmt(true)} | "
                         f"{s.get('tentative', '')}"
                         f"{'dropped by the backward check' if gone else ''} |")
        end = res.get("final") or (res["steps"][-1] if res["steps"] else res["start"])
        lines += ["", f"Stopped: {res['stop_reason']}", "",
                  f"Ends at SER {end['ser_db']:.2f} dB: {end['ser_db'] - true:+.2f} dB from the "
                  f"true noise ceiling {true:.2f} dB (the SER of the true model on this noisy "
                  f"record; the must-show asks within 1 dB); the estimated ceiling "
                  f"{_fmt(end['noise_ceiling_db'])} dB is {end['noise_ceiling_db'] - true:+.2f} "
                  "dB from the true one.", ""]
        for pr in res.get("pruned", []):
            again = f" (after ranking again, round {pr['round']})" if pr.get("round", 1) > 1 \
                else ""
            lines.append(f"- backward check{again}, {pr['kind']}: {pr['reason']}")
        if res.get("final"):
            lines.append(f"- final model after the backward check: {res['final']['model']}; "
                         f"SER {_fmt(res['final']['ser_db'])} dB, noise ceiling "
                         f"{_fmt(res['final']['noise_ceiling_db'])} dB")
        lines.append("")
        if figures is not None and name.startswith("oscillator"):
            figs = iterate_figures(res, figures)
            lines += [f"![{p.stem}](figures/{p.name})" for p in figs] + [""]
    p = Path(path)
    p.write_text("\n".join(lines), encoding="utf-8")
    return p
