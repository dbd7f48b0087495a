"""Denery's C-8 short-period studies (NASA TN D-6468 section 6.1), rebuilt on simulated data.

* :func:`six_runs` — section 6.1.1, figures 5-6: the truth is eq. 6.3
  (q'' + 2.276 q' + 2.558 q = -1.913 de' - 1.82 de), coloured noise (variance 0.005 rad^2/s^2,
  correlation time 0.2 s) added to and subtracted from the pitch rate, three sequences -> six
  runs; equation error iterated (its bias), then output error from the averaged equation-error
  estimate (the bias removed), and the combined algorithm per run.
* :func:`input_readings` — section 6.1.3, figure 13: the same record identified with the input
  read as u(t_j), the average, u(t_j + dt) by the transition matrix method.
* :func:`maneuvers` — section 6.1.4, figures 14-16: eight maneuvers with small random initial
  states and trim-elevator biases, identified three ways (x0 and bias assumed zero; x0
  estimated; x0 and bias estimated): per-maneuver estimates, mean and mean squared error across
  maneuvers, response M.S.E. (6.13), non-convergence counted.
* :func:`effect_scatter` — the same question for any set of records of one system: for each
  candidate effect, how much estimating it reduces the parameter scatter across records and the
  residual (library code, :mod:`morbench.identification.scatter`, re-exported here; ``morbench
  scatter`` runs it).

The printed input histories are figures the OCR text does not keep, so the inputs here are our
choice (a smoothed doublet, docs/denery.md); all laws and seeds are stated in the tables.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy.integrate import solve_ivp

from morbench.core.canonical import denery_structure
from morbench.identification.quasilin import fit
from morbench.identification.scatter import effect_scatter, relative_scatter

__all__ = [
    "C8", "c8_record", "doublet", "effect_scatter", "gauss_markov", "input_readings",
    "maneuvers", "relative_scatter", "six_runs",
]

#: eq. 6.3 in the canonical form (6.1): F = [[f11, 1], [f21, 0]], G = [g11, g21], H = [1, 0]
C8 = {"F": np.array([[-2.276, 1.0], [-2.558, 0.0]]), "G": np.array([[-1.913], [-1.82]]),
      "H": np.array([[1.0, 0.0]])}
#: Denery's parameter names for q/de = (b1 s + b0) / (s^2 - a1 s - a0) (figures 11-16)
DENERY_NAMES = ("b1", "b0", "a1", "a0")
TRUTH_DENERY = np.array([-1.913, -1.82, -2.276, -2.558])
STRUCTURE = denery_structure((1 + 1,))
DT = 0.05  # the flight records' sample interval (section 6.1.3)


def _smoothstep(x: np.ndarray) -> np.ndarray:
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


def doublet(t: np.ndarray, amplitude: float = 0.1, start: float = 0.5, width: float = 1.0,
            rise: float = 0.2) -> np.ndarray:
    """A doublet-type elevator deflection with smooth (C^1) edges of ``rise`` seconds."""
    t = np.asarray(t, dtype=float)
    e = [start, start + width, start + 2 * width]
    return amplitude * (_smoothstep((t - e[0]) / rise) - 2 * _smoothstep((t - e[1]) / rise)
                        + _smoothstep((t - e[2]) / rise))


def c8_record(T: float, *, amplitude: float = 0.1, x0=(0.0, 0.0), bias: float = 0.0,
              dt: float = DT, starts=(0.5,)) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Noise-free sampled pitch rate of eq. 6.3 for continuous doublets starting at ``starts``
    (+ a trim bias), integrated by an adaptive solver (``solve_ivp``, rtol 1e-10): flight-like
    continuous data.  Returns (t, u, q) with u the measured deflection (without the bias)."""
    t = np.arange(0.0, T + dt / 2, dt)
    F, G = C8["F"], C8["G"][:, 0]

    def du(tt):
        return sum(doublet(tt, amplitude, s0) for s0 in starts)

    def rhs(tt, x):
        return F @ x + G * (du(np.array([tt]))[0] + bias)

    sol = solve_ivp(rhs, (0.0, t[-1]), np.asarray(x0, dtype=float), t_eval=t, rtol=1e-10,
                    atol=1e-12, max_step=0.05)
    return t, du(t), sol.y[0]


