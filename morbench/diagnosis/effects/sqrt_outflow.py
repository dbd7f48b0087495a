"""Square-root (Torricelli) outflow of a chain of storages: the cascaded tanks' physics.

A linear model of order n with real poles and no zeros, ``b0 / prod(s + p_i)``, is a cascade
of first-order stores ``x_i' = q_{i-1} - p_i x_i``.  A tank draining through an opening
loses water as the square root of its level (Torricelli: ``q = a sqrt(2 g h)``), so the
physical model is (:mod:`morbench.diagnosis.tanksim`; Schoukens & Noel 2017, the
cascaded-tanks benchmark)::

    x_1' = b u - k_1 sqrt(x_1),   x_i' = k_{i-1} sqrt(x_{i-1}) - k_i sqrt(x_i),
    y = x_n + zero

with the levels in the output's units (module docstring there: one coefficient per opening).
Its linearization about the operating point of a mean input ``u*`` is the linear cascade:
``p_i = k_i / (2 sqrt(x_i*))``, ``b0 = b prod_{i<n} p_i``, with ``x_n* = G(0) u* / 2`` (the
steady level goes as the square of the inflow).  The model's linear part (``num``/``den``)
is that linearization, written by the fit; the simulation uses the effect's parameters.

Evidence: a concave outflow leaves in the linear model's residual the linear model's response
to the square of the level's deviation (the second term of sqrt's Taylor series about the
operating level); the screen asks that signature to explain the residual beyond the linear
directions (:meth:`~morbench.diagnosis.rank.Evidence.points_to`).
"""

from __future__ import annotations

import functools
import itertools
from typing import Any

import numpy as np

from morbench.core.errors import MorbenchError

from ..tanksim import (
    cascade_states,
    from_linear,
    from_poles,
    levels_from_output,
    linearize,
    simulate_output,
)
from .base import Effect

__all__ = ["SqrtOutflow", "from_linear", "from_poles", "linearize", "real_cascade"]

#: records longer than this are screened by the signature before the fit
SCREEN_ABOVE = 5000

#: what may sit beside the square-root outflow in one model (its fitter's structure)
COMBINES_WITH = ("overflow",)


#: the least damping ratio of a pole pair a fitted linear model of a cascade may show (a linear
#: fit to a square-root cascade's record can turn two close real poles into a damped pair)
MIN_DAMPING = 0.5


def real_cascade(model) -> str | None:
    """None for ``num / den`` of order 1 to 3 with stable poles, real or damped at least
    :data:`MIN_DAMPING`, and a static gain; else why not.  (A zero of a fitted linear model
    is allowed: the cascade has none, and its fit starts from the linear model's poles' real
    parts and static gain only.)"""
    if model.num is None or not 1 <= model.order <= 3:
        return "needs a SISO linear model of order 1 to 3 (a chain of up to three stores)"
    if float(model.num[-1]) == 0.0:
        return "needs a model with a static gain (a chain of stores passes the input's mean)"
    p = np.roots(model.den)
    if np.any(p.real >= 0) or np.any(-p.real < MIN_DAMPING * np.abs(p)):
        return (f"needs stable, real or well-damped poles (damping ratio >= {MIN_DAMPING:g}: "
                "each store a first-order lag), not an oscillator")
    return None


