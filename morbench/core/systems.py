"""Building, checking and converting python-control systems.

Model specifications are plain dictionaries (read from case TOML files, JSON files or inline
JSON on the command line)::

    {"num": [b_m, ..., b_0], "den": [1, a_{n-1}, ..., a_0]}          # descending powers of s
    {"num": [...], "den": [...], "ascending": true}                   # ascending powers of s
    {"num_factors": [[1, 2], [1, 5]], "den_factors": [...]}           # products of polynomials
    {"gain": k, "feedthrough": d}                                     # k * num/den + d
    {"A": [[...]], "B": [[...]], "C": [[...]], "D": [[...]]}          # state space
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import control as ct
import numpy as np

from morbench.core.errors import MorbenchError
from morbench.core.plants import is_large

__all__ = [
    "as_ss",
    "as_tf",
    "check_order",
    "check_spec_keys",
    "check_plant",
    "coefficients",
    "is_stable",
    "system_from_spec",
    "tf_from_spec",
]

_SPEC_KEYS = {
    "num",
    "den",
    "num_factors",
    "den_factors",
    "ascending",
    "gain",
    "feedthrough",
    "A",
    "B",
    "C",
    "D",
}


def _poly(values: Any, what: str, ascending: bool) -> np.ndarray:
    try:
        p = np.atleast_1d(np.asarray(values, dtype=float))
    except (TypeError, ValueError):
        raise MorbenchError(f"{what} must be a list of numbers, got {values!r}") from None
    if p.ndim != 1 or p.size == 0:
        raise MorbenchError(f"{what} must be a non-empty flat list of numbers")
    if not np.all(np.isfinite(p)):
        raise MorbenchError(f"{what} contains NaN or inf: {p.tolist()}; give finite coefficients")
    return p[::-1].copy() if ascending else p.copy()


def _product(factors: Any, what: str, ascending: bool) -> np.ndarray:
    if not isinstance(factors, Sequence) or isinstance(factors, str) or len(factors) == 0:
        raise MorbenchError(f"{what} must be a non-empty list of polynomials")
    p = np.array([1.0])
    for k, f in enumerate(factors):
        p = np.polymul(p, _poly(f, f"{what}[{k}]", ascending))
    return p


def _side(spec: Mapping[str, Any], key: str, ascending: bool) -> np.ndarray:
    if key in spec and f"{key}_factors" in spec:
        raise MorbenchError(f"model spec gives both '{key}' and '{key}_factors'; give one")
    if key in spec:
        return _poly(spec[key], key, ascending)
    if f"{key}_factors" in spec:
        return _product(spec[f"{key}_factors"], f"{key}_factors", ascending)
    raise MorbenchError(f"model spec needs '{key}' (or '{key}_factors'); got keys {sorted(spec)}")


def check_spec_keys(spec: Any, extra: tuple[str, ...] = ("name", "note")) -> None:
    """Refuse a user's model spec with keys we would otherwise silently ignore (a typo)."""
    if not isinstance(spec, Mapping):
        raise MorbenchError(f"a model spec must be an object with 'num' and 'den', got {spec!r}")
    allowed = _SPEC_KEYS | set(extra)
    unknown = sorted(set(spec) - allowed)
    if unknown:
        raise MorbenchError(
            f"unknown key(s) {', '.join(repr(k) for k in unknown)} in the model spec; "
            f"allowed: {', '.join(sorted(allowed))}"
        )


def tf_from_spec(spec: Mapping[str, Any]) -> ct.TransferFunction:
    """Build a SISO transfer function from a polynomial model specification.

    Parameters
    ----------
    spec : mapping
        ``num``/``den`` (or ``num_factors``/``den_factors``), optional ``ascending`` (bool),
        ``gain`` and ``feedthrough``.  Other keys (``name``, ``eq``, ``note``...) are ignored.

    Returns
    -------
    control.TransferFunction
        ``gain * num(s)/den(s) + feedthrough`` with the denominator made monic.
    """
    if not isinstance(spec, Mapping):
        raise MorbenchError(f"a model spec must be an object with 'num' and 'den', got {spec!r}")
    ascending = bool(spec.get("ascending", False))
    num = _side(spec, "num", ascending)
    den = _side(spec, "den", ascending)
    num = np.trim_zeros(num, "f")
    den = np.trim_zeros(den, "f")
    if den.size == 0:
        raise MorbenchError("the denominator is zero; give a non-zero 'den'")
    if num.size == 0:
        num = np.array([0.0])
    gain = float(spec.get("gain", 1.0))
    d = float(spec.get("feedthrough", 0.0))
    if not (np.isfinite(gain) and np.isfinite(d)):
        raise MorbenchError("'gain' and 'feedthrough' must be finite numbers")
    num = gain * num
    if d != 0.0:
        num = np.polyadd(num, d * den)
    num = np.trim_zeros(num, "f") if np.any(num) else np.array([0.0])
    if num.size > den.size:
        raise MorbenchError(
            f"the model is improper (numerator degree {num.size - 1} above denominator degree "
            f"{den.size - 1}); give a proper transfer function"
        )
    lead = den[0]
    return ct.tf(num / lead, den / lead)


