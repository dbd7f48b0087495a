"""Benchmark cases given by matrix files: the SLICOT model-reduction collection and the like.

A matrix case is one TOML file (the built-in ones in ``cases/slicot/<name>.toml``) that points
at a matrix file in the shared data folder (``$MORBENCH_SHARED_DATA/mor``, else
``../shared/data/mor`` beside the repository; :func:`morbench.core.paths.shared_data_dir`)::

    name = "cdplayer"
    title = "CD player swing arm and lens actuator"
    source = "Chahlaoui and Van Dooren 2002 (SLICOT Working Note 2002-2)"
    file = "cdplayer.mat"       # MATLAB file (scipy.io.loadmat): fields A, B, C, E, D
    # or one Matrix Market file (scipy.io.mmread) per matrix:
    # [files]
    # A = "x_A.mtx"
    # B = "x_B.mtx"
    states = 120
    inputs = 2
    outputs = 2
    output = "C"                # or "B^T": y = B^T x (the MNA circuits carry no C)
    descriptor = false          # true: the file carries E (E x' = A x + B u)
    references = ["hsv", "w", "mag"]   # what the file carries to check against
    orders = [5, 10, 20]        # reduction orders to benchmark
    horizon = 15.0              # optional, s: the time horizon of a time-domain reducer
    default_band = "full"
    [bands]
    full = [0.1, 1e6]           # rad/s
    dominant = [5.0, 500.0]

Conventions of the collection's reference data (checked in tests/test_slicot_collection.py,
docs/slicot.md): ``w`` in rad/s; ``mag`` the absolute value (not dB) of each entry of the
transfer matrix, one column per output-input pair, column-major (``mag[:, i + p j] =
|H_ij(j w)|``); ``hsv`` the Hankel singular values, largest first.  ``D`` is zero unless the
file holds one.  A missing file is one :class:`MorbenchError` naming the path and
``MORBENCH_SHARED_DATA``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cache
from importlib import resources
from pathlib import Path
from typing import Any

import control as ct
import numpy as np
import scipy.io as sio
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from morbench.core.bands import Band
from morbench.core.errors import MorbenchError, UnknownNameError
from morbench.core.paths import DATA_ENV, shared_data_dir
from morbench.reduction.cases import read_case_toml, require_key

__all__ = ["MatrixCase", "MatrixPlant", "all_matrix_cases", "data_folder", "get_matrix_case",
           "load_matrix_case", "matrix_case_names"]

#: the fields a matrix file may carry as reference data
REFERENCES = ("hsv", "w", "mag")
_OUTPUTS = ("C", "B^T")
#: largest standard plant whose frequency response is computed dense (TB05AD)
DENSE_STATES = 2000


def data_folder() -> Path:
    """The folder of the matrix files: ``<shared data>/mor``."""
    return shared_data_dir() / "mor"


@dataclass(frozen=True, eq=False)
class MatrixPlant:
    """The matrices of one file: ``E x' = A x + B u``, ``y = C x + D u`` (``E`` None for the
    identity), sparse where the file stores them sparse, with the file's reference data."""

    A: Any
    B: Any
    C: Any
    D: np.ndarray
    E: Any = None
    references: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def nstates(self) -> int:
        return int(self.A.shape[0])

    @property
    def ninputs(self) -> int:
        return int(self.B.shape[1])

    @property
    def noutputs(self) -> int:
        return int(self.C.shape[0])

    def dense(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(A, B, C, D)`` as dense float arrays; refused for a descriptor plant (``E`` given):
        a singular ``E`` (a DAE) has no standard state-space form."""
        if self.E is not None:
            raise MorbenchError(
                f"this plant is a descriptor system ({self.nstates} states, E != I); it has "
                "no dense (A, B, C, D) form here: use its frequency response or a method for "
                "descriptor plants"
            )
        return tuple(_dense(m) for m in (self.A, self.B, self.C, self.D))  # type: ignore

    def statespace(self) -> ct.StateSpace:
        """The plant as a dense python-control system (:meth:`dense`)."""
        return ct.ss(*self.dense())

    def frequency_response(self, w: np.ndarray) -> np.ndarray:
        """``H(j w) = C (j w E - A)^-1 B + D``, shape ``(len(w), p, m)``, ``w`` in rad/s.

        A standard plant of at most :data:`DENSE_STATES` states: SLICOT TB05AD through
        python-control (one Hessenberg reduction, then O(n^2) a frequency); otherwise (a
        descriptor plant, or a larger one) one sparse LU (SuperLU) a frequency."""
        w = np.atleast_1d(np.asarray(w, dtype=float))
        if self.E is None and self.nstates <= DENSE_STATES:
            h = np.asarray(self.statespace()(1j * w, squeeze=False), dtype=complex)
            return np.moveaxis(h.reshape(self.noutputs, self.ninputs, -1), -1, 0)
        n = self.nstates
        a = sp.csc_matrix(self.A, dtype=complex)
        e = sp.identity(n, format="csc") if self.E is None else sp.csc_matrix(self.E)
        b = _dense(self.B).astype(complex)
        c = sp.csr_matrix(self.C)
        d = _dense(self.D)
        out = np.empty((len(w), self.noutputs, self.ninputs), dtype=complex)
        for k, wk in enumerate(w):
            out[k] = c @ spla.splu(sp.csc_matrix(1j * wk * e - a)).solve(b) + d
        return out


@dataclass(frozen=True, eq=False)
class MatrixCase:
    """One benchmark plant given by a matrix file, with its bands, orders and references."""

    name: str
    title: str
    source: str
    files: dict[str, str]
    states: int
    inputs: int
    outputs: int
    output: str
    references: tuple[str, ...]
    orders: tuple[int, ...]
    bands: dict[str, tuple[float, float]]
    default_band: str
    #: the file carries an ``E`` (``descriptor = true`` in the case file)
    descriptor: bool = False
    #: the time horizon (s) a time-domain reducer (timefit) integrates over, when given
    horizon: float | None = None
    note: str = ""
    path: Path | None = field(default=None, compare=False)

    @property
    def paths(self) -> list[Path]:
        """The files this case reads, in the data folder."""
        return [data_folder() / f for f in dict.fromkeys(self.files.values())]

    @property
    def available(self) -> bool:
        """Whether every file of the case is present."""
        return all(p.is_file() for p in self.paths)

    def band(self, name: str | None = None) -> Band:
        key = self.default_band if name in (None, "default") else str(name)
        if key not in self.bands:
            raise UnknownNameError(f"case {self.name} has no band '{key}'; its bands are "
                                   f"{', '.join(self.bands)}")
        return Band(*self.bands[key], key)

    def load(self) -> MatrixPlant:
        """Read the matrices and the reference data (cached per case and folder)."""
        return _load_plant(self, str(data_folder()))


def _dense(m: Any) -> np.ndarray:
    return np.asarray(m.toarray() if sp.issparse(m) else m, dtype=float)


def _read(path: Path) -> dict[str, Any]:
    if not path.is_file():
        raise MorbenchError(
            f"the matrix file {path} is missing; put the SLICOT benchmark files there, or set "
            f"{DATA_ENV} to a folder whose mor/ subfolder holds them"
        )
    if path.suffix == ".mat":
        return {k: v for k, v in sio.loadmat(str(path)).items() if not k.startswith("__")}
    if path.suffix in (".mtx", ".mm"):
        return {"": sio.mmread(str(path))}
    raise MorbenchError(f"{path}: unknown matrix file type '{path.suffix}'; give a MATLAB .mat "
                        "or a Matrix Market .mtx file")


@cache
def _load_plant(case: MatrixCase, folder: str) -> MatrixPlant:
    raw: dict[str, Any] = {}
    for key, fname in case.files.items():
        got = _read(Path(folder) / fname)
        if key == "*":
            raw.update(got)
        else:
            raw[key] = got[""] if "" in got else got[key]
    for key in ("A", "B") + (("C",) if case.output == "C" else ()):
        if key not in raw:
            raise MorbenchError(f"case {case.name}: the file holds no matrix '{key}' "
                                f"({', '.join(map(str, case.paths))})")
    a, b = raw["A"], raw["B"]
    c = raw["C"] if case.output == "C" else b.T
    d = _dense(raw["D"]) if "D" in raw else np.zeros((c.shape[0], b.shape[1]))
    refs = {k: np.asarray(raw[k], dtype=float) for k in case.references if k in raw}
    missing = [k for k in case.references if k not in raw]
    if missing:
        raise MorbenchError(f"case {case.name}: the file lacks the reference data "
                            f"{', '.join(missing)} that the case file lists")
    plant = MatrixPlant(sp.csc_matrix(a, dtype=float) if sp.issparse(a) else _dense(a),
                        b if sp.issparse(b) else _dense(b),
                        c if sp.issparse(c) else _dense(c), d,
                        sp.csc_matrix(raw["E"], dtype=float) if "E" in raw else None, refs)
    if (plant.E is not None) != case.descriptor:
        holds = "holds" if plant.E is not None else "holds no"
        raise MorbenchError(f"case {case.name}: the file {holds} E but the case file says "
                            f"descriptor = {str(case.descriptor).lower()}")
    got = (plant.nstates, plant.ninputs, plant.noutputs)
    if got != (case.states, case.inputs, case.outputs):
        raise MorbenchError(f"case {case.name}: the file has {got[0]} states, {got[1]} inputs, "
                            f"{got[2]} outputs; the case file says {case.states}, {case.inputs}, "
                            f"{case.outputs}")
    return plant


def load_matrix_case(path: str | Path) -> MatrixCase:
    """Read and validate one matrix case file (the format in the module docstring)."""
    path = Path(path)
    data = read_case_toml(path)
    name = str(require_key(data, "name", path))
    if "file" in data:
        files = {"*": str(data["file"])}
    elif isinstance(data.get("files"), dict):
        files = {str(k): str(v) for k, v in data["files"].items()}
    else:
        raise MorbenchError(f"case file {path} needs 'file' (one .mat) or a [files] table")
    output = str(data.get("output", "C"))
    if output not in _OUTPUTS:
        raise MorbenchError(f"case {name}: output must be 'C' or 'B^T', got '{output}'")
    refs = tuple(str(r) for r in data.get("references", []))
    bad = [r for r in refs if r not in REFERENCES]
    if bad:
        raise MorbenchError(f"case {name}: unknown references {', '.join(bad)}; they are "
                            f"{', '.join(REFERENCES)}")
    bands = {str(k): (float(v[0]), float(v[1])) for k, v in
             require_key(data, "bands", path).items()}
    for k, v in bands.items():
        Band(*v, k)  # validates
    default_band = str(data.get("default_band", next(iter(bands))))
    if default_band not in bands:
        raise MorbenchError(f"case {name}: default_band '{default_band}' is not a band")
    orders = tuple(int(r) for r in require_key(data, "orders", path))
    states = int(require_key(data, "states", path))
    horizon = data.get("horizon")
    if horizon is not None and not float(horizon) > 0:
        raise MorbenchError(f"case {name}: horizon must be a positive number of seconds, "
                            f"got {horizon!r}")
    if not orders or any(not 0 < r < states for r in orders):
        raise MorbenchError(f"case {name}: orders must be in 1..{states - 1}, got {orders}")
    return MatrixCase(
        name=name, title=str(data.get("title", name)), source=str(data.get("source", "")),
        files=files, states=states, inputs=int(require_key(data, "inputs", path)),
        outputs=int(require_key(data, "outputs", path)), output=output, references=refs,
        orders=orders, bands=bands, default_band=default_band,
        note=str(data.get("note", "")).strip(), path=path,
        descriptor=bool(data.get("descriptor", False)),
        horizon=None if horizon is None else float(horizon),
    )


def _folder() -> Path:
    return Path(str(resources.files("morbench_cases"))) / "slicot"


@cache
def _all(folder: str) -> dict[str, MatrixCase]:
    out: dict[str, MatrixCase] = {}
    for f in sorted(Path(folder).glob("*.toml"), key=_order_key):
        c = load_matrix_case(f)
        out[c.name] = c
    return out


#: the order of the collection's report (by state count), then any other file by name
_ORDER = ("building", "pde", "cdplayer", "heat", "iss", "beam", "mna1", "mna5")


def _order_key(p: Path) -> tuple[int, str]:
    return (_ORDER.index(p.stem) if p.stem in _ORDER else len(_ORDER), p.stem)


def all_matrix_cases() -> dict[str, MatrixCase]:
    """Every built-in matrix case, keyed by name (building, pde, ..., mna5)."""
    return _all(str(_folder()))


def matrix_case_names() -> list[str]:
    return list(all_matrix_cases())


def get_matrix_case(name: str) -> MatrixCase:
    """Look a matrix case up by name (case-insensitive)."""
    cases = all_matrix_cases()
    match = next((c for k, c in cases.items() if k.lower() == str(name).lower()), None)
    if match is None:
        raise UnknownNameError(f"unknown matrix case '{name}'; they are {', '.join(cases)}")
    return match
