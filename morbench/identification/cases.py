"""Identification cases: one TOML file per experiment (the identification bench's
:mod:`morbench.cases`).

The built-in cases live in ``cases/ident/`` (installed as ``morbench_cases/ident``); more folders
can be added with the environment variable ``MORBENCH_IDENT_CASES`` (paths separated by
``os.pathsep``).  A case file describes the experiment, not a method::

    name = "shen24-x0zero"             # unique name (lower case, digits, '-')
    title = "..."
    source = "Shen 1993, section 2.4.1, Tables 2.2-2.5"

    [model]                            # the true continuous-time system, EITHER
    den = [1, 3, 8]                    #   a common denominator (descending powers) and
    num = [5]                          #   SISO: one numerator; MIMO: num = [[n11, n12], [n21, n22]]
                                       #   (p lists of m numerators, each descending)
    # OR a state space (MIMO plants printed that way; the identified denominator is det(sI - A)):
    # A = [[...]], B = [[...]], C = [[...]], D = [[...]]
    order = 2                          # optional; default: degree of den / number of states
                                       # (refused below the number of distinct poles)
    unstable = false                   # true: accept an unstable truth (a short record of an
                                       # unstable plant, e.g. the F-18 lateral spiral root)
    num_degree = 0                     # numerator degree the identifiers are asked for
                                       # (default: order - 1)

    [input]                            # one table (SISO, or the same law for every input) or
    law = "quadratic_chirp"            # [[input]], one table per input channel (MIMO)
    amplitude = 1.0                    # see INPUT_LAWS for each law's parameters
    rate = 0.2                         # u = amplitude * sin(rate * t^2)
    # law = "csv": file = "u.csv" (relative to the case file), column = "u"; the samples are
    # the input at the sampling instants (length n_samples)

    [sampling]
    fs = 25.6                          # Hz (or dt = ... in s)
    n_samples = 256                    # N; the record length is T = N dt (w0 = 2 pi / T)
    simulation = "exact"               # how the noise-free output is made: "exact" (the
                                       # input law integrated in continuous time, DOP853,
                                       # rtol 1e-11), "zoh" or "foh" (scipy lsim of the samples)

    [initial_state]                    # X0, in the realization named below
    law = "zero"                       # "zero" | "normal" (mean, std) | "uniform" (low, high)
    std = 0.1                          # scalars or one value per state
    realization = "controllable"       # MATLAB tf2ss: A = [-a_{n-1} .. -a_0; I 0], B = e1
                                       # (per input channel for MIMO); "given" for [model] A..D

    [noise]                            # additive output noise, per output
    kind = "white"                     # or "coloured": filter = {num = [...], den = [...]}
                                       # (discrete, in z^-1), unit-variance white input
    nsr = [12.7, 25.7, 51.5]           # levels in % (eq. 2.124: ||n||_2 / ||y0||_2), OR
    # sigma = [0.05, 0.1]              # absolute per-sample std
    # per output: nsr = [[12.7, 5.0], [25.7, 10.0]] (a list per level, one value per output)
    scale = "fixed"                    # k = NSR ||y0|| / sqrt(N) with y0 the X0 = 0 output (the
                                       # same k in every run); "per-run": ||n|| = NSR ||y|| of
                                       # each run's noise-free output

    [monte_carlo]
    runs = 200
    seed = 0

    [identifiers.awls]                 # optional per-identifier settings of the source
    fb = 0.4                           # (what the thesis used); `morbench identify --settings
                                       # source` applies them, the default runs the defaults

    [[printed]]                        # results to reproduce, one table row per level
    method = "awls"                    # the source's method name
    identifier = "awls"                # the identifier that reproduces it ("oe" for PEM)
    table = "2.5"
    settings = "source"                # which settings the printed row belongs to
    nsr = 12.7
    mean = {a0 = 7.994, a1 = 2.990, b0 = 4.986}
    var = {a0 = 0.0125, a1 = 0.0045, b0 = 0.0098}
    [printed_norms]                    # optional: printed ||y0||_2 and ||e||_2 per level
    y = 6.472
    e = {"12.7" = 0.822}

Parameters are named as in :mod:`morbench.identifiers` (``a0, a1, ..., b0, ...``; MIMO:
``b0_y1u1, ...``).  :func:`load` checks everything once and names the key at fault.
"""

from __future__ import annotations

