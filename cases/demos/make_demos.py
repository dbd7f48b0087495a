"""Generate the diagnosis demo datasets (fixed seeds): ``python cases/demos/make_demos.py``.

Each demo is ``NAME.csv`` (columns t,u,y), ``NAME.model.json`` (the model a user would start
from: the published physics without the hidden effect) and an entry of ``index.json`` naming the
hidden effect.  Every demo is simulated exactly (:mod:`morbench.diagnosis.simulate`, Duffing
included) twice: with the input held between samples (``NAME.csv``, a digital command; the file
declares ``# intersample: zoh``) and linear between samples (``foh/NAME.csv``, a sampled smooth
signal; ``# intersample: foh``), same input, same noise.  Noise is white, scaled to a percentage
of the noise-free output's standard deviation.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from scipy import signal

from morbench.diagnosis.model import model_from_spec
from morbench.diagnosis.simulate import duffing

HERE = Path(__file__).parent
HOLDS = {"zoh": HERE, "foh": HERE / "foh"}

# Shen 1993 appendix A (A.3, A.4): F-18 longitudinal, den s^2 + 0.5095 s + 0.3579
F18_DEN = [1.0, 0.5095, 0.3579]
F18_Q = [-1.5358, -0.2435]   # pitch rate q / tail deflection
F18_ALPHA = [-0.0520, -1.4860]  # angle of attack alpha / tail deflection
# Denery 1971 eq. 6.3: C-8 short period, q'' + 2.276 q' + 2.558 q = -1.913 de' - 1.82 de
C8_NUM, C8_DEN = [-1.913, -1.82], [1.0, 2.276, 2.558]


def multisine(n, dt, w1, w2, rng, lines=40):
    t = np.arange(n) * dt
    w = np.geomspace(w1, w2, lines)
    ph = rng.uniform(0, 2 * np.pi, lines)
    u = np.sin(np.outer(t, w) + ph).sum(axis=1)
    return u / np.std(u)


def filtered_noise(n, dt, wc, rng, order=4):
    b, a = signal.butter(order, wc * dt / np.pi)
    u = signal.lfilter(b, a, rng.standard_normal(n + 200))[200:]
    return u / np.std(u)


def doublets(n, dt, width, gap, rng, amp=1.0):
    u = np.zeros(n)
    k = int(1.0 / dt)
    while k < n:
        wk = max(1, int(width * rng.uniform(0.7, 1.3) / dt))
        s = rng.choice([-1.0, 1.0]) * amp
        u[k:k + wk] = s
        u[k + wk:k + 2 * wk] = -s
        k += 2 * wk + int(gap * rng.uniform(0.6, 1.4) / dt)
    return u


def noisy(y, pct, rng):
    return y + pct / 100 * np.std(y) * rng.standard_normal(y.size)


def linear(spec, u, dt, x0=None, hold="zoh"):
    m = model_from_spec(spec)
    y, Ob = m.simulate(u, dt, hold)
    y = y[:, 0]
    if x0 is not None:
        y = y + Ob @ np.asarray(x0, dtype=float)
    return y


def build(hold="zoh"):
    demos = {}
    here = HOLDS[hold]
    here.mkdir(exist_ok=True)

    def save(name, t, u, y, model, meta):
        np.savetxt(here / f"{name}.csv", np.column_stack([t, u, y]), delimiter=",",
                   header=f"t,u,y\n# intersample: {hold}", comments="", fmt="%.6g")
        (here / f"{name}.model.json").write_text(json.dumps(model, indent=2) + "\n")
        demos[name] = {**meta, "intersample": hold}

    def linear_h(spec, u, dt, x0=None):
        return linear(spec, u, dt, x0, hold)

    # 1. F-18 pitch rate with a hidden first-order actuator (cf. Shen eq. 5.30: stick -> tail)
    rng = np.random.default_rng(601)
    dt, n = 0.05, 4000
    u = multisine(n, dt, 0.05, 8.0, rng)
    y = linear_h({"num": F18_Q, "den": F18_DEN,
                "effects": [{"kind": "lag", "params": {"pole": 4.0}}]}, u, dt, [0.0, 0.2, -0.1])
    save("f18_actuator", np.arange(n) * dt, u, noisy(y, 3, rng), {"num": F18_Q, "den": F18_DEN},
         {"hidden": "lag", "truth": {"pole": 4.0}, "noise_percent": 3, "input": "multisine",
          "title": "F-18 pitch rate q/delta_h (Shen app. A) behind a hidden actuator, "
                   "pole 4 rad/s"})

    # 2. F-18 angle of attack with a hidden transport delay
    rng = np.random.default_rng(602)
    dt, n = 0.02, 4000
    u = filtered_noise(n, dt, 12.0, rng)
    y = linear_h({"num": F18_Q, "den": F18_DEN,
                "effects": [{"kind": "delay", "params": {"tau": 0.15}}]}, u, dt)
    save("f18_delay", np.arange(n) * dt, u, noisy(y, 1, rng), {"num": F18_Q, "den": F18_DEN},
         {"hidden": "delay", "truth": {"tau": 0.15}, "noise_percent": 1,
          "input": "filtered noise",
          "title": "F-18 pitch rate q/delta_h (Shen app. A) with a hidden 0.15 s transport delay"})

    # 3. C-8 short period (Denery eq. 6.3) with unmodelled initial state and trim bias
    rng = np.random.default_rng(603)
    dt, n = 0.02, 1500
    u = doublets(n, dt, 0.6, 2.0, rng, amp=0.05)
    y = linear_h({"num": C8_NUM, "den": C8_DEN,
                "effects": [{"kind": "offset", "params": {"input": 0.012}}]}, u, dt, [0.02, -0.05])
    save("c8_trim", np.arange(n) * dt, u, noisy(y, 2, rng), {"num": C8_NUM, "den": C8_DEN},
         {"hidden": "offset", "truth": {"input": 0.012}, "noise_percent": 2, "input": "doublets",
          "title": "C-8 short period (Denery eq. 6.3): initial state and elevator trim bias"})

    # 4. Duffing oscillator: y'' + 0.4 y' + 4 y + 3 y^3 = 4 u
    rng = np.random.default_rng(604)
    dt, n = 0.02, 4000
    u = 1.2 * filtered_noise(n, dt, 4.0, rng)
    y = duffing(0.4, 4.0, 4.0, 3.0, u, dt, hold=hold)
    save("duffing", np.arange(n) * dt, u, noisy(y, 2, rng), {"num": [4.0], "den": [1.0, 0.4, 4.0]},
         {"hidden": "cubic_stiffness", "truth": {"k3": 3.0}, "noise_percent": 2,
          "input": "filtered noise",
          "title": "Duffing oscillator (hardening spring k3 = 3) and its linear model"})

    # 5. A plant with a hidden lightly damped structural mode (parallel, 9 rad/s, zeta 0.02)
    rng = np.random.default_rng(605)
    dt, n = 0.02, 4000
    u = multisine(n, dt, 0.2, 25.0, rng, lines=60)
    base = {"num": [10.0], "den": [1.0, 2.0, 10.0]}
    mode = {"omega": 9.0, "zeta": 0.02, "r1": 0.4, "r0": 0.0}
    y = linear_h({**base, "effects": [{"kind": "resonance", "params": mode}]}, u, dt)
    save("structural_mode", np.arange(n) * dt, u, noisy(y, 5, rng), base,
         {"hidden": "resonance", "truth": {"omega": 9.0, "zeta": 0.02}, "noise_percent": 5,
          "input": "multisine",
          "title": "Second-order plant with a hidden structural mode at 9 rad/s"})

    # 6. Clean: the model is right, only noise
    rng = np.random.default_rng(606)
    dt, n = 0.05, 3000
    u = doublets(n, dt, 1.0, 1.0, rng) + 0.3 * filtered_noise(n, dt, 3.0, rng)
    spec = {"num": [0.5, 2.0], "den": [1.0, 1.2, 1.0]}
    y = linear_h(spec, u, dt, [0.1, 0.0])
    save("clean", np.arange(n) * dt, u, noisy(y, 5, rng), spec,
         {"hidden": None, "truth": {}, "noise_percent": 5, "input": "doublets + filtered noise",
          "title": "Clean data: the model is right, 5 % white noise"})

    # 7. An actuator that saturates (F-18 pitch channel, commands beyond +/- 0.8)
    rng = np.random.default_rng(607)
    dt, n = 0.05, 3000
    u = 0.8 * filtered_noise(n, dt, 2.0, rng)
    y = linear_h({"num": F18_Q, "den": F18_DEN,
                "effects": [{"kind": "saturation", "params": {"level": 0.8}}]}, u, dt)
    save("f18_saturation", np.arange(n) * dt, u, noisy(y, 2, rng), {"num": F18_Q, "den": F18_DEN},
         {"hidden": "saturation", "truth": {"level": 0.8}, "noise_percent": 2,
          "input": "filtered noise",
          "title": "F-18 pitch rate with a tail actuator saturating at +/- 0.8"})

    index = {"default": "f18_actuator", "demos": demos}
    (here / "index.json").write_text(json.dumps(index, indent=2) + "\n")
    return index


if __name__ == "__main__":
    for h in HOLDS:
        idx = build(h)
        print(f"wrote ({h})", ", ".join(idx["demos"]))