def gauss_markov(n: int, dt: float, variance: float, tau: float,
                 rng: np.random.Generator) -> np.ndarray:
    """Stationary first-order Gauss-Markov noise (exponential autocorrelation, time ``tau``)."""
    a = np.exp(-dt / tau)
    e = rng.standard_normal(n) * np.sqrt(variance * (1 - a * a))
    out = np.empty(n)
    out[0] = rng.standard_normal() * np.sqrt(variance)
    for k in range(1, n):
        out[k] = a * out[k - 1] + e[k]
    return out


def _denery_params(res) -> np.ndarray:
    F, G = res.model.F, res.model.G
    return np.array([G[0, 0], G[1, 0], F[0, 0], F[1, 0]])


def _history_params(res) -> list[np.ndarray]:
    """Denery-named parameters after each iteration (free vector: f11, f21, g11, g21, ...)."""
    return [np.array([h["params"][2], h["params"][3], h["params"][0], h["params"][1]])
            for h in res.history]


@dataclass
class SixRuns:
    iterations: pd.DataFrame  # figure 5/6 pattern: averaged estimates per iteration and method
    runs: pd.DataFrame        # per run final estimates of EE, OE and combined
    montecarlo: pd.DataFrame  # mean and standard error over many noise pairs


def six_runs(*, seed: int = 15, T: float = 20.0, amplitude: float = 2.0,
             variance: float = 0.005, tau: float = 0.2, ee_iterations: int = 6,
             oe_iterations: int = 6, mc_pairs: int = 20) -> SixRuns:
    """Section 6.1.1 (figures 5-6) and a Monte Carlo over ``mc_pairs`` noise pairs."""
    t, u, q = c8_record(T, amplitude=amplitude, starts=(0.5, 10.5))
    rng = np.random.default_rng(seed)
    noises = [gauss_markov(t.size, DT, variance, tau, rng) for _ in range(3)]
    ys = [q + s * nz for nz in noises for s in (1.0, -1.0)]
    ee_hist, ee_final = [], []
    for y in ys:
        r = fit(DT, u, y, STRUCTURE, schedule="equation-error", max_iter=ee_iterations,
                tol=0.0)
        ee_hist.append(_history_params(r))
        ee_final.append(_denery_params(r))
    mean_ee = np.mean(ee_final, axis=0)
    start = _model_from_denery(mean_ee)
    oe_hist, oe_final, cb_final = [], [], []
    for y in ys:
        r = fit(DT, u, y, STRUCTURE, schedule="output-error", start=start,
                max_iter=oe_iterations, tol=0.0)
        oe_hist.append(_history_params(r))
        oe_final.append(_denery_params(r))
        c = fit(DT, u, y, STRUCTURE, schedule="combined", switch=2)
        cb_final.append(_denery_params(c))
    rows = []
    nominal = _history_params_nominal()
    rows.append({"method": "equation error", "iteration": 0, **dict(zip(DENERY_NAMES, nominal,
                                                                          strict=True))})
    for k in range(ee_iterations):
        avg = np.mean([h[min(k, len(h) - 1)] for h in ee_hist], axis=0)
        rows.append({"method": "equation error", "iteration": k + 1,
                     **dict(zip(DENERY_NAMES, avg, strict=True))})
    rows.append({"method": "output error (from EE mean)", "iteration": 0,
                 **dict(zip(DENERY_NAMES, mean_ee, strict=True))})
    for k in range(oe_iterations):
        avg = np.mean([h[min(k, len(h) - 1)] for h in oe_hist], axis=0)
        rows.append({"method": "output error (from EE mean)", "iteration": k + 1,
                     **dict(zip(DENERY_NAMES, avg, strict=True))})
    rows.append({"method": "truth (eq. 6.3)", "iteration": None,
                 **dict(zip(DENERY_NAMES, TRUTH_DENERY, strict=True))})
    iters = pd.DataFrame(rows)
    run_rows = []
    for i, (e, o, c) in enumerate(zip(ee_final, oe_final, cb_final, strict=True)):
        for meth, v in (("equation error", e), ("output error", o), ("combined", c)):
            run_rows.append({"run": i + 1, "noise": f"{'+' if i % 2 == 0 else '-'}seq{i // 2 + 1}",
                             "method": meth, **dict(zip(DENERY_NAMES, v, strict=True))})
    mc_rows = []
    rng2 = np.random.default_rng(seed + 1)
    acc: dict[str, list[np.ndarray]] = {"equation error": [], "combined": []}
    for _ in range(mc_pairs):
        nz = gauss_markov(t.size, DT, variance, tau, rng2)
        for s in (1.0, -1.0):
            y = q + s * nz
            e = fit(DT, u, y, STRUCTURE, schedule="equation-error", max_iter=ee_iterations,
                    tol=0.0)
            c = fit(DT, u, y, STRUCTURE, schedule="combined", switch=2)
            acc["equation error"].append(_denery_params(e))
            if c.converged:
                acc["combined"].append(_denery_params(c))
    for meth, vals in acc.items():
        v = np.array(vals)
        mean, se = v.mean(axis=0), v.std(axis=0, ddof=1) / np.sqrt(len(v))
        for j, name in enumerate(DENERY_NAMES):
            mc_rows.append({"method": meth, "param": name, "truth": TRUTH_DENERY[j],
                            "mean": mean[j], "bias": mean[j] - TRUTH_DENERY[j],
                            "std_error": se[j], "bias/std_error": (mean[j] - TRUTH_DENERY[j])
                            / se[j], "runs": len(v)})
    return SixRuns(iters, pd.DataFrame(run_rows), pd.DataFrame(mc_rows))