import math
import os
import re
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cache
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from morbench.core.errors import MorbenchError, UnknownNameError

from .caseschema import check_fields

__all__ = [
    "INPUT_LAWS", "IdentCase", "InputLaw", "NoiseLaw", "InitialStateLaw", "PrintedRow",
    "STUDIES", "all_cases", "get", "load", "load_study", "names",
]

#: Input laws and their parameters (defaults in brackets):
#:
#: * ``quadratic_chirp``: ``amplitude * sin(rate * t^2 + phase)`` [1, 0.2, 0] (Shen §2.4:
#:   ``sin(t^2 / 5)``);
#: * ``multisine``: ``sum_k amps[k] sin(2 pi freqs[k] t + phases[k])`` (freqs in Hz);
#: * ``step``: ``amplitude`` from ``t0`` on [1, 0];
#: * ``prbs``: a seeded random binary level ``+-amplitude`` held for ``hold`` seconds
#:   [1, 10 dt] (``seed`` [0]; the same sequence in every run);
#: * ``csv``: the samples of column ``column`` of ``file`` (relative to the case file).
INPUT_LAWS: dict[str, dict[str, Any]] = {
    "quadratic_chirp": {"amplitude": 1.0, "rate": 0.2, "phase": 0.0},
    "multisine": {"freqs": None, "amps": None, "phases": None},
    "step": {"amplitude": 1.0, "t0": 0.0},
    "prbs": {"amplitude": 1.0, "hold": None, "seed": 0},
    "csv": {"file": None, "column": "u"},
}
_NAME = re.compile(r"^[a-z0-9][a-z0-9-]*$")


@dataclass(frozen=True)
class InputLaw:
    """One input channel: a named law (:data:`INPUT_LAWS`) and its parameters."""

    law: str
    params: dict[str, Any]
    samples: np.ndarray | None = None  # law "csv": the samples read from the file

    @property
    def analytic(self) -> bool:
        """Whether the law can be evaluated between samples (needed by ``simulation="exact"``)."""
        return self.law in ("quadratic_chirp", "multisine", "step")


@dataclass(frozen=True)
class InitialStateLaw:
    """``X0`` per run: ``law`` in {"zero", "normal", "uniform"}; ``params`` mean/std or low/high
    (scalars or per state); ``realization`` the coordinates X0 is drawn in."""

    law: str = "zero"
    params: dict[str, Any] = field(default_factory=dict)
    realization: str = "controllable"

    @property
    def random(self) -> bool:
        return self.law != "zero"


@dataclass(frozen=True)
class NoiseLaw:
    """Additive output noise.

    Attributes
    ----------
    kind : "white" or "coloured"
    levels : (L, p) array, one row per level, one value per output
    measure : "nsr" (percent, eq. 2.124) or "sigma" (absolute per-sample std)
    scale : "fixed" (k from the X0 = 0 output, the same in every run) or "per-run"
    filter_num, filter_den : the colouring filter in z^-1 (``(1,), (1,)`` for white)
    """

    kind: str
    levels: np.ndarray
    measure: str
    scale: str = "fixed"
    filter_num: tuple[float, ...] = (1.0,)
    filter_den: tuple[float, ...] = (1.0,)

    @property
    def labels(self) -> list[float]:
        """One number per level for tables: the first output's NSR (or sigma)."""
        return [float(v) for v in self.levels[:, 0]]


@dataclass(frozen=True)
class PrintedRow:
    """A printed Monte Carlo row (mean and variance per parameter) to reproduce."""

    method: str
    identifier: str
    table: str
    level: float
    mean: dict[str, float]
    var: dict[str, float]
    settings: str = "source"


