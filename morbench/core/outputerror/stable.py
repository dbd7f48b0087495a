"""The stable-denominator parameterization of the output-error engine.

A monic denominator of degree ``n`` is written as a product of first- and second-order factors
with log-parameterized, hence positive, coefficients (``ws > 0`` a frequency scale)::

    D(s) = prod_i (s^2 + ws e^{t_{i,1}} s + ws^2 e^{t_{i,2}})  [* (s + ws e^{t_r})]  * F(s)   (1)

A quadratic ``s^2 + a1 s + a0`` is Hurwitz if and only if ``a1, a0 > 0`` and a product is
Hurwitz if and only if every factor is, so every ``theta`` gives a stable model and every
stable real polynomial has a ``theta`` (Routh-Hurwitz): a search over ``theta`` is a search over
stable models only, unconstrained (or box-bounded in pole frequency).  Real poles are paired
into quadratics (neighbours in magnitude), whose coefficients stay positive for any stable pair,
real or complex, so a fit can turn two real poles into a resonance and back (a real factor
``s + e^t`` alone could never leave the real axis); an odd one out stays a first-order factor.
``F(s)`` holds factors that are not fitted (the ``"keep"`` policy for unstable poles of a start:
an integrator stays an integrator).

One implementation for the reduction fits (``timefit``, ``oracle``: ``ws`` the band's or the
start's geometric mean frequency, unstable start poles reflected, the slowest real pole the
odd one out) and the output-error fits of measured data (diagnosis, the ``oe`` identifier:
``ws = 1``, unstable factors kept fixed, the fastest real pole the odd one out).  The two
policies are the choices each caller's published tables were made with.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from morbench.core.errors import MorbenchError

__all__ = ["den_from", "den_from_params", "factor_poles", "params_from_poles", "random_params"]


def factor_poles(p: np.ndarray, *, ws: float = 1.0, odd: str = "slowest",
                 unstable: str = "reflect"
                 ) -> tuple[list[str], np.ndarray, list[np.ndarray]]:
    """The parameters ``theta`` of (1) for a start with poles ``p``.

    Parameters
    ----------
    p : array of complex
        The start's poles (conjugate pairs; their order sets the order of the factors).
    ws : float
        Frequency scale of (1).
    odd : ``"slowest"`` or ``"fastest"``
        Which real pole is the first-order factor when the number of stable real poles is odd.
    unstable : ``"reflect"`` or ``"keep"``
        ``"reflect"``: poles in the right half plane are mirrored and poles on the imaginary
        axis nudged into the left half plane (every pole fitted); ``"keep"``: they become fixed
        factors ``F(s)``, not fitted.

    Returns
    -------
    kinds : list of ``"q"`` (quadratic, two parameters) and ``"r"`` (first order, one)
    theta : array, the factors' log-parameters in the order of ``kinds``
    fixed : list of polynomials (descending) of ``F(s)``
    """
    if odd not in ("slowest", "fastest") or unstable not in ("reflect", "keep"):
        raise MorbenchError("internal: odd must be slowest/fastest, unstable reflect/keep")
    p = np.asarray(p, dtype=complex).reshape(-1)
    if unstable == "reflect":
        p = np.where(p.real > 0, -p.real + 1j * p.imag, p)
        mag = np.maximum(np.abs(p), 1e-6 * ws)  # poles on the imaginary axis (or at 0) nudged
        p = np.where(p.real >= -1e-9 * mag, -1e-6 * mag + 1j * p.imag, p)
    quads: list[tuple[float, float]] = []
    fixed: list[np.ndarray] = []
    real: list[float] = []
    for r in p:
        if abs(r.imag) > 1e-9 * (1 + abs(r)):
            if r.imag < 0:  # the pair is represented by its upper member
                continue
            a1, a0 = -2 * r.real, abs(r) ** 2
            if a1 > 0:
                quads.append((a1, a0))
            else:
                fixed.append(np.array([1.0, a1, a0]))
        elif r.real < (-1e-12 if unstable == "keep" else 0.0):
            real.append(-float(r.real))
        else:
            fixed.append(np.array([1.0, -r.real]))
    real.sort()
    lin = None
    if len(real) % 2:
        lin, real = (real[0], real[1:]) if odd == "slowest" else (real[-1], real[:-1])
    for k in range(0, len(real) - 1, 2):
        quads.append((real[k] + real[k + 1], real[k] * real[k + 1]))
    theta: list[float] = []
    for a1, a0 in quads:
        theta += [math.log(a1 / ws), math.log(a0 / ws**2)]
    kinds = ["q"] * len(quads)
    if lin is not None:
        theta.append(math.log(lin / ws))
        kinds.append("r")
    return kinds, np.asarray(theta, dtype=float), fixed


def den_from(theta: np.ndarray, kinds: Sequence[str], fixed: Sequence[np.ndarray] = (),
             ws: float = 1.0) -> np.ndarray:
    """The monic denominator (1) (descending coefficients) from its parameters."""
    den = np.array([1.0])
    i = 0
    for k in kinds:
        if k == "r":
            den = np.polymul(den, [1.0, ws * math.exp(theta[i])])
            i += 1
        else:
            den = np.polymul(den, [1.0, ws * math.exp(theta[i]), ws**2 * math.exp(theta[i + 1])])
            i += 2
    for f in fixed:
        den = np.polymul(den, f)
    return den


def _kinds(order: int) -> list[str]:
    return ["q"] * (order // 2) + ["r"] * (order % 2)


def den_from_params(theta: np.ndarray, order: int, ws: float) -> np.ndarray:
    """Monic Hurwitz denominator of degree ``order`` from ``theta`` (1), no fixed factors."""
    return den_from(np.asarray(theta, dtype=float), _kinds(order), (), ws)


def params_from_poles(p: np.ndarray, order: int, ws: float) -> np.ndarray:
    """``theta`` of (1) for the poles ``p`` of a start, every pole fitted (unstable ones
    reflected; the slowest real pole is the first-order factor of an odd order)."""
    p = np.asarray(p, dtype=complex)
    if p.size != order:
        raise MorbenchError(f"a start model must have {order} poles, got {p.size}")
    kinds, theta, _ = factor_poles(p, ws=ws, odd="slowest", unstable="reflect")
    if kinds != _kinds(order):  # cannot happen for the poles of a real polynomial
        raise MorbenchError("a start model's poles must come in conjugate pairs")
    return theta


def random_params(rng: np.random.Generator, order: int, w1: float, w2: float,
                  ws: float) -> np.ndarray:
    """Random stable start: natural frequencies log-uniform in [w1/3, 3 w2], damping 0.05..1.2."""
    theta = []
    lo, hi = math.log(w1 / 3.0), math.log(3.0 * w2)
    for _ in range(order // 2):
        wn = math.exp(rng.uniform(lo, hi))
        zeta = rng.uniform(0.05, 1.2)
        theta += [math.log(2 * zeta * wn / ws), math.log(wn**2 / ws**2)]
    if order % 2:
        theta.append(math.log(math.exp(rng.uniform(lo, hi)) / ws))
    return np.asarray(theta)
