"""The F-18 identification cases (Shen 1993, ch. 5, App. A-B): load, synthesize, simulate.

A case is a TOML file in ``cases/f18/`` (format in ``docs/f18.md``) plus a CSV of the
synthesized inputs and the noise-free outputs, written once by :func:`write_case_data`
(``python -m morbench.identification.f18.case``) so every run reads the same samples.

The flight inputs are not in the sources.  The synthesized pilot stick ``eta(t)`` is a sum of
3-2-1-1 sequences and doublets (``[kind, start, unit width, relative amplitude]`` in the case)
whose steps have raised-cosine edges of ``ramp`` seconds; each control surface deflection is
``eta`` filtered by the actuator model (5.30).  ``eta`` is analytic, so the actuator and the
aircraft are simulated on a grid ``oversample`` times finer than 50 Hz (linear interpolation
between the fine samples, error ``O((h/oversample)^2)``) and then sampled at 50 Hz.  The input
amplitudes are fixed by the noise-to-signal ratios the thesis prints at its NASA noise level
(``target_nsr``, §5.2.4 and §5.3.4).
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import control as ct
import numpy as np
import pandas as pd
from scipy import signal

from morbench.core.errors import MorbenchError

__all__ = ["F18Case", "load_case", "case_names", "pilot_stick", "write_case_data", "DEG"]

DEG = math.pi / 180.0
_FILES = {"f18-longitudinal": "f18_longitudinal.toml", "f18-lateral": "f18_lateral.toml"}


def _case_dir() -> Path:
    return Path(str(resources.files("morbench_cases"))) / "f18"


def case_names() -> list[str]:
    """The F-18 case names."""
    return list(_FILES)


@dataclass(frozen=True)
class F18Case:
    """One F-18 case: the true model, the experiment settings and the stored data."""

    name: str
    path: Path
    spec: dict[str, Any]

    @property
    def inputs(self) -> list[str]:
        return list(self.spec["system"]["inputs"])

    @property
    def outputs(self) -> list[str]:
        return list(self.spec["system"]["outputs"])

    @property
    def experiment(self) -> dict[str, Any]:
        return self.spec["experiment"]

    @property
    def noise(self) -> dict[str, Any]:
        return self.spec["noise"]

    def state_space(self) -> ct.StateSpace:
        """The NASA state-space model (A.1 / B.1), every state measured."""
        A = np.array(self.spec["system"]["A"], dtype=float)
        B = np.array(self.spec["system"]["B"], dtype=float)
        return ct.ss(A, B, np.eye(A.shape[0]), np.zeros((A.shape[0], B.shape[1])))

    def published_den(self) -> np.ndarray:
        """The printed common denominator (A.3 / B.3), descending, monic."""
        return np.array(self.spec["published"]["den"], dtype=float)

    def published_num(self, outputs: list[str] | None = None) -> np.ndarray:
        """Printed numerators (A.4 / B.4-B.5), shape (p, m, nb + 1), descending."""
        num = np.array(self.spec["published"]["num"], dtype=float)
        idx = [self.outputs.index(o) for o in (outputs or self.outputs)]
        return num[idx]

    def published_tf(self, outputs: list[str] | None = None) -> ct.TransferFunction:
        """The printed model (A.2 / B.2) as a p x m transfer function with one denominator."""
        num, den = self.published_num(outputs), self.published_den()
        return ct.tf([[list(np.trim_zeros(r, "f")) or [0.0] for r in row] for row in num],
                     [[list(den)] * num.shape[1]] * num.shape[0])

    def published_theta(self, outputs: list[str] | None = None) -> np.ndarray:
        """Printed parameters in the thesis' table order: numerators (descending) then den[1:]."""
        return np.concatenate([self.published_num(outputs).reshape(-1), self.published_den()[1:]])

    def data(self) -> pd.DataFrame:
        """The stored synthesized inputs and noise-free outputs (columns t, inputs, outputs)."""
        f = self.path.parent / self.experiment["data"]
        if not f.exists():
            raise MorbenchError(f"case data {f} is missing; run `python -m morbench.f18.case` to "
                                "write it.")
        return pd.read_csv(f)

    def arrays(self, inputs: list[str] | None = None, outputs: list[str] | None = None
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(t, U, Y)`` of the stored noise-free data for the chosen channels (default all).

        A channel the case does not have, or one named twice, is refused.
        """
        df = self.data()
        chosen = []
        for what, names, have in (("input", inputs, self.inputs),
                                  ("output", outputs, self.outputs)):
            names = list(have if names is None else names)
            bad = [n for n in names if n not in have]
            if bad:
                raise MorbenchError(f"case {self.name} has no {what} {', '.join(bad)}; its "
                                    f"{what}s are {', '.join(have)} ({len(have)} at most).")
            dup = sorted({n for n in names if names.count(n) > 1})
            if dup:
                raise MorbenchError(f"{what} {', '.join(dup)} named twice; name each once.")
            if not names:
                raise MorbenchError(f"choose at least one {what} of case {self.name}.")
            chosen.append(names)
        return (df["t"].to_numpy(), df[chosen[0]].to_numpy(), df[chosen[1]].to_numpy())

    def unit_sigma(self, outputs: list[str] | None = None) -> np.ndarray:
        """Noise standard deviations at NNSR = 100 % in model units (rad, rad/s)."""
        s = self.noise["unit_sigma_deg"]
        return np.array([s[o] * DEG for o in (outputs or self.outputs)])


def load_case(name: str) -> F18Case:
    """Load an F-18 case by name (``f18-longitudinal``, ``f18-lateral``)."""
    if name not in _FILES:
        raise MorbenchError(f"unknown F-18 case {name!r}; the cases are {', '.join(_FILES)}.")
    path = _case_dir() / _FILES[name]
    spec = tomllib.loads(path.read_text(encoding="utf-8"))
    return F18Case(name=name, path=path, spec=spec)


# --------------------------------------------------------------------------- input synthesis

_SEQUENCES = {"3211": (3, -2, 1, -1), "doublet": (1, -1), "step": (1,)}


def _smooth_step(t: np.ndarray, t0: float, ramp: float) -> np.ndarray:
    """0 before ``t0``, 1 after ``t0 + ramp``, raised-cosine in between (C^1)."""
    x = np.clip((t - t0) / ramp, 0.0, 1.0)
    return 0.5 - 0.5 * np.cos(np.pi * x)


def pilot_stick(t: np.ndarray, pulses: list[list[Any]], ramp: float) -> np.ndarray:
    """The pilot stick ``eta(t)``: 3-2-1-1 / doublet sequences with smoothed edges.

    ``pulses`` entries are ``[kind, start, unit width, amplitude]``; a 3-2-1-1 of unit width
    ``w`` is ``+a`` for ``3w``, ``-a`` for ``2w``, ``+a`` for ``w``, ``-a`` for ``w``.
    """
    eta = np.zeros_like(t, dtype=float)
    for kind, start, width, amp in pulses:
        if kind not in _SEQUENCES:
            raise MorbenchError(f"unknown pulse kind {kind!r}; use one of {', '.join(_SEQUENCES)}.")
        level, tk = 0.0, float(start)
        for seg in _SEQUENCES[kind]:
            new = float(amp) * math.copysign(1.0, seg)
            eta += (new - level) * _smooth_step(t, tk, ramp)
            level, tk = new, tk + abs(seg) * float(width)
        eta += (0.0 - level) * _smooth_step(t, tk, ramp)
    return eta


def _simulate_tf_rows(num: np.ndarray, den: np.ndarray, t: np.ndarray, U: np.ndarray
                      ) -> np.ndarray:
    """Zero-state outputs of ``y_k = sum_j num[k, j] / den u_j`` (linear interpolation of U)."""
    out = []
    for k in range(num.shape[0]):
        yk = np.zeros(t.size)
        for j in range(num.shape[1]):
            b = np.trim_zeros(num[k, j], "f")
            if b.size:
                yk += signal.lsim((b, den), U[:, j], t)[1]
        out.append(yk)
    return np.stack(out, axis=1)


def _fine_signals(case: F18Case, scale: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    spec, ex = case.spec["input"], case.experiment
    N, fs, q = int(ex["samples"]), float(ex["fs"]), int(spec["oversample"])
    tf_ = np.arange((N - 1) * q + 1) / (fs * q)
    pulses = spec["pulses"]
    if not isinstance(pulses, dict):
        pulses = {case.inputs[0]: pulses}
    an, ad = np.array(spec["actuator_num"]), np.array(spec["actuator_den"])
    E = np.stack([pilot_stick(tf_, pulses[name], spec["ramp"]) for name in case.inputs],
                 axis=1) * scale
    D = np.stack([signal.lsim((an, ad), E[:, j], tf_)[1] for j in range(len(case.inputs))],
                 axis=1)
    Y = _simulate_tf_rows(case.published_num(), case.published_den(), tf_, D)
    return tf_[::q], D[::q], Y[::q], E[::q]


def _amplitudes(case: F18Case) -> np.ndarray:
    """Input scales giving the case's ``target_nsr`` at NNSR 100 % (log least squares)."""
    m = len(case.inputs)
    target = case.spec["input"]["target_nsr"]
    names = list(target)
    sig = dict(zip(case.outputs, case.unit_sigma(), strict=True))
    N = int(case.experiment["samples"])
    # the outputs per unit scale of each input (superposition): Ys[j] is (N, p)
    Ys = []
    for j in range(m):
        e = np.zeros(m)
        e[j] = 1.0
        Ys.append(_fine_signals(case, e)[2])
    cols = [case.outputs.index(o) for o in names]
    want = np.log([math.sqrt(N) * sig[o] / target[o] for o in names])

    def fit(ratios: np.ndarray) -> tuple[float, np.ndarray]:
        a = np.concatenate([[1.0], ratios])
        Y = sum(aj * Yj for aj, Yj in zip(a, Ys, strict=True))
        got = np.log(np.linalg.norm(Y[:, cols], axis=0))
        s = float(np.mean(want - got))  # best common log scale
        r = want - got - s
        return float(r @ r), a * math.exp(s)

    if m == 1:
        return fit(np.zeros(0))[1]
    if m != 2:
        raise MorbenchError("amplitude fit is implemented for one or two inputs.")
    # log-ratio grid for the second input (both signs), least squares in log NSR
    grid = np.concatenate([np.geomspace(1e-2, 1e2, 801), -np.geomspace(1e-2, 1e2, 801)])
    best = min(grid, key=lambda g: fit(np.array([g]))[0])
    return fit(np.array([best]))[1]


def write_case_data(name: str, out_dir: Path | None = None) -> Path:
    """Synthesize the case's inputs, simulate the printed model, write the CSV; returns its path."""
    case = load_case(name)
    a = _amplitudes(case)
    t, D, Y, E = _fine_signals(case, a)
    df = pd.DataFrame({"t": t})
    for j, n in enumerate(case.inputs):
        df[n] = D[:, j]
    for k, n in enumerate(case.outputs):
        df[n] = Y[:, k]
    for j, n in enumerate(case.inputs):  # the (scaled) pilot stick before the actuator
        df[f"eta_{n}"] = E[:, j]
    f = (out_dir or case.path.parent) / case.experiment["data"]
    df.to_csv(f, index=False, float_format="%.12e")
    return f


def nsr_at_unit_noise(case: F18Case) -> dict[str, float]:
    """NSR ``||n|| / ||y||`` per output at NNSR = 100 % (expected noise norm ``sqrt(N) sigma``)."""
    df = case.data()
    N = len(df)
    return {o: float(math.sqrt(N) * s / np.linalg.norm(df[o]))
            for o, s in zip(case.outputs, case.unit_sigma(), strict=True)}


if __name__ == "__main__":  # pragma: no cover - data generation
    for nm in case_names():
        print(write_case_data(nm))
        print(nsr_at_unit_noise(load_case(nm)))