@dataclass(frozen=True)
class IdentCase:
    """One identification experiment, checked (see the module docstring for the file format).

    ``den`` is the true common denominator (descending, monic), ``num`` a (p, m) nested list of
    descending numerators, or ``ss = (A, B, C, D)`` when the case gives a state space.
    """

    name: str
    title: str
    source: str
    den: np.ndarray
    num: list[list[np.ndarray]]
    order: int
    num_degree: int
    inputs: list[InputLaw]
    fs: float
    n_samples: int
    simulation: str
    initial_state: InitialStateLaw
    noise: NoiseLaw
    runs: int
    seed: int
    identifier_settings: dict[str, dict[str, Any]]
    printed: list[PrintedRow]
    printed_norms: dict[str, Any]
    path: Path | None = None
    ss: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None = None

    @property
    def n_inputs(self) -> int:
        return len(self.inputs)

    @property
    def n_outputs(self) -> int:
        return len(self.num)

    @property
    def siso(self) -> bool:
        return self.n_inputs == 1 and self.n_outputs == 1

    @property
    def dt(self) -> float:
        return 1.0 / self.fs

    @property
    def record_length(self) -> float:
        """``T = N dt`` (the thesis' convention, w0 = 2 pi / T)."""
        return self.n_samples / self.fs

    @property
    def param_names(self) -> list[str]:
        """Names of ``theta`` (:mod:`morbench.identifiers` convention)."""
        a = [f"a{i}" for i in range(self.order)]
        if self.siso:
            return a + [f"b{i}" for i in range(self.num_degree + 1)]
        return a + [
            f"b{k}_y{i + 1}u{j + 1}"
            for i in range(self.n_outputs)
            for j in range(self.n_inputs)
            for k in range(self.num_degree + 1)
        ]

    @property
    def theta(self) -> np.ndarray:
        """The true parameter vector (denominator monic, numerators padded to num_degree)."""
        a = self.den[1:][::-1]
        bs = []
        for row in self.num:
            for nm in row:
                asc = nm[::-1]
                b = np.zeros(self.num_degree + 1)
                b[: asc.size] = asc[: self.num_degree + 1]
                bs.append(b)
        return np.concatenate([a, *bs])

    def model(self) -> Any:
        """The true system as a ``control.TransferFunction`` (p x m)."""
        import control as ct

        return ct.tf([[list(n) for n in row] for row in self.num],
                     [[list(self.den)] * self.n_inputs for _ in range(self.n_outputs)])

    def settings_for(self, identifier: str) -> dict[str, Any]:
        """The source's settings of ``identifier`` (``{}`` when the case has none)."""
        return dict(self.identifier_settings.get(identifier, {}))


# ----------------------------------------------------------------------------- checking


def _err(where: str, msg: str) -> MorbenchError:
    return MorbenchError(f"identification case {where}: {msg}")


def _poly(v: Any, where: str, key: str) -> np.ndarray:
    try:
        a = np.asarray(v, dtype=float)
    except (TypeError, ValueError):
        raise _err(where, f"{key} must be a list of numbers, got {v!r}") from None
    if a.ndim != 1 or a.size == 0 or not np.all(np.isfinite(a)):
        raise _err(where, f"{key} must be a non-empty list of finite numbers, got {v!r}")
    return a


def _matrix(v: Any, where: str, key: str) -> np.ndarray:
    try:
        a = np.atleast_2d(np.asarray(v, dtype=float))
    except (TypeError, ValueError):
        raise _err(where, f"{key} must be a list of rows of numbers") from None
    if a.ndim != 2 or not np.all(np.isfinite(a)):
        raise _err(where, f"{key} must be a matrix of finite numbers")
    return a


def _known(tab: Mapping[str, Any], allowed: set[str], where: str, section: str) -> None:
    bad = sorted(set(tab) - allowed)
    if bad:
        raise _err(where, f"[{section}] has unknown key(s) {', '.join(bad)}; "
                          f"known: {', '.join(sorted(allowed))}")