def system_from_spec(spec: Mapping[str, Any]) -> ct.LTI:
    """Build a transfer function or, with keys ``A, B, C, D``, a state-space system."""
    if isinstance(spec, Mapping) and "A" in spec:
        try:
            mats = [np.atleast_2d(np.asarray(spec[k], dtype=float)) for k in "ABCD"]
        except KeyError as e:
            raise MorbenchError(f"state-space spec needs A, B, C and D; missing {e}") from None
        except (TypeError, ValueError):
            raise MorbenchError("state-space matrices must be nested lists of numbers") from None
        if not all(np.all(np.isfinite(m)) for m in mats):
            raise MorbenchError("state-space matrices contain NaN or inf")
        try:
            return ct.ss(*mats)
        except ValueError as e:
            raise MorbenchError(f"inconsistent state-space shapes: {e}") from None
    return tf_from_spec(spec)


def as_ss(sys: ct.LTI) -> ct.StateSpace:
    """Return a minimal-enough state-space form of ``sys`` (python-control's realization).

    A sparse plant (:class:`morbench.plants.SparsePlant`) is densified only below the memory
    limit (else a :class:`MorbenchError` names the sparse alternatives).
    """
    if is_large(sys):
        return sys.to_statespace()
    if isinstance(sys, ct.StateSpace):
        return sys
    return ct.ss(sys)


def as_tf(sys: ct.LTI) -> ct.TransferFunction:
    """Return ``sys`` as a transfer function with a monic denominator."""
    tf = sys if isinstance(sys, ct.TransferFunction) else ct.tf(sys)
    num, den = coefficients(tf)
    return ct.tf(num, den)


def coefficients(sys: ct.LTI) -> tuple[np.ndarray, np.ndarray]:
    """Numerator and monic denominator coefficients (descending powers) of a SISO system."""
    tf = sys if isinstance(sys, ct.TransferFunction) else ct.tf(sys)
    if tf.ninputs != 1 or tf.noutputs != 1:
        raise MorbenchError(f"expected a SISO system, got {tf.noutputs}x{tf.ninputs}")
    num = np.atleast_1d(np.asarray(tf.num[0][0], dtype=float))
    den = np.atleast_1d(np.asarray(tf.den[0][0], dtype=float))
    lead = den[0]
    return num / lead, den / lead


def poles(sys: ct.LTI) -> np.ndarray:
    """Poles of ``sys`` (eigenvalues of A for state space, roots of den for transfer functions)."""
    if isinstance(sys, ct.StateSpace):
        return np.linalg.eigvals(sys.A) if sys.nstates else np.array([])
    return np.roots(coefficients(sys)[1])


def is_stable(sys: ct.LTI) -> bool:
    """True when every pole has a strictly negative real part (continuous time)."""
    p = poles(sys)
    return bool(np.all(p.real < 0.0))


def system_order(sys: ct.LTI) -> int:
    """McMillan degree as realized: number of states, or denominator degree."""
    if is_large(sys):
        if sys.nstates is None:
            raise MorbenchError("this frequency-response plant has no order; give nstates=N")
        return int(sys.nstates)
    if isinstance(sys, ct.StateSpace):
        return int(sys.nstates)
    return int(coefficients(sys)[1].size - 1)


def check_order(plant: ct.LTI, order: Any) -> int:
    """Validate a reduction order, ``1 <= order < plant order``, and return it as an int."""
    n = system_order(plant)
    if isinstance(order, bool) or not isinstance(order, int | np.integer):
        raise MorbenchError(f"order must be an integer between 1 and {n - 1}, got {order!r}")
    if not 1 <= int(order) < n:
        raise MorbenchError(
            f"order must be between 1 and {n - 1} for this {n}-state plant, got {order}"
        )
    return int(order)


def check_plant(sys: ct.LTI, *, need_stable: bool = True) -> None:
    """Refuse plants the reducers and scores cannot handle, with a message naming the fix.

    Checks: SISO, continuous time, finite coefficients, proper, and (by default) stable.
    Sparse and frequency-response plants (:mod:`morbench.plants`) were checked when built;
    their stability is the user's statement (an eigenvalue solve of a large sparse A is not
    a cheap check).
    """
    if is_large(sys):
        return
    if not isinstance(sys, ct.LTI):
        raise MorbenchError(
            f"expected a python-control system (TransferFunction or StateSpace), got {type(sys)}"
        )
    if sys.ninputs != 1 or sys.noutputs != 1:
        raise MorbenchError(
            f"expected a SISO plant, got {sys.noutputs} outputs x {sys.ninputs} inputs"
        )
    if sys.dt not in (0, None):
        raise MorbenchError("expected a continuous-time plant (dt=0); convert with control.d2c")
    if isinstance(sys, ct.TransferFunction):
        num, den = coefficients(sys)
        if not (np.all(np.isfinite(num)) and np.all(np.isfinite(den))):
            raise MorbenchError("the plant has NaN or inf coefficients")
        if np.trim_zeros(num, "f").size > den.size:
            raise MorbenchError(
                "the plant is improper (numerator degree above denominator degree); "
                "give a proper transfer function"
            )
    else:
        if not all(np.all(np.isfinite(m)) for m in (sys.A, sys.B, sys.C, sys.D)):
            raise MorbenchError("the plant has NaN or inf in its state-space matrices")
    if need_stable and not is_stable(sys):
        p = poles(sys)
        n_bad = int(np.sum(p.real >= 0))
        raise MorbenchError(
            f"the plant is unstable ({n_bad} pole(s) with Re >= 0, e.g. {p[p.real >= 0][0]:.4g}); "
            "this method needs a stable plant"
        )