class SqrtOutflow(Effect):
    """Each store drains as ``k_i sqrt(x_i)`` instead of ``p_i x_i`` (module docstring).

    Parameters: ``k1, k2, k3`` the openings' coefficients (the ones past the model's order are
    0), ``b`` the input's gain into store 1, ``zero`` the output at an empty last store.
    Fitted by its own output-error fitter (:func:`morbench.diagnosis.tankfit.fit_cascade`:
    every parameter and the initial levels iterated).
    """

    kind = "sqrt_outflow"
    summary = "square-root (Torricelli) outflow of each store: x_i' = q_{i-1} - k_i sqrt(x_i)"
    place = "restoring"  # it acts on the states (the levels), inside the dynamics
    simulates_model = True  # the model's output is the cascade's (simulate_model)
    rank = 5
    names = ("k1", "k2", "k3", "b", "zero")
    nl = ("k1", "k2", "k3", "b", "zero")
    log_params = ("k1", "k2", "k3", "b")
    defaults = {"k2": 0.0, "k3": 0.0, "zero": 0.0}
    units = {"k1": "output units^0.5 / s", "k2": "output units^0.5 / s",
             "k3": "output units^0.5 / s", "b": "output units / (s input unit)",
             "zero": "output units"}

    def check(self) -> None:
        for nm in ("k1", "k2", "k3"):
            if self.params[nm] < 0:
                raise MorbenchError(f"effect 'sqrt_outflow' parameter '{nm}' must be >= 0")
        if self.params["k1"] <= 0 or self.params["b"] <= 0:
            raise MorbenchError("effect 'sqrt_outflow' parameters 'k1' and 'b' must be > 0")

    @classmethod
    def applies(cls, model):
        why = real_cascade(model)
        if why is not None:
            return why
        bad = sorted(set(model.kinds) - {cls.kind, *COMBINES_WITH})
        if bad:
            return f"is not combined with {' or '.join(bad)} in this version"
        return None

    @classmethod
    def accepts(cls, kind: str) -> str | None:
        if kind in COMBINES_WITH:
            return None
        return "is not combined with the square-root outflow in this version"

    @classmethod
    def fitter(cls):
        """Its own output-error fitter (:func:`morbench.diagnosis.tankfit.fit_cascade`), given
        the classes it builds (this one and the overflow that may sit beside it)."""
        from ..tankfit import fit_cascade
        from .overflow import Overflow

        return functools.partial(fit_cascade, cascade=cls, overflow=Overflow)

    def stores(self, order: int) -> np.ndarray:
        return np.array([self.params[f"k{i + 1}"] for i in range(order)])

    @classmethod
    def signature(cls, ev: Any):
        """The residual the square-root outflow leaves in its own linearization: for each
        assignment of the linear refit's poles to the stores (:func:`from_linear`), the
        cascade's output minus its linearization's, both simulated from the steady state of
        the mean input (one column each).  Where the refit is not a real cascade: the linear
        model's response to the square of the level's deviation."""
        lin = ev.lin
        if real_cascade(lin) is not None:
            y = ev.y - ev.y.mean()
            basis = np.column_stack([np.ones_like(y), y])
            return ev.filt(y**2 - basis @ np.linalg.lstsq(basis, y**2, rcond=None)[0])
        n, us, ys = lin.order, float(np.mean(ev.u)), float(np.mean(ev.y))
        cols = []
        for perm in itertools.permutations(range(n)):
            e = cls(**from_linear(lin.num, lin.den, us, ys, perm))
            k = e.stores(n)
            xs = (e.params["b"] * max(us, 1e-12) / k) ** 2
            y_nl = cascade_states(ev.u, ev.dt, k, e.params["b"], xs, hold=ev.hold)[:, -1]
            num, den = linearize(e, n, us)
            linear = type(lin)(num=num, den=den)  # the refit's class: a Model
            y_lin = xs[-1] + linear.simulate(ev.u - us, ev.dt, ev.hold)[0][:, 0]
            cols.append(y_nl - y_lin)
        return np.column_stack(cols)

    @classmethod
    def screen(cls, ev: Any, model):
        """Not tried where the input takes negative values (a store's inflow cannot).  Else
        always fitted where it applies on records up to :data:`SCREEN_ABOVE` samples (its
        fit takes seconds there: a few hundred simulations of about 20 ms per 1000 samples);
        on longer records only where the residual points to it (:meth:`~morbench.diagnosis.
        diagnose.Evidence.points_to`).  The signature is a weak screen: it is the departure
        from the *refit's* linearization, and a linear fit to a cascade's record can put its
        poles far from the cascade's (a damped pair, a near integrator), where the departure
        no longer resembles the residual (0.3 % of it on a record where the fit then reaches
        55 dB)."""
        if float(np.min(ev.u)) < 0:
            return ("not tried: the input changes sign, and the inflow into a store (a pump's "
                    "flow) is never negative")
        return None if ev.N <= SCREEN_ABOVE else ev.points_to(cls)

    @classmethod
    def evidence(cls, ev: Any):
        r2 = ev.signature_r2(cls)
        text = (f"the departure of a square-root cascade from its linearization (the refit's "
                f"poles and gain) explains {100 * r2:.1f} % of the residual beyond the linear "
                "directions: a concave, level-dependent outflow (Torricelli's square root)")
        return text, [{cls.kind: {}}]  # started from the linearization (tankfit)

    def simulate_model(self, model, u: np.ndarray, dt: float, x0=(0.0, 0.0),
                       hold: str = "zoh") -> np.ndarray:
        """The output from the initial (output, output rate) ``x0``
        (:func:`~morbench.diagnosis.tankfit.levels_from_output`)."""
        n = model.order
        x = levels_from_output(self, n, x0)
        return simulate_output(model, u, dt, x, hold)

    def reported(self, model) -> dict[str, float | None]:
        out = {k: v for k, v in self.params.items()
               if not (k.startswith("k") and int(k[1:]) > model.order)}
        return out

    def fitted_note(self) -> str | None:
        ks = [self.params[f"k{i}"] for i in (1, 2, 3) if self.params[f"k{i}"] > 0]
        return ("outflow coefficients " + ", ".join(f"{v:.4g}" for v in ks)
                + f" (units^0.5/s), inflow gain {self.params['b']:.4g}")