def _model(raw: Mapping[str, Any], where: str) -> tuple:
    _known(raw, {"den", "num", "A", "B", "C", "D", "order", "num_degree", "note", "unstable"},
           where, "model")
    ss = None
    if "A" in raw:
        A, B, C = (_matrix(raw.get(k), where, f"model.{k}") for k in "ABC")
        n = A.shape[0]
        if A.shape != (n, n) or B.shape[0] != n or C.shape[1] != n:
            raise _err(where, f"model A {A.shape}, B {B.shape}, C {C.shape} do not conform")
        D = _matrix(raw["D"], where, "model.D") if "D" in raw else np.zeros(
            (C.shape[0], B.shape[1]))
        if D.shape != (C.shape[0], B.shape[1]):
            raise _err(where, f"model.D must be {C.shape[0]} x {B.shape[1]}")
        den = np.poly(A)
        num = []
        for i in range(C.shape[0]):
            row = []
            for j in range(B.shape[1]):
                # numerator over the common denominator det(sI - A): C adj(sI - A) B + D det
                nij = _common_numerator(A, B[:, j], C[i], float(D[i, j]))
                row.append(nij)
            num.append(row)
        ss = (A, B, C, D)
    else:
        if "den" not in raw or "num" not in raw:
            raise _err(where, "[model] needs den and num (or a state space A, B, C, D)")
        den = _poly(raw["den"], where, "model.den")
        if den[0] == 0:
            raise _err(where, "model.den has a zero leading coefficient")
        rawnum = raw["num"]
        if rawnum and all(isinstance(x, (int, float)) for x in rawnum):
            rawnum = [[rawnum]]
        if not (isinstance(rawnum, list) and rawnum and all(isinstance(r, list) and r
                                                            for r in rawnum)):
            raise _err(where, "model.num must be a list of numbers (SISO) or a list of rows "
                              "of numerators (MIMO: p rows of m lists)")
        num = [[_poly(nm, where, "model.num") / den[0] for nm in row] for row in rawnum]
        if len({len(r) for r in num}) != 1:
            raise _err(where, "model.num rows must all have the same number of inputs")
        den = den / den[0]
    n = den.size - 1
    order = int(raw.get("order", n))
    distinct = _distinct_poles(den)
    if order < distinct:  # one common denominator must hold every channel's distinct poles
        raise _err(where, f"model.order = {order} is below the {distinct} distinct poles of the "
                          f"true system; a common denominator needs order >= {distinct}")
    if order != n:
        raise _err(where, f"model.order = {order} but the denominator has degree {n}")
    if n < 1:
        raise _err(where, "the model needs a denominator of degree >= 1")
    # an unstable truth only when the case says so (the F-18 lateral spiral root, Shen B.3):
    # its record is short against the unstable time constant
    if np.any(np.real(np.roots(den)) >= 0) and raw.get("unstable") is not True:
        raise _err(where, "the true model is unstable; give a stable system (or unstable = true "
                          "in [model] when the experiment really is of an unstable plant)")
    deg = max(np.trim_zeros(nm, "f").size - 1 for row in num for nm in row)
    nd = raw.get("num_degree", n - 1)
    if isinstance(nd, bool) or not isinstance(nd, int) or not 0 <= nd <= n:
        raise _err(where, f"model.num_degree must be an integer in 0..{n}, got {nd!r}")
    if deg > nd:
        raise _err(where, f"a true numerator has degree {deg} > model.num_degree {nd}")
    return den, num, order, nd, ss


def _distinct_poles(den: np.ndarray, rtol: float = 1e-6) -> int:
    """The number of distinct roots of ``den`` (roots within ``rtol`` of their size merged)."""
    r = np.roots(den)
    out: list[complex] = []
    for z in r:
        if all(abs(z - w) > rtol * max(1.0, abs(w)) for w in out):
            out.append(complex(z))
    return len(out)


def _common_numerator(A: np.ndarray, b: np.ndarray, c: np.ndarray, d: float) -> np.ndarray:
    """Descending numerator of ``c (sI - A)^-1 b + d`` over ``det(sI - A)`` (Leverrier)."""
    n = A.shape[0]
    coeffs = np.poly(A)
    # adj(sI - A) = sum_k s^(n-1-k) N_k, N_0 = I, N_k = A N_{k-1} + a_k I
    Nk = np.eye(n)
    out = np.zeros(n + 1)
    out[0] = d
    for k in range(1, n + 1):
        out[k] = c @ Nk @ b + d * coeffs[k]
        Nk = A @ Nk + coeffs[k] * np.eye(n)
    return np.trim_zeros(out, "f") if np.any(out) else np.array([0.0])


