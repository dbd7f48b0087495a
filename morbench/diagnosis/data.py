"""Measured input/output data: loading from CSV and validation.

A dataset is a uniform time grid ``t`` (N samples, spacing ``dt``), inputs ``u`` (N x m) and
outputs ``y`` (N x p).  CSV columns are ``t,u,y`` or ``u,y`` (then ``dt`` must be given), with
several channels as ``u1,u2,...,y1,y2,...``.  Nothing the caller passes is modified: arrays are
copied.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from morbench.core.csvfast import numeric_rows
from morbench.core.errors import MorbenchError
from morbench.core.hold import check_hold
from morbench.core.record import Record, as_2d

__all__ = ["Data", "MIN_SAMPLES", "from_arrays", "has_time_column", "load_csv", "parse_dt"]

MIN_SAMPLES = 64


@dataclass(frozen=True)
class Data:
    """Validated, uniformly sampled input/output data."""

    t: np.ndarray
    u: np.ndarray
    y: np.ndarray
    input_names: tuple[str, ...] = ("u",)
    output_names: tuple[str, ...] = ("y",)
    source: str = ""
    notes: tuple[str, ...] = field(default_factory=tuple)
    intersample: str = "auto"

    @property
    def n(self) -> int:
        return int(self.t.size)

    @property
    def dt(self) -> float:
        return float((self.t[-1] - self.t[0]) / (self.t.size - 1))

    @property
    def ninputs(self) -> int:
        return int(self.u.shape[1])

    @property
    def noutputs(self) -> int:
        return int(self.y.shape[1])

    def siso(self, what: str = "this command") -> tuple[np.ndarray, np.ndarray]:
        """Input and output as 1-D arrays; refuses multi-channel data."""
        if self.ninputs != 1 or self.noutputs != 1:
            raise MorbenchError(
                f"{what} needs one input and one output, the data has {self.ninputs} input(s) "
                f"and {self.noutputs} output(s); keep one u and one y column"
            )
        return self.u[:, 0], self.y[:, 0]

    def to_record(self) -> Record:
        """The data as a :class:`morbench.Record` (the core's record type)."""
        return Record(self.u, self.y, dt=self.dt, t=self.t, intersample=self.intersample,
                      input_names=self.input_names, output_names=self.output_names,
                      source=self.source)

    def head(self, n: int) -> Data:
        """The first ``n`` samples (for quick looks and tests)."""
        return Data(self.t[:n], self.u[:n], self.y[:n], self.input_names, self.output_names,
                    self.source, self.notes, self.intersample)


def from_arrays(
    u: object,
    y: object,
    *,
    t: object | None = None,
    dt: float | None = None,
    input_names: tuple[str, ...] | None = None,
    output_names: tuple[str, ...] | None = None,
    source: str = "arrays",
    intersample: str = "auto",
) -> Data:
    """Validate arrays and return a :class:`Data` (copies; the arguments are not modified).

    ``intersample`` is the input's behaviour between samples, a property of the data (as
    MATLAB iddata's ``InterSample``): ``"zoh"``, ``"foh"`` or ``"auto"`` (decided on the model).
    """
    intersample = _check_intersample(intersample)
    uu = as_2d(u, "the input u")
    yy = as_2d(y, "the output y")
    if uu.shape[0] != yy.shape[0]:
        raise MorbenchError(
            f"input and output have different lengths ({uu.shape[0]} and {yy.shape[0]}); "
            "give one sample of each per time step"
        )
    n = uu.shape[0]
    if n < MIN_SAMPLES:
        raise MorbenchError(
            f"only {n} sample{'' if n == 1 else 's'}; give at least {MIN_SAMPLES} samples "
            "(time steps)"
        )
    for arr, what in ((uu, "input"), (yy, "output")):
        bad = ~np.isfinite(arr)
        if bad.any():
            row = int(np.argwhere(bad)[0][0])
            raise MorbenchError(
                f"the {what} has NaN or inf (first at row {row + 1}); remove or fill those samples"
            )
    if t is None and dt is None:
        raise MorbenchError("the data has no time column; give the sample interval with --dt")
    if dt is not None and not (isinstance(dt, int | float) and not isinstance(dt, bool)
                               and math.isfinite(dt) and dt > 0):
        raise MorbenchError(f"--dt must be a positive number of seconds, got {dt!r}")
    if t is not None:
        tt = as_2d(t, "the time t")
        if tt.shape[1] != 1 or tt.shape[0] != n:
            raise MorbenchError(f"the time column must have {n} entries like u and y")
        if not np.all(np.isfinite(tt)):
            raise MorbenchError("the time column has NaN or inf; give finite times")
    # the one time rule (morbench.core.record): uniform to the printed precision and the jitter
    # bound; --dt with a time column takes the samples as uniform at dt from the first time
    rec = Record(uu, yy, t=None if t is None else tt[:, 0], dt=dt, intersample=intersample)
    tt = rec.t
    for arr, what in ((uu, "input"), (yy, "output")):
        for j in range(arr.shape[1]):
            if np.ptp(arr[:, j]) == 0.0 and what == "input":
                raise MorbenchError(
                    f"input channel {j + 1} is constant; a constant input excites nothing"
                )
    m, p = uu.shape[1], yy.shape[1]
    inames = input_names or (("u",) if m == 1 else tuple(f"u{i + 1}" for i in range(m)))
    onames = output_names or (("y",) if p == 1 else tuple(f"y{i + 1}" for i in range(p)))
    return Data(tt, uu, yy, tuple(inames), tuple(onames), source, (), intersample)


#: a ``#`` line that means the hold: ``# intersample: foh``, spelled right or (refused) not
_HOLD_LINE = re.compile(r"^#\s*(inter[\s_-]*samples?|hold)\s*[:=](.*)$", re.IGNORECASE)


def _hold_line(text: str, path: str | Path) -> str:
    """The hold the CSV's ``# intersample: zoh|foh|auto`` line declares (``auto`` without one).

    A trailing ``# comment`` is dropped; a misspelled key (``# inter-sample:``) and a second
    hold line are refused in one line naming the fix."""
    if "#" not in text:  # (10^6 lines: no scan)
        return "auto"
    found: list[tuple[int, str]] = []
    for k, ln in enumerate(text.splitlines(), start=1):
        s = ln.strip()
        if not s.startswith("#"):
            continue
        m = _HOLD_LINE.match(s)
        if m is None:
            continue
        key = m.group(1)
        if key.lower() != "intersample":
            raise MorbenchError(
                f"data file '{path}' line {k}: '# {key}:' is not read as the input's hold; "
                "write it '# intersample: zoh|foh|auto'")
        value = m.group(2).split("#", 1)[0].strip()
        try:
            found.append((k, check_hold(value)))
        except MorbenchError as e:
            raise MorbenchError(f"data file '{path}' line {k}: {e}") from None
    if len(found) > 1:
        raise MorbenchError(
            f"data file '{path}' gives '# intersample:' {len(found)} times (lines "
            f"{', '.join(str(k) for k, _ in found)}); keep one")
    return found[0][1] if found else "auto"


def _check_intersample(value: str) -> str:
    return check_hold(value)


def has_time_column(path: str | Path) -> bool:
    """Whether the CSV ``path`` names a ``t`` column in its header (its first line that is not
    blank or a ``#`` line); False for a file that cannot be read (:func:`load_csv` says why)."""
    try:
        with open(path, encoding="utf-8-sig") as fh:
            for ln in fh:
                if ln.strip() and not ln.lstrip().startswith("#"):
                    return "t" in [h.strip().lower() for h in ln.split(",")]
    except (OSError, UnicodeDecodeError):
        return False
    return False


_U = re.compile(r"^u(\d*)$")
_Y = re.compile(r"^y(\d*)$")


def load_csv(path: str | Path, *, dt: float | None = None) -> Data:
    """Read ``t,u,y`` / ``u,y`` / ``t,u1,u2,y1,...`` CSV data (header row required).

    UTF-8 text, with or without a byte-order mark; ``#`` lines and blank lines are skipped,
    except ``# intersample: zoh|foh|auto``, which sets :attr:`Data.intersample`.
    """
    p = Path(path)
    if p.is_dir():
        raise MorbenchError(f"data file '{path}' is a folder; give a CSV file with u and y")
    if not p.is_file():
        raise MorbenchError(f"data file '{path}' does not exist; give a CSV file with u and y")
    try:
        text = p.read_text(encoding="utf-8-sig")  # -sig: a byte-order mark (Excel) is dropped
    except UnicodeDecodeError:
        raise MorbenchError(f"data file '{path}' is not a text CSV file") from None
    hold = _hold_line(text, path)
    lines = text.splitlines()
    if "#" in text or any(not ln.strip() for ln in lines):
        lines = [ln for ln in lines if ln.strip() and not ln.lstrip().startswith("#")]
    if not lines:
        raise MorbenchError(f"data file '{path}' is empty; give a header row t,u,y and data")
    header = [h.strip().lower() for h in lines[0].split(",")]
    if len(set(header)) != len(header):
        raise MorbenchError(f"data file '{path}' repeats a column name: {header}")
    known = all(h == "t" or _U.match(h) or _Y.match(h) for h in header)
    if not known:
        bad = [h for h in header if not (h == "t" or _U.match(h) or _Y.match(h))]
        raise MorbenchError(
            f"data file '{path}' has unknown column(s) {bad}; name them t, u (u1, u2...) "
            "and y (y1, y2...)"
        )
    ucols = [i for i, h in enumerate(header) if _U.match(h)]
    ycols = [i for i, h in enumerate(header) if _Y.match(h)]
    if not ucols or not ycols:
        raise MorbenchError(f"data file '{path}' needs at least one u and one y column")
    fast = numeric_rows(lines[1:], len(header))  # pandas' C parser; None: line by line below
    rows = [] if fast is None else fast
    for k, ln in enumerate(lines[1:] if fast is None else [], start=2):
        parts = ln.split(",")
        if len(parts) != len(header):
            raise MorbenchError(
                f"data file '{path}' line {k} has {len(parts)} fields, the header {len(header)}"
            )
        try:
            rows.append([float(x) for x in parts])
        except ValueError:
            raise MorbenchError(f"data file '{path}' line {k} has a non-numeric field") from None
    if len(rows) == 0:
        raise MorbenchError(f"data file '{path}' has a header but no data rows")
    arr = np.array(rows, dtype=float)
    t = arr[:, header.index("t")] if "t" in header else None
    try:
        return from_arrays(
            arr[:, ucols], arr[:, ycols], t=t, dt=dt,
            input_names=tuple(header[i] for i in ucols),
            output_names=tuple(header[i] for i in ycols), source=str(p), intersample=hold,
        )
    except MorbenchError as e:
        raise MorbenchError(f"{p.name}: {e}") from None


def parse_dt(text: str | None) -> float | None:
    """The ``--dt`` option: None, or a positive finite number of seconds."""
    if text is None:
        return None
    try:
        v = float(text)
    except ValueError:
        raise MorbenchError(f"--dt must be a number of seconds, got '{text}'") from None
    if not (math.isfinite(v) and v > 0):
        raise MorbenchError(f"--dt must be a positive number of seconds, got '{text}'")
    return v