def _history_params_nominal() -> np.ndarray:
    from morbench.identification.quasilin import nominal_model

    m = nominal_model(STRUCTURE, 1)
    return np.array([m.G[0, 0], m.G[1, 0], m.F[0, 0], m.F[1, 0]])


def _model_from_denery(v: np.ndarray):
    from morbench.identification.quasilin import StateModel

    return StateModel(np.array([[v[2], 1.0], [v[3], 0.0]]), np.array([[v[0]], [v[1]]]),
                      np.array([[1.0, 0.0]]), np.zeros(2), np.zeros(1))


def input_readings(*, T: float = 8.0, amplitude: float = 2.0) -> pd.DataFrame:
    """Figure 13: the noise-free continuous record read three ways (combined algorithm)."""
    t, u, q = c8_record(T, amplitude=amplitude)
    rows = []
    labels = {"zoh": "u(t_j)", "average": "(u(t_j) + u(t_j + dt)) / 2", "next": "u(t_j + dt)"}
    for reading, label in labels.items():
        r = fit(DT, u, q, STRUCTURE, schedule="combined", reading=reading)
        v = _denery_params(r)
        rows.append({"u_bar(t_j) read as": label, **dict(zip(DENERY_NAMES, v, strict=True)),
                     "converged": r.converged})
    rows.append({"u_bar(t_j) read as": "truth (eq. 6.3)",
                 **dict(zip(DENERY_NAMES, TRUTH_DENERY, strict=True)), "converged": None})
    return pd.DataFrame(rows)


#: the laws the eight maneuvers are drawn from (section 6.1.4 gives none; these match the
#: sizes of the estimates printed in figures 15-16)
MANEUVER_LAWS = {"x1(0)": 0.002, "x2(0)": 0.02, "bias": 0.005, "noise": 0.003}
WAYS = {
    "x0 and bias assumed zero (fig. 14)": {},
    "x0 estimated (fig. 15)": {"estimate_x0": True},
    "x0 and bias estimated (fig. 16)": {"estimate_x0": True, "estimate_bias": True},
}