def _inputs(raw: Any, n_inputs: int, where: str, base: Path | None, n_samples: int) -> list:
    tables = raw if isinstance(raw, list) else [raw] * n_inputs
    if not tables or len(tables) != n_inputs:
        raise _err(where, f"the model has {n_inputs} input(s) but {len(tables)} [[input]] "
                          "table(s) are given")
    out = []
    for tab in tables:
        if not isinstance(tab, Mapping) or "law" not in tab:
            raise _err(where, "[input] needs law = one of " + ", ".join(INPUT_LAWS))
        law = tab["law"]
        if law not in INPUT_LAWS:
            raise _err(where, f"unknown input law {law!r}; use one of {', '.join(INPUT_LAWS)}")
        _known(tab, {"law", *INPUT_LAWS[law]}, where, "input")
        params = {**INPUT_LAWS[law], **{k: v for k, v in tab.items() if k != "law"}}
        samples = None
        if law == "multisine":
            f = params["freqs"]
            if not isinstance(f, list) or not f:
                raise _err(where, "multisine needs freqs = [Hz, ...]")
            params["amps"] = params["amps"] or [1.0] * len(f)
            params["phases"] = params["phases"] or [0.0] * len(f)
            if not len(params["amps"]) == len(params["phases"]) == len(f):
                raise _err(where, "multisine freqs, amps and phases must have equal lengths")
        if law == "csv":
            if not params["file"]:
                raise _err(where, "input law csv needs file = 'name.csv' (beside the case)")
            p = Path(params["file"])
            if not p.is_absolute():
                p = (base or Path(".")) / p
            if not p.is_file():
                raise _err(where, f"input file {p} not found")
            samples = _csv_column(p, params["column"], where)
            if samples.size != n_samples or not np.all(np.isfinite(samples)):
                raise _err(where, f"input file {p}: {samples.size} finite samples needed "
                                  f"{n_samples}")
        out.append(InputLaw(law, params, samples))
    return out


def _csv_column(p: Path, column: str, where: str) -> np.ndarray:
    """Column ``column`` of the CSV file ``p`` as floats, or one line saying why not."""
    import pandas as pd

    try:
        df = pd.read_csv(p)
    except (UnicodeDecodeError, ValueError, pd.errors.ParserError, OSError) as e:
        first = str(e).splitlines()[0] if str(e) else type(e).__name__
        raise _err(where, f"input file {p} is not a readable CSV table ({first}); give a "
                          "text file with a header line and one number per row") from None
    if column not in df.columns:
        raise _err(where, f"input file {p} has no column {column!r}")
    try:
        return df[column].to_numpy(dtype=float)
    except (TypeError, ValueError):
        raise _err(where, f"input file {p}: column {column!r} holds a value that is not a "
                          "number") from None


def _levels(raw: Mapping[str, Any], p: int, where: str) -> tuple[np.ndarray, str]:
    if ("nsr" in raw) == ("sigma" in raw):
        raise _err(where, "[noise] needs exactly one of nsr (percent) or sigma (absolute)")
    measure = "nsr" if "nsr" in raw else "sigma"
    vals = raw[measure]
    if not isinstance(vals, list) or not vals:
        raise _err(where, f"noise.{measure} must be a non-empty list of levels")
    rows = []
    for v in vals:
        row = list(v) if isinstance(v, list) else [v] * p
        if len(row) != p:
            raise _err(where, f"noise.{measure}: a level lists {len(row)} values for {p} outputs")
        try:
            row = [float(x) for x in row]
        except (TypeError, ValueError):
            raise _err(where, f"noise.{measure} levels must be numbers, got {v!r}") from None
        if not all(math.isfinite(x) and x >= 0 for x in row):
            raise _err(where, f"noise.{measure} levels must be finite and >= 0, got {v!r}")
        rows.append(row)
    return np.array(rows), measure


def _printed(raw: Any, names_: list[str], where: str) -> list[PrintedRow]:
    out = []
    for row in raw or []:
        _known(row, {"method", "identifier", "table", "nsr", "sigma", "mean", "var",
                     "settings"}, where, "printed")
        for k in ("mean", "var"):
            bad = sorted(set(row.get(k, {})) - set(names_))
            if bad:
                raise _err(where, f"printed {k} names unknown parameter(s) {bad}; "
                                  f"the parameters are {names_}")
        level = row.get("nsr", row.get("sigma"))
        if level is None:
            raise _err(where, "a [[printed]] row needs nsr (or sigma): the level it belongs to")
        out.append(PrintedRow(
            method=str(row.get("method", row.get("identifier", "?"))),
            identifier=str(row.get("identifier", row.get("method", "?"))),
            table=str(row.get("table", "")), level=float(level),
            mean={k: float(v) for k, v in row.get("mean", {}).items()},
            var={k: float(v) for k, v in row.get("var", {}).items()},
            settings=str(row.get("settings", "source")),
        ))
    return out


def load(path: str | Path) -> IdentCase:
    """Read and check one identification case file (format: the module docstring)."""
    path = Path(path)
    where = f"{path.name}"
    try:
        raw = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, tomllib.TOMLDecodeError) as e:
        raise _err(where, f"cannot read it ({e})") from None
    return from_dict(raw, path=path)


