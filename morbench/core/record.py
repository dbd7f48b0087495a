"""``Record``: sampled input/output data of one system, the one idea of a record every bench
shares (``fit``, ``identify``, ``compare``, ``diagnose``).

Modelled on MATLAB's ``iddata`` (``OutputData``, ``InputData``, ``Ts``, ``Tstart``,
``InterSample`` per input, ``InputName``/``OutputName``/``...Unit``, ``merge`` for several
experiments) and on python-control's conventions (time along the first axis of ``u`` and ``y``
here, ``(N, m)`` and ``(N, p)``; ``control.forced_response`` takes the transpose).

The time rule (:func:`sample_interval`).  A time column ``t`` is uniform when every step lies
within a bound of the median step ``h``::

    |t_{k+1} - t_k - h| <= max(p_k, j h)                                          (1)

``p_k`` the precision ``t`` was printed with (half a unit in the last significant digit of
``t_k`` and of ``t_{k+1}``, the digits read off the values themselves; a few units of double
rounding for full-precision values), ``j`` the jitter bound (:data:`JITTER`, 1e-3 of the step:
well above rounding, well below a missed or irregular sample).  Steps within ``p_k`` are
rounding: silent.  Steps beyond ``p_k`` but within ``j h`` are jitter: the record is read as
uniform and a :class:`MorbenchWarning` names the largest jitter.  Beyond ``j h`` the record is
refused in one line naming the sample, the largest deviation and the ``--dt`` way out (which
takes the samples as uniform at the given interval).  The interval is then the
least-squares slope of ``t_k`` against ``k``: its error is the printed precision over
``N^1.5``, so a 750 Hz, 30 s record printed with ``%.10g`` reads ``dt = 1/750`` to 1e-12 (the
median step of that record is only good to 1e-5 of itself).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from typing import Any

import numpy as np

from morbench.core.errors import MorbenchError, MorbenchWarning
from morbench.core.hold import check_hold

__all__ = ["JITTER", "Record", "printed_digits", "sample_interval"]

#: The jitter bound of (1), relative to the sample interval.
JITTER = 1e-3
_ROUNDING = 8.0  # units in the last place of t allowed for full-precision (computed) times


def printed_digits(t: np.ndarray, sample: int = 512) -> int:
    """The fewest significant digits (1..17) that reproduce ``t`` exactly (``%.{s}g``), read off
    at most ``sample`` evenly spread values (the first and last included)."""
    t = np.asarray(t, dtype=float).reshape(-1)
    idx = np.unique(np.r_[np.linspace(0, t.size - 1, min(sample, t.size)).astype(int)])
    vals = t[idx]
    for s in range(1, 18):
        if all(float(f"{v:.{s}g}") == v for v in vals):
            return s
    return 17


def _precision(t: np.ndarray) -> np.ndarray:
    """``p_k`` of (1) for every step: printed precision of both ends, at least the rounding."""
    s = printed_digits(t)
    mag = np.abs(t)
    with np.errstate(divide="ignore"):
        e = np.floor(np.log10(np.where(mag > 0, mag, 1.0)))
    half = np.where(mag > 0, 0.5 * 10.0 ** (e - s + 1), 0.0) if s < 17 else np.zeros_like(t)
    ulp = _ROUNDING * np.spacing(np.maximum(mag, np.max(mag)))
    per = np.maximum(half, ulp)
    return per[:-1] + per[1:] + 2 * np.max(per)  # both ends, and the median step's own


def sample_interval(t: Any, *, jitter: float = JITTER, what: str = "t") -> float:
    """The sample interval of the time column ``t`` by the rule (1) of the module docstring.

    Returns the least-squares slope of ``t_k`` on ``k``; warns (:class:`MorbenchWarning`)
    when the steps jitter beyond their printed precision but within ``jitter`` of the step;
    refuses a column that is not finite, not increasing, or with a step beyond the bound (one
    line naming the sample and the ``--dt`` way out).
    """
    try:
        tt = np.asarray(t, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise MorbenchError(f"{what} must be an array of numbers (sample times in s)") from None
    if tt.size < 2:
        raise MorbenchError(f"{what} needs at least 2 samples, got {tt.size}")
    if not np.all(np.isfinite(tt)):
        k = int(np.argmax(~np.isfinite(tt)))
        raise MorbenchError(f"{what} has NaN or inf (first at sample {k}); give finite times")
    if not (isinstance(jitter, int | float) and 0 <= jitter < 0.5):
        raise MorbenchError(f"the jitter bound must be a number in [0, 0.5), got {jitter!r}")
    d = np.diff(tt)
    if np.any(d <= 0):
        k = int(np.argmax(d <= 0))
        raise MorbenchError(
            f"{what} is not strictly increasing at sample {k + 1} (t = {tt[k + 1]:.10g} after "
            f"{tt[k]:.10g}); sort the samples and drop duplicates")
    h = float(np.median(d))
    dev = np.abs(d - h)
    prec = _precision(tt)
    excess = dev - prec
    k = int(np.argmax(dev))
    if np.max(dev - np.maximum(prec, jitter * h)) > 0:
        bad = int(np.argmax(dev - np.maximum(prec, jitter * h) > 0))
        ratio = d[bad] / h
        hint = (f" (a dropped sample: the step is {ratio:.3g} steps)"
                if ratio > 1.5 and abs(ratio - round(ratio)) < 0.05 else "")
        raise MorbenchError(
            f"{what} is not uniformly sampled: the step after sample {bad} (t = {tt[bad]:.10g}) "
            f"is {d[bad]:.6g} s, {100 * abs(d[bad] - h) / h:.3g} % off the median step "
            f"{h:.6g} s{hint}; the largest deviation is {100 * dev[k] / h:.3g} % (after sample "
            f"{k}), the jitter bound {100 * jitter:g} %; resample, or give --dt (dt=) to take "
            "the samples as uniform")
    if np.max(excess) > 0:
        j = int(np.argmax(excess))
        warnings.warn(
            f"{what} jitters by up to {dev[j] / h:.2g} of the sample interval (at sample {j}; "
            f"beyond its printed precision, within the bound {jitter:g}); read as uniform with "
            f"dt = {_slope(tt):.10g} s", MorbenchWarning, stacklevel=3)
    return _slope(tt)


def _slope(t: np.ndarray) -> float:
    """The least-squares slope of ``t_k`` against ``k``: the interval, its error the printed
    precision over ``N^1.5``."""
    k = np.arange(t.size, dtype=float) - 0.5 * (t.size - 1)
    return float(np.dot(k, t - t.mean()) / np.dot(k, k))


def as_2d(a: Any, what: str, n: int | None = None) -> np.ndarray:
    """``a`` as a float N x channels array (a copy; a vector is one channel), ``N = n`` if given,
    refused in one line naming ``what`` otherwise."""
    try:
        arr = np.array(a, dtype=float, copy=True)
    except (TypeError, ValueError):
        raise MorbenchError(f"{what} must be numbers") from None
    if arr.ndim == 1:
        arr = arr[:, None]
    if arr.ndim != 2 or arr.size == 0:
        raise MorbenchError(f"{what} must be a non-empty vector or an N x channels array")
    if n is not None and arr.shape[0] != n:
        raise MorbenchError(f"{what} and the input u have different lengths ({arr.shape[0]} "
                            f"and {n}); give one sample of each per time step")
    return arr


def _names(given: Sequence[str] | str | None, k: int, stem: str, what: str) -> tuple[str, ...]:
    if given is None:
        return (stem,) if k == 1 else tuple(f"{stem}{i + 1}" for i in range(k))
    names = (given,) if isinstance(given, str) else tuple(str(v) for v in given)
    if len(names) != k:
        raise MorbenchError(f"{what} has {len(names)} entries for {k} channel(s); give one each")
    return names


class Record:
    """Sampled input/output data of one system: one experiment, or several (:meth:`merge`).

    Parameters
    ----------
    u, y : array_like
        Inputs ``(N,)`` or ``(N, m)`` and outputs ``(N,)`` or ``(N, p)``.
    t, dt : optional
        The time column (read by :func:`sample_interval`) or the sample interval (s); give one.
        With both (the ``--dt`` way out of an irregular time column), the samples are taken as
        uniform at ``dt`` from ``t[0]``; ``dt`` must agree with the median step within 1 %.
    intersample : str or sequence of str
        The hold of each input, ``"zoh"``, ``"foh"`` or ``"auto"`` (one for all, or one per
        input; :mod:`morbench.core.hold`).
    input_names, output_names, input_units, output_units : optional
        Channel names (default ``u``/``u1..``, ``y``/``y1..``) and units (default ``""``).
    jitter : float
        The jitter bound of :func:`sample_interval`.
    source : str
        Where the data came from (a file name).

    Attributes ``t`` (``t0 + k dt``, exactly uniform), ``dt``, ``t0``, ``u`` (N, m), ``y``
    (N, p), ``intersample`` (tuple per input), ``hold`` (the one hold of all inputs), the names
    and units; ``experiments`` is ``(self,)`` for one experiment.
    """

    def __init__(self, u: Any, y: Any, *, t: Any = None, dt: float | None = None,
                 intersample: str | Sequence[str] = "auto",
                 input_names: Sequence[str] | str | None = None,
                 output_names: Sequence[str] | str | None = None,
                 input_units: Sequence[str] | str | None = None,
                 output_units: Sequence[str] | str | None = None,
                 jitter: float = JITTER, source: str = "") -> None:
        uu = as_2d(u, "the input u")
        yy = as_2d(y, "the output y", uu.shape[0])
        n = uu.shape[0]
        t0 = 0.0
        if dt is not None:
            if isinstance(dt, bool) or not (isinstance(dt, int | float | np.floating)
                                            and math.isfinite(dt) and dt > 0):
                raise MorbenchError(f"dt must be a positive number of seconds, got {dt!r}")
            step = float(dt)
            if t is not None:  # the --dt way out: t gives the start, dt the interval
                tt = as_2d(t, "the time t", n)[:, 0]
                t0 = float(tt[0])
                h = float(np.median(np.diff(tt))) if n > 1 else step
                if not abs(h - step) <= 0.01 * step:
                    raise MorbenchError(
                        f"dt (--dt) {step:.6g} s and the time column's median step {h:.6g} s "
                        "disagree; give dt only to take the samples as uniform at the time "
                        "column's interval, or drop it")
        elif t is not None:
            tt = as_2d(t, "the time t", n)
            if tt.shape[1] != 1:
                raise MorbenchError("the time t must be one column")
            step = sample_interval(tt[:, 0], jitter=jitter)
            t0 = float(tt[0, 0])
        else:
            raise MorbenchError("the record has no time; give t (a time column) or dt (the "
                                "sample interval, --dt)")
        m = uu.shape[1]
        holds = (intersample,) * m if isinstance(intersample, str) else tuple(intersample)
        if len(holds) != m:
            raise MorbenchError(f"intersample has {len(holds)} entries for {m} input(s); give "
                                "one hold, or one per input")
        self.u, self.y, self.dt, self.t0 = uu, yy, step, t0
        self.intersample = tuple(check_hold(h) for h in holds)
        self.input_names = _names(input_names, m, "u", "input_names")
        self.output_names = _names(output_names, yy.shape[1], "y", "output_names")
        self.input_units = _names(input_units, m, "", "input_units") if input_units is not None \
            else ("",) * m
        self.output_units = (_names(output_units, yy.shape[1], "", "output_units")
                             if output_units is not None else ("",) * yy.shape[1])
        self.source = source
        self._experiments: tuple[Record, ...] = (self,)

    # -- shape ----------------------------------------------------------------------------
    @property
    def n(self) -> int:
        return int(self.u.shape[0])

    @property
    def ninputs(self) -> int:
        return int(self.u.shape[1])

    @property
    def noutputs(self) -> int:
        return int(self.y.shape[1])

    @property
    def t(self) -> np.ndarray:
        """``t0 + k dt``, k = 0..N-1: the uniform grid the data were read onto."""
        return self.t0 + np.arange(self.n) * self.dt

    @property
    def hold(self) -> str:
        """The one hold of all inputs (``auto`` when they differ or none is declared)."""
        h = set(self.intersample)
        return h.pop() if len(h) == 1 else "auto"

    def siso(self, what: str = "this command") -> tuple[np.ndarray, np.ndarray]:
        """Input and output as 1-D arrays; refuses multi-channel data."""
        if self.ninputs != 1 or self.noutputs != 1:
            raise MorbenchError(
                f"{what} needs one input and one output, the data has {self.ninputs} input(s) "
                f"and {self.noutputs} output(s); keep one u and one y column")
        return self.u[:, 0], self.y[:, 0]

    def with_hold(self, intersample: str | Sequence[str]) -> Record:
        """The same data with another declared hold."""
        holds = ((intersample,) * self.ninputs if isinstance(intersample, str)
                 else tuple(intersample))
        if len(holds) != self.ninputs:
            raise MorbenchError(f"intersample has {len(holds)} entries for {self.ninputs} "
                                "input(s); give one hold, or one per input")
        r = object.__new__(Record)
        r.__dict__.update(self.__dict__)
        r.intersample = tuple(check_hold(h) for h in holds)
        r._experiments = (r,)
        return r

    # -- several experiments ----------------------------------------------------------------
    @property
    def experiments(self) -> tuple[Record, ...]:
        return self._experiments

    @property
    def nexperiments(self) -> int:
        return len(self._experiments)

    @classmethod
    def merge(cls, *records: Record) -> Record:
        """Several experiments of one system (as ``iddata``'s ``merge``): the same channels
        (names, counts), each with its own length, interval and hold.  The result's ``u``, ``y``
        and ``t`` are the first experiment's; :attr:`experiments` lists them all."""
        recs = [e for r in records for e in r.experiments]
        if not recs:
            raise MorbenchError("merge needs at least one record")
        first = recs[0]
        for i, r in enumerate(recs[1:], start=2):
            if (r.input_names, r.output_names) != (first.input_names, first.output_names):
                raise MorbenchError(
                    f"experiment {i} has channels {r.input_names} -> {r.output_names}, the "
                    f"first {first.input_names} -> {first.output_names}; give the same channels")
        out = object.__new__(cls)
        out.__dict__.update(first.__dict__)
        out._experiments = tuple(recs)
        return out

    def experiment(self, i: int) -> Record:
        """Experiment ``i`` (0-based)."""
        if not 0 <= i < self.nexperiments:
            raise MorbenchError(f"experiment {i}: the record has {self.nexperiments}")
        return self._experiments[i]

    def __repr__(self) -> str:
        return (f"<Record {self.n} samples, dt {self.dt:.6g} s, {self.ninputs} input(s) "
                f"{self.input_names} ({'/'.join(self.intersample)}), {self.noutputs} output(s) "
                f"{self.output_names}, {self.nexperiments} experiment(s)>")
