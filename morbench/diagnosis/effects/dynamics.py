"""Linear-dynamics effects: transport delay, actuator lag, an unmodelled lightly damped mode.

All three keep the model linear; the simulator places them exactly (a delay of any length, the
lag as a state in series, the mode as two states in parallel: :func:`~morbench.diagnosis.
simulate.realize`).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy import signal

from morbench.core.errors import MorbenchError

from .base import Effect, positive

__all__ = ["Delay", "Lag", "Resonance", "SensorLag"]


def _fmt(v: float) -> str:
    return f"{v:.3g}"


def _restoring_in(model) -> bool:
    return any(e.place == "restoring" for e in model.effects)


class Delay(Effect):
    """Input transport delay ``exp(-s tau)`` (pipes, computation, a sampled actuator's latency).

    Evidence: the phase of the measured over the modelled frequency response falls linearly
    with frequency (slope ``-tau``), its magnitude stays flat.
    """

    kind = "delay"
    summary = "input transport delay exp(-s tau)"
    place = "delay"
    names = ("tau",)
    nl = ("tau",)
    units = {"tau": "s"}

    def check(self) -> None:
        if self.params["tau"] < 0:
            raise MorbenchError("effect 'delay' parameter 'tau' must be >= 0 seconds")

    @classmethod
    def bounds(cls, name, ctx):
        return (0.0, 0.25 * ctx["T"])

    @classmethod
    def evidence(cls, ev: Any):
        starts = [0.5 * ev.dt, 2 * ev.dt, 0.3 / ev.w_hi, 1.0 / ev.w_hi, 3.0 / ev.w_hi]
        text = "no usable frequency response estimate (low coherence)"
        if ev.ratio.size >= 3:
            ph = np.unwrap(np.angle(ev.ratio))
            ph = ph - 2 * math.pi * round(ph[0] / (2 * math.pi))
            wts = np.abs(ev.ratio)
            slope = float(np.sum(wts * ev.w * ph) / np.sum(wts * ev.w**2))
            pred = slope * ev.w
            ss = float(np.sum(wts * (ph - ph.mean()) ** 2)) or 1e-300
            r2 = 1 - float(np.sum(wts * (ph - pred) ** 2)) / ss
            tau = -slope
            if tau > 0:
                starts.insert(0, tau)
                text = (f"phase error grows linearly with frequency, {_fmt(tau)} s "
                        f"(linear-phase fit R^2 = {r2:.2f} over {_fmt(ev.w_lo)}-"
                        f"{_fmt(ev.w_hi)} rad/s)")
            else:
                text = f"no phase lag growing with frequency (slope {_fmt(slope)} s)"
        return text, [{"delay": {"tau": max(0.0, t)}} for t in starts]


class Lag(Effect):
    """An extra real pole in series, ``pole/(s + pole)``: an actuator's (or a sensor's) first-order
    response.  In a linear model an actuator lag and a sensor lag give the same output; they
    differ only around a nonlinearity (a restoring force, a static map).  Beside a restoring
    force it filters the force command (``b0 w``, ``w' = pole (v - w)``; it starts at the force
    holding the initial position: :func:`~morbench.diagnosis.simulate.mechanical_realization`).

    Evidence: the measured/modelled frequency response ratio falls off and lags like
    ``1/(1 + j w/pole)``.
    """

    kind = "lag"
    summary = "extra real pole in series, pole/(s + pole) (actuator or sensor)"
    place = "actuator"
    names = ("pole",)
    nl = ("pole",)
    log_params = ("pole",)
    units = {"pole": "rad/s"}

    def check(self) -> None:
        positive(self, "pole")

    @classmethod
    def bounds(cls, name, ctx):
        wn = math.pi / ctx["dt"]
        return (math.log(1e-3 * wn), math.log(20 * wn))

    @classmethod
    def screen(cls, ev: Any, model):
        """On a restoring-force model: fitted by the default ranking only where the residual
        follows the output's derivatives (:meth:`~morbench.diagnosis.rank.Evidence.
        lag_like`); on a linear model always fitted."""
        return ev.lag_like("actuator lag") if _restoring_in(model) else None

    @classmethod
    def evidence(cls, ev: Any):
        grid = np.geomspace(ev.w_lo / 2, 20 * ev.w_hi, 60)
        starts = [ev.w_hi / 2, ev.w_hi, 3 * ev.w_hi, math.sqrt(ev.w_lo * ev.w_hi)]
        text = "no usable frequency response estimate (low coherence)"
        if ev.ratio.size >= 3:
            errs = [float(np.sum(np.abs(ev.ratio - 1 / (1 + 1j * ev.w / a)) ** 2))
                    for a in grid]
            a = float(grid[int(np.argmin(errs))])
            e0 = float(np.sum(np.abs(ev.ratio - 1) ** 2))
            starts.insert(0, a)
            text = (f"measured/model frequency response falls off and lags like a real pole at "
                    f"{_fmt(a)} rad/s (time constant {_fmt(1 / a)} s; misfit "
                    f"{100 * min(errs) / max(e0, 1e-300):.0f} % of the unmodelled one)")
        return text, [{"lag": {"pole": a}} for a in starts]

    def reported(self, model):
        return {**self.params, "time_constant": 1.0 / self.params["pole"]}


class Resonance(Effect):
    """An unmodelled lightly damped mode in parallel, ``(r1 s + r0)/(s^2 + 2 zeta omega s +
    omega^2)`` (a flexible structure's mode).  Its residues are linear in the output (beside a
    restoring force they are iterated with the rest; the mode starts at rest there).

    Evidence: a narrow peak in the residual spectrum (height over the median, half-power width).
    """

    kind = "resonance"
    summary = ("unmodelled lightly damped mode in parallel, "
               "(r1 s + r0)/(s^2 + 2 zeta omega s + omega^2)")
    place = "parallel"
    names = ("omega", "zeta", "r1", "r0")
    nl = ("omega", "zeta")
    log_params = ("omega", "zeta")
    defaults = {"r1": 0.0, "r0": 0.0}
    units = {"omega": "rad/s", "zeta": "", "r1": "", "r0": ""}

    def check(self) -> None:
        positive(self, "omega", "zeta")

    @classmethod
    def bounds(cls, name, ctx):
        wn = math.pi / ctx["dt"]
        if name == "omega":
            return (math.log(2 * math.pi / ctx["T"]), math.log(0.95 * wn))
        return (math.log(1e-4), math.log(0.5))

    @classmethod
    def screen(cls, ev: Any, model):
        """On a restoring-force model: fitted by the default ranking only where the linear
        model's residual shows a narrow peak (its evidence); on a linear model always fitted."""
        if not _restoring_in(model):
            return None
        text, _ = cls.evidence(ev)
        return None if text.startswith("narrow") else f"not tried: {text}"

    @classmethod
    def evidence(cls, ev: Any):
        f, Pe = signal.welch(ev.e, fs=1 / ev.dt, nperseg=ev.welch_n)
        ww = 2 * math.pi * f
        sel = (ww >= ev.w_lo) & (ww <= ev.w_hi)
        if sel.sum() < 3:
            sel = ww > 0
        idx = np.flatnonzero(sel)
        med = float(np.median(Pe[idx]))
        k = int(idx[np.argmax(Pe[idx])])
        wp = float(ww[k])
        far = idx[np.abs(ww[idx] - wp) > 0.2 * wp]  # second peak away from the first
        w2 = float(ww[far[np.argmax(Pe[far])]]) if far.size else wp * 1.5
        height = 10 * math.log10(Pe[k] / max(med, 1e-300))
        half = Pe[k] / 2
        lo = k
        while lo > 0 and Pe[lo] > half:
            lo -= 1
        hi = k
        while hi < Pe.size - 1 and Pe[hi] > half:
            hi += 1
        zeta = float(np.clip((ww[hi] - ww[lo]) / (2 * wp), 0.005, 0.3))
        text = (f"narrow residual peak at {_fmt(wp)} rad/s, {height:.0f} dB above the median "
                f"residual spectrum" if height > 10 else
                f"no narrow residual peak (largest {height:.0f} dB above the median, at "
                f"{_fmt(wp)} rad/s)")
        starts = []
        for om in (wp, w2):
            for z in (zeta, 0.02, 0.1):
                starts.append({"resonance": {"omega": om, "zeta": z}})
        return text, starts


class SensorLag(Lag):
    """A first-order sensor, ``y_measured' = pole (y - y_measured)``, after a restoring-force
    model (a position sensor's or filter's lag).  Around a nonlinearity inside the dynamics it
    differs from an actuator lag (which filters the force, not the measurement); on a linear
    model the two give the same output, so it is offered only with a restoring force and
    ``lag`` stands for both otherwise.  The sensor starts at the output's initial value.
    Parameters and the evidence test are the actuator lag's; the pole is bounded by half the
    Nyquist frequency (keeps the Runge-Kutta substeps few).  In the default ranking it is
    screened (:meth:`screen`): its fit is the slowest of the catalogue.
    """

    kind = "sensor_lag"
    summary = "first-order sensor pole/(s + pole) on the output of a restoring-force model"
    place = "sensor"

    @classmethod
    def screen(cls, ev: Any, model):
        """Fitted by the default ranking only where the residual follows the output's
        derivatives, as a missing lag's does (:meth:`~morbench.diagnosis.rank.Evidence.
        lag_like`)."""
        return ev.lag_like("sensor lag")

    @classmethod
    def bounds(cls, name, ctx):
        wn = math.pi / ctx["dt"]  # up to half the Nyquist frequency (keeps the substeps few)
        return (math.log(1e-3 * wn), math.log(0.5 * wn))

    @classmethod
    def applies(cls, model):
        if not _restoring_in(model):
            return ("is told from an actuator lag only around a restoring force; on this "
                    "linear model the two give the same output: use lag")
        return None

    @classmethod
    def evidence(cls, ev: Any):
        text, starts = Lag.evidence(ev)
        return text, [{"sensor_lag": st["lag"]} for st in starts]