def from_dict(raw: Mapping[str, Any], path: Path | None = None) -> IdentCase:
    """Check a case given as a dict (the parsed TOML); see the module docstring."""
    where = path.name if path is not None else str(raw.get("name", "?"))
    check_fields(raw, where)  # every field's type, shape and range (caseschema.SCHEMA)
    _known(raw, {"name", "title", "source", "model", "input", "sampling", "initial_state",
                 "noise", "monte_carlo", "identifiers", "printed", "printed_norms", "note"},
           where, "top level")
    name = raw.get("name")
    if not isinstance(name, str) or not _NAME.match(name):
        raise _err(where, f"name must be lower-case letters, digits and '-', got {name!r}")
    if "model" not in raw:
        raise _err(where, "missing [model]")
    den, num, order, nd, ss = _model(raw["model"], where)
    p, m = len(num), len(num[0])
    smp = raw.get("sampling", {})
    _known(smp, {"fs", "dt", "n_samples", "simulation"}, where, "sampling")
    if ("fs" in smp) == ("dt" in smp):
        raise _err(where, "[sampling] needs exactly one of fs (Hz) or dt (s)")
    fs = float(smp["fs"]) if "fs" in smp else 1.0 / float(smp["dt"])
    N = smp.get("n_samples")
    if not (math.isfinite(fs) and fs > 0):
        raise _err(where, f"sampling.fs must be positive, got {fs}")
    if isinstance(N, bool) or not isinstance(N, int) or N < 16:
        raise _err(where, f"sampling.n_samples must be an integer >= 16, got {N!r}")
    simulation = smp.get("simulation", "exact")
    if simulation not in ("exact", "zoh", "foh"):
        raise _err(where, f"sampling.simulation must be exact, zoh or foh, got {simulation!r}")
    base = path.parent if path is not None else None
    if "input" not in raw:
        raise _err(where, "missing [input]")
    inputs = _inputs(raw["input"], m, where, base, N)
    if simulation == "exact" and not all(i.analytic for i in inputs):
        raise _err(where, "simulation = 'exact' needs an analytic input law; use zoh or foh "
                          "for prbs and csv inputs")
    x0 = raw.get("initial_state", {"law": "zero"})
    _known(x0, {"law", "mean", "std", "low", "high", "realization"}, where, "initial_state")
    law = x0.get("law", "zero")
    if law not in ("zero", "normal", "uniform"):
        raise _err(where, f"initial_state.law must be zero, normal or uniform, got {law!r}")
    realization = x0.get("realization", "given" if ss is not None else "controllable")
    if realization not in ("controllable", "given") or (realization == "given" and ss is None):
        raise _err(where, "initial_state.realization must be 'controllable' (or 'given' with "
                          "a state-space [model])")
    x0law = InitialStateLaw(law, {k: v for k, v in x0.items() if k not in ("law",
                                                                           "realization")},
                            realization)
    nz = raw.get("noise")
    if nz is None:
        raise _err(where, "missing [noise]")
    _known(nz, {"kind", "nsr", "sigma", "scale", "filter"}, where, "noise")
    kind = nz.get("kind", "white")
    if kind not in ("white", "coloured", "colored"):
        raise _err(where, f"noise.kind must be white or coloured, got {kind!r}")
    levels, measure = _levels(nz, p, where)
    if measure == "nsr" and np.any(levels > 1000):
        raise _err(where, "noise.nsr levels are percentages; a level above 1000 % is a typo")
    fnum, fden = (1.0,), (1.0,)
    if kind != "white":
        flt = nz.get("filter")
        if not isinstance(flt, Mapping) or "num" not in flt:
            raise _err(where, "coloured noise needs filter = {num = [...], den = [...]} (in z^-1)")
        fnum = tuple(_poly(flt["num"], where, "noise.filter.num"))
        fden = tuple(_poly(flt.get("den", [1.0]), where, "noise.filter.den"))
        if fden[0] == 0 or np.any(np.abs(np.roots(fden)) >= 1):
            raise _err(where, "noise.filter.den must be a stable polynomial in z^-1")
        if fnum[0] == 0 or np.any(np.abs(np.roots(fnum)) >= 1):
            raise _err(where, "noise.filter.num must be minimum phase (its inverse whitens)")
    scale = nz.get("scale", "fixed")
    if scale not in ("fixed", "per-run"):
        raise _err(where, f"noise.scale must be fixed or per-run, got {scale!r}")
    noise = NoiseLaw("white" if kind == "white" else "coloured", levels, measure, scale,
                     fnum, fden)
    mc = raw.get("monte_carlo", {})
    _known(mc, {"runs", "seed"}, where, "monte_carlo")
    runs, seed = mc.get("runs", 100), mc.get("seed", 0)
    if isinstance(runs, bool) or not isinstance(runs, int) or runs < 2:
        raise _err(where, f"monte_carlo.runs must be an integer >= 2, got {runs!r}")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise _err(where, f"monte_carlo.seed must be a non-negative integer, got {seed!r}")
    ids = raw.get("identifiers", {})
    if not isinstance(ids, Mapping) or not all(isinstance(v, Mapping) for v in ids.values()):
        raise _err(where, "[identifiers.NAME] tables hold one identifier's settings each")
    case = IdentCase(
        name=name, title=str(raw.get("title", name)), source=str(raw.get("source", "")),
        den=den, num=num, order=order, num_degree=nd, inputs=inputs, fs=fs, n_samples=N,
        simulation=simulation, initial_state=x0law, noise=noise, runs=runs, seed=seed,
        identifier_settings={k: dict(v) for k, v in ids.items()},
        printed=[], printed_norms=dict(raw.get("printed_norms", {})), path=path, ss=ss,
    )
    object.__setattr__(case, "printed", _printed(raw.get("printed"), case.param_names, where))
    return case