def maneuver_records(n: int = 8, *, seed: int = 614, T: float = 4.0, amplitude: float = 0.05,
                     laws: dict[str, float] | None = None):
    """``n`` maneuvers: x0 ~ N(0, diag(sx1^2, sx2^2)), bias ~ N(0, sb^2) rad, white output noise
    N(0, sn^2); returns a list of (t, u, y, x0, bias)."""
    laws = dict(MANEUVER_LAWS if laws is None else laws)
    rng = np.random.default_rng(seed)
    recs = []
    for _ in range(n):
        x0 = rng.standard_normal(2) * [laws["x1(0)"], laws["x2(0)"]]
        b = float(rng.standard_normal() * laws["bias"])
        t, u, q = c8_record(T, amplitude=amplitude, x0=x0, bias=b)
        y = q + rng.standard_normal(t.size) * laws["noise"]
        recs.append((t, u, y, x0, b))
    return recs


def maneuvers(n: int = 8, *, seed: int = 614, sets: int = 5) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Figures 14-16 on one set of ``n`` maneuvers, and the scatter over ``sets`` such sets.

    Returns ``(table, summary)``: the per-maneuver table (estimates, mean, M.S.E. across the
    converged maneuvers, response M.S.E. per maneuver) and, over the sets, the median across
    sets of each way's parameter M.S.E. and the non-convergence count.
    """
    recs = maneuver_records(n, seed=seed)
    rows = []
    for way, opts in WAYS.items():
        ests, mses, conv, extra = _identify_set(recs, opts)
        ok = np.array(conv)
        good = np.array(ests)[ok]
        mean = good.mean(axis=0)
        mse = ((good - mean) ** 2).mean(axis=0)
        for j, name in enumerate(DENERY_NAMES):
            row = {"way": way, "parameter": name}
            row |= {f"m{i + 1}": (ests[i][j] if conv[i] else np.nan) for i in range(n)}
            row |= {"mean": mean[j], "M.S.E. parameters": mse[j], "truth": TRUTH_DENERY[j]}
            rows.append(row)
        for label, vals in extra.items():
            row = {"way": way, "parameter": label}
            row |= {f"m{i + 1}": vals[i] for i in range(n)}
            rows.append(row)
        row = {"way": way, "parameter": "M.S.E. response (rad/s)^2"}
        row |= {f"m{i + 1}": (mses[i] if conv[i] else "did not converge") for i in range(n)}
        rows.append(row)
    table = pd.DataFrame(rows)
    summ = []
    for way, opts in WAYS.items():
        per_set, nonconv = [], 0
        for s in range(sets):
            rs = maneuver_records(n, seed=seed + 1 + s)
            ests, _, conv, _ = _identify_set(rs, opts)
            ok = np.array(conv)
            nonconv += int((~ok).sum())
            g = np.array(ests)[ok]
            per_set.append(((g - g.mean(axis=0)) ** 2).mean(axis=0))
        med = np.median(per_set, axis=0)
        summ.append({"way": way, **{f"M.S.E. {nm}": med[j] for j, nm in enumerate(DENERY_NAMES)},
                     "non-converged": nonconv, "maneuvers": sets * n})
    return table, pd.DataFrame(summ)


def _identify_set(recs, opts):
    ests, mses, conv = [], [], []
    extra: dict[str, list[float]] = {}
    for _t, u, y, x0, b in recs:
        r = fit(DT, u, y, STRUCTURE, schedule="combined", switch=2, max_iter=25, tol=1e-8,
                **opts)
        ests.append(_denery_params(r))
        mses.append(float(r.residual_mse[0]))
        conv.append(bool(r.converged))
        if opts.get("estimate_x0"):
            extra.setdefault("x1(0)", []).append(float(r.model.x0[0]))
            extra.setdefault("x2(0)", []).append(float(r.model.x0[1]))
            extra.setdefault("true x1(0)", []).append(float(x0[0]))
            extra.setdefault("true x2(0)", []).append(float(x0[1]))
        if opts.get("estimate_bias"):
            extra.setdefault("BIAS (rad)", []).append(float(r.model.bias[0]))
            extra.setdefault("true bias (rad)", []).append(float(b))
    return ests, mses, conv, extra
