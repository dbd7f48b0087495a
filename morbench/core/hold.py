"""The input's inter-sample hold: its names, the one check of a hold argument, and THE rule for
``auto`` that every bench uses (``fit``, ``identify``, ``compare``, ``diagnose``).

A sampled input ``u[k]`` is reconstructed between samples by a hold (MATLAB ``iddata``'s
``InterSample``): ``"zoh"``, held constant (a digitally generated command through a DAC), or
``"foh"``, linear between samples (a smooth signal sampled without a hold;
``scipy.signal.lsim``'s interpolation).  ``"auto"`` leaves the choice to :func:`judge_hold`.

The rule for ``auto`` (:data:`RULE`):

1. The model *as given* (the same parameters under both holds) is simulated exactly under ZOH
   and under FOH, each with its own least-squares initial state, and the residual sums of
   squares are compared by the output-error log-likelihood ratio

       L = N ln(RSS_zoh / RSS_foh)            (L > 0: FOH fits better).              (1)

2. ``|L| >= HOLD_TIE`` (10, a likelihood ratio of e^5 under Gaussian white noise): the hold
   with the higher likelihood.  A hold that needs an extra effect (a delay, another model) to
   match the other is the less likely one: the model is judged before anything is refitted.
3. ``|L| < HOLD_TIE``: the data cannot tell the holds apart (an input with little power near
   the Nyquist frequency: the holds then differ by a half-sample delay only).  The result says
   so (:attr:`HoldChoice.alike`, and a ``MorbenchWarning`` from the callers that print) and
   keeps the data's declared hold when there is one; with none, ZOH when the input is a
   staircase (more than 20 % of its samples repeat the previous one: a digitally generated
   command); then, where the model was refitted with a free delay under each hold, the hold
   whose delay is a whole number of samples (the other's a half sample off: the signature of
   the wrong hold); then FOH when the input is smooth (less than 1 % of its power above half
   the Nyquist frequency: a sampled continuous signal), and otherwise ZOH (a digitally
   generated command, the default of ``iddata`` and ``cont2discrete``).

This module is core: it imports no bench and no plugin.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from morbench.core.errors import MorbenchError

__all__ = ["HOLDS", "HOLD_TIE", "HoldChoice", "INTERSAMPLE", "RULE", "check_hold",
           "free_x0_rss", "input_character", "judge_hold", "judge_model", "log_ratio"]

#: The holds a simulation can use.
HOLDS = ("zoh", "foh")
#: What an ``intersample`` argument may say.
INTERSAMPLE = ("auto", "zoh", "foh")
#: ``|N ln(RSS_zoh / RSS_foh)|`` below this: the data cannot tell the holds apart.
HOLD_TIE = 10.0
#: The rule for ``auto``, as the results state it.
RULE = (
    "auto: the model as given is simulated exactly under both holds (zoh: input held between "
    "samples; foh: linear between samples), each with its least-squares initial state; the hold "
    "with the higher output-error likelihood is used when N |ln(RSS_zoh/RSS_foh)| >= 10 (both "
    "have the same parameters). Closer than that the data cannot tell them apart (an input with "
    "little power near Nyquist: the holds then differ by a half-sample delay only); this is "
    "said, and the data's declared hold is kept; with none, zoh for a staircase input (more "
    "than 20 % of its samples repeat the previous one: a digitally generated command), then the "
    "hold whose free-delay refit's delay is a whole number of samples when the other's is a "
    "half sample off, then foh for a smooth input (less than 1 % of its power above half the "
    "Nyquist frequency), else zoh"
)


def check_hold(value: Any, *, auto: bool = True, what: str = "intersample",
               extra: tuple[str, ...] = ()) -> str:
    """The hold ``value`` names, lower case: ``zoh``, ``foh`` or (when ``auto``) ``auto``.

    ``None`` reads as ``auto`` where ``auto`` is allowed.  ``extra`` lists further readings a
    caller understands (Denery's ``average`` and ``next``).  Anything else: one
    :class:`MorbenchError` naming the value and the choices.
    """
    allowed = HOLDS + (("auto",) if auto else ()) + tuple(extra)
    if value is None and auto:
        return "auto"
    v = str(value).strip().lower() if isinstance(value, str) else None
    if v not in allowed:
        meaning = {"zoh": "zoh (input held between samples)",
                   "foh": "foh (linear between samples)",
                   "auto": "auto (judged on the model by the hold rule)"}
        names = [meaning.get(c, c) for c in allowed]
        choices = ", ".join(names[:-1]) + " or " + names[-1]
        raise MorbenchError(f"{what} '{value}': choose {choices}")
    return v


def input_character(u: Any) -> str | None:
    """``"zoh"`` for a staircase input, ``"foh"`` for a sampled smooth one, else None."""
    u = np.asarray(u, dtype=float)
    u = u.reshape(u.shape[0], -1)
    if u.shape[0] < 2:
        return None
    if float(np.mean(np.all(u[1:] == u[:-1], axis=1))) > 0.2:
        return "zoh"
    P = np.sum(np.abs(np.fft.rfft(u - u.mean(axis=0), axis=0)) ** 2, axis=1)
    tot = float(P[1:].sum())
    if tot > 0 and float(P[P.size // 2:].sum()) < 0.01 * tot:
        return "foh"
    return None


@dataclass(frozen=True)
class HoldChoice:
    """What :func:`judge_hold` decided.

    Attributes
    ----------
    hold : ``"zoh"`` or ``"foh"``.
    reason : one line, as printed.
    log_ratio : ``N ln(RSS_zoh / RSS_foh)`` (eq. 1; nan when not computable).
    alike : True when ``|log_ratio| < HOLD_TIE``: the data cannot tell the holds apart.
    rss : the residual sums of squares by hold.
    """

    hold: str
    reason: str
    log_ratio: float
    alike: bool
    rss: dict[str, float] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        return {"chosen": self.hold, "reason": self.reason,
                "log_ratio": None if math.isnan(self.log_ratio) else self.log_ratio,
                "alike": self.alike, "rule": RULE}


def log_ratio(rss: dict[str, float], N: int) -> float:
    """``N ln(RSS_zoh / RSS_foh)`` (eq. 1), nan when either is not a positive finite number."""
    rz, rf = float(rss["zoh"]), float(rss["foh"])
    if not (math.isfinite(rz) and math.isfinite(rf)) or min(rz, rf) <= 0:
        return math.nan
    return N * math.log(rz / rf)


def judge_hold(rss: dict[str, float], N: int, u: Any, declared: str | None = None, *,
               delays: dict[str, float] | None = None, dt: float | None = None) -> HoldChoice:
    """The hold by :data:`RULE` from the residual sums of squares of one model simulated under
    both holds (``rss = {"zoh": ..., "foh": ...}``, ``N`` samples per channel, ``u`` the input,
    ``declared`` the data's own hold, ``"zoh"``/``"foh"``, or None/``"auto"`` for none).

    ``delays`` (with ``dt``): the input delay each hold's fit needed, when the model was refitted
    with its delay free.  Where the holds fit alike and none is declared, the hold whose delay
    is nearer a whole number of samples is taken (by more than a quarter sample): the holds
    differ by a half-sample delay at low frequency, so a fractional half sample is the
    signature of the wrong hold (a digital pipeline delays by whole samples)."""
    dec = None if declared is None else check_hold(declared)
    dec = None if dec == "auto" else dec
    rz, rf = float(rss["zoh"]), float(rss["foh"])
    lr = log_ratio(rss, N)
    if math.isnan(lr):
        if rz == rf or not (math.isfinite(rz) or math.isfinite(rf)):
            h = dec or "zoh"
            return HoldChoice(h, "neither hold gives a usable fit: " + (
                "the data's declared hold" if dec else "zoh"), lr, True, dict(rss))
        h = "zoh" if rz < rf or not math.isfinite(rf) else "foh"
        return HoldChoice(h, "likelihood (the other hold's fit is not finite or exact)", lr,
                          False, dict(rss))
    text = f"N ln(RSS_zoh/RSS_foh) = {lr:.1f}"
    if abs(lr) >= HOLD_TIE:
        return HoldChoice("foh" if lr > 0 else "zoh", f"likelihood ({text})", lr, False,
                          dict(rss))
    alike = f"the holds fit alike ({text}, |.| < {HOLD_TIE:g})"
    if dec is not None:
        return HoldChoice(dec, f"{alike}; the data's declared hold", lr, True, dict(rss))
    ch = input_character(u)
    if ch == "zoh":
        return HoldChoice("zoh", f"{alike}; the input is a staircase (a digitally generated "
                          "command)", lr, True, dict(rss))
    if delays is not None and dt is not None and dt > 0:
        frac = {h: abs(delays[h] / dt - round(delays[h] / dt)) for h in HOLDS}
        if abs(frac["zoh"] - frac["foh"]) > 0.25:
            h = min(frac, key=frac.get)
            return HoldChoice(h, f"{alike}; the {h} fit's delay ({delays[h]:.4g} s) is a whole "
                              f"number of samples, the other's "
                              f"({delays['foh' if h == 'zoh' else 'zoh']:.4g} s) a half sample "
                              "off", lr, True, dict(rss))
    if ch == "foh":
        why = "the input is smooth (little power near Nyquist)"
    else:
        ch, why = "zoh", "no declared hold: zoh, as for a digitally generated command"
    return HoldChoice(ch, f"{alike}; {why}", lr, True, dict(rss))


def free_x0_rss(model: Any, t: Any, u: Any, y: Any, hold: str) -> float:
    """The residual sum of squares of ``model`` simulated exactly under ``hold``
    (python-control ``c2d``) with its least-squares initial state (every state free)."""
    import control as ct
    from scipy.signal import dlsim

    tt = np.asarray(t, dtype=float).reshape(-1)
    uu = np.asarray(u, dtype=float).reshape(tt.size, -1)
    yy = np.asarray(y, dtype=float).reshape(tt.size, -1)
    dt = float((tt[-1] - tt[0]) / (tt.size - 1))
    d = ct.c2d(ct.ss(model), dt, hold)
    A, B, C, D = (np.asarray(m, dtype=float) for m in (d.A, d.B, d.C, d.D))
    _, yf, _ = dlsim((A, B, C, D, dt), uu, t=np.arange(tt.size) * dt)
    yf = np.asarray(yf, dtype=float).reshape(tt.size, -1)
    n = A.shape[0]
    free = np.empty((tt.size, yy.shape[1], n))
    P = C.copy()
    for k in range(tt.size):  # the free responses C Phi^k (hold-independent)
        free[k] = P
        P = P @ A
    r = (yy - yf).reshape(-1)
    if n:
        M = free.reshape(-1, n)
        r = r - M @ np.linalg.lstsq(M, r, rcond=None)[0]
    return float(r @ r) if np.all(np.isfinite(r)) else math.inf


def judge_model(model: Any, t: Any, u: Any, y: Any, declared: str | None = None
                ) -> tuple[HoldChoice, dict[str, float]]:
    """:data:`RULE` applied to a linear ``model`` (python-control LTI) as given on a record:
    the choice and the SER (dB) under each hold, each with its least-squares initial state."""
    yy = np.asarray(y, dtype=float)
    power = float(np.sum(yy ** 2))
    rss = {h: free_x0_rss(model, t, u, y, h) for h in HOLDS}
    ser = {h: (10 * math.log10(power / v) if v > 0 and math.isfinite(v) and power > 0
               else (math.inf if v == 0 else -math.inf)) for h, v in rss.items()}
    N = int(np.asarray(t).size)
    return judge_hold(rss, N, u, declared), ser