# ----------------------------------------------------------------------------- registry


def _folders() -> list[Path]:
    out = [Path(str(resources.files("morbench_cases"))) / "ident"]
    extra = os.environ.get("MORBENCH_IDENT_CASES", "")
    out += [Path(p) for p in extra.split(os.pathsep) if p]
    return out


@cache
def _registry(key: tuple[str, ...]) -> dict[str, Path]:
    reg: dict[str, Path] = {}
    for folder in map(Path, key):
        if not folder.is_dir():
            continue
        for f in sorted(folder.glob("*.toml")):
            try:
                nm = tomllib.loads(f.read_text(encoding="utf-8")).get("name", f.stem)
            except (OSError, tomllib.TOMLDecodeError) as e:
                raise MorbenchError(f"identification case {f}: cannot read it ({e})") from None
            if nm in reg:
                raise MorbenchError(f"identification case name {nm!r} is used by {reg[nm]} "
                                    f"and {f}; rename one")
            reg[nm] = f
    return reg


def names() -> list[str]:
    """Names of the identification cases found (built-in and MORBENCH_IDENT_CASES)."""
    return sorted(_registry(tuple(map(str, _folders()))))


def get(name: str | IdentCase) -> IdentCase:
    """An identification case by name (a file path is also accepted)."""
    if isinstance(name, IdentCase):
        return name
    reg = _registry(tuple(map(str, _folders())))
    if name in reg:
        return load(reg[name])
    if str(name).endswith(".toml") and Path(name).is_file():
        return load(name)
    raise UnknownNameError(f"unknown identification case '{name}'; the cases are "
                           f"{', '.join(sorted(reg)) or '(none)'}")


def all_cases() -> list[IdentCase]:
    """Every identification case, by name."""
    return [get(n) for n in names()]


#: The study files of Denery's and Passeri's own experiments (``cases/ident/denery``,
#: ``cases/ident/passeri``: sub-folders, so the registry above does not read them as cases).
#: Their format is the study's (truth, laws, seeds, printed figures; docs/denery.md,
#: docs/passeri.md); the same experiments as benchmark cases are c8, c8-maneuvers, f105b-long,
#: f105b-lat above.
STUDIES = {"c8": "denery/c8_study.toml", "f105b-long": "passeri/f105b_long.toml",
           "f105b-lat": "passeri/f105b_lat.toml"}


def load_study(name: str) -> dict[str, Any]:
    """The parsed TOML of study ``name`` (:data:`STUDIES`)."""
    if name not in STUDIES:
        raise UnknownNameError(f"unknown identification case '{name}'; the studies are "
                               f"{', '.join(sorted(STUDIES))}")
    f = _folders()[0].joinpath(*STUDIES[name].split("/"))
    try:
        return tomllib.loads(f.read_text(encoding="utf-8"))
    except (OSError, tomllib.TOMLDecodeError) as e:
        raise _err(f.name, f"cannot read it ({e})") from None
