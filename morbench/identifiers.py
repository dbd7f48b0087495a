"""The identifier plugin contract and registry (the identification bench's twin of
:mod:`morbench.plugins`).

An identifier is a small object with

* ``name`` (str) — what ``--identifier`` / ``morbench.fit(..., method=name)`` call it;
* ``description`` (str) — one line;
* ``mimo`` (bool) — whether it takes several inputs/outputs (``u`` of shape (N, m), ``y`` of
  shape (N, p)); a SISO-only identifier gets 1-D arrays;
* ``identify(t, u, y, order, *, num_degree=None, intersample="zoh", **options)`` returning an
  :class:`IdentificationResult`.

Identifiers are found through the entry-point group ``morbench.identifiers``; a third-party
package registers the same way as a reducer::

    [project.entry-points."morbench.identifiers"]
    my-method = "my_package.module:MyIdentifier"

Parameter convention (every identifier, every case, every table): a SISO model

    y^(n) + a_{n-1} y^(n-1) + ... + a_0 y = b_m u^(m) + ... + b_0 u

has the parameter vector ``theta = [a_0, ..., a_{n-1}, b_0, ..., b_m]`` (ascending powers, the
denominator monic), named ``a0, a1, ..., b0, b1, ...``.  A model with one common denominator and
several numerators (SIMO/MIMO) appends the numerators channel by channel, output-major:
``b0_y1u1, ..., b0_y2u1, ...``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cache
from importlib.metadata import entry_points
from typing import Any, ClassVar, Protocol, runtime_checkable

import control as ct
import numpy as np

from .errors import MorbenchError, UnknownNameError
from .plugins import Option, check_options

__all__ = [
    "ENTRY_POINT_GROUP", "IdentificationResult", "Identifier", "IdentifierBase",
    "available_identifiers", "check_options", "get_identifier", "param_names", "tf_params",
]

ENTRY_POINT_GROUP = "morbench.identifiers"


@dataclass
class IdentificationResult:
    """What an identifier knows about its estimate.

    Attributes
    ----------
    model : control.TransferFunction
        The identified continuous-time model (p x m, one common denominator when the method
        constrains it).
    params : numpy.ndarray
        ``theta`` in the module's convention (see the module docstring).
    param_names : list of str
        Names of ``params``, same order.
    covariance : numpy.ndarray or None
        The method's own estimate of ``cov(theta)`` (None when the method gives none).
    converged : bool
        False when an iterative method stopped at its iteration limit or diverged.
    iterations : int
        Iterations taken (0 for a one-shot method).
    info : dict
        Anything else the method reports (cost history, M, w0, settings used, ...); values are
        plain numbers, strings, lists or dicts so that the result serializes to JSON.
    warnings : list of str
        What went wrong without stopping the method (also issued as ``MorbenchWarning``).
    failure : str
        Why the estimate is not one ("" when it is), e.g. a diverged iteration: the
        identification harness counts the run as failed with this reason.
    """

    model: ct.TransferFunction
    params: np.ndarray
    param_names: list[str]
    covariance: np.ndarray | None = None
    converged: bool = True
    iterations: int = 0
    info: dict[str, Any] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)
    failure: str = ""

    def __getattr__(self, name: str) -> Any:
        # ``result.M`` for ``result.info["M"]``: what a method reports reads like an attribute
        info = self.__dict__.get("info")
        if info is not None and name in info:
            return info[name]
        raise AttributeError(f"{type(self).__name__!s} has no attribute or info key {name!r}")

    def std(self) -> np.ndarray | None:
        """Standard errors from ``covariance`` (None without one)."""
        if self.covariance is None:
            return None
        return np.sqrt(np.clip(np.diag(self.covariance), 0.0, None))


def param_names(order: int, num_degree: int) -> list[str]:
    """``["a0", ..., "a{n-1}", "b0", ..., "b{m}"]`` for a SISO model."""
    return [f"a{i}" for i in range(order)] + [f"b{i}" for i in range(num_degree + 1)]


def tf_params(model: ct.TransferFunction) -> np.ndarray:
    """``theta`` of a SISO transfer function, denominator normalized monic."""
    num = np.atleast_1d(np.squeeze(np.asarray(model.num[0][0], dtype=float)))
    den = np.atleast_1d(np.squeeze(np.asarray(model.den[0][0], dtype=float)))
    lead = den[0]
    if lead == 0:
        raise MorbenchError("the model's denominator has a zero leading coefficient")
    den, num = den / lead, num / lead
    return np.concatenate([den[1:][::-1], np.trim_zeros(num, "f")[::-1] if num.any() else [0.0]])


@runtime_checkable
class Identifier(Protocol):
    """What the identification harness needs of an identifier."""

    name: str
    description: str

    def identify(
        self, t: np.ndarray, u: np.ndarray, y: np.ndarray, order: int, **options: Any
    ) -> IdentificationResult: ...


class IdentifierBase:
    """Convenience base class: metadata as class attributes, declared options, a readable repr.

    ``option_spec`` declares the options (:class:`morbench.plugins.Option` per name); callers
    check them once with :func:`check_options` before calling ``identify``.
    """

    name: ClassVar[str] = ""
    description: ClassVar[str] = ""
    #: True when the identifier takes u (N, m) and y (N, p) with m or p above one.
    mimo: ClassVar[bool] = False
    #: The options: name -> :class:`~morbench.plugins.Option`.
    option_spec: ClassVar[dict[str, Option]] = {}
    option_names: ClassVar[tuple[str, ...]] = ()

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        cls.option_names = tuple(sorted(cls.option_spec))

    def identify(
        self, t: np.ndarray, u: np.ndarray, y: np.ndarray, order: int, **options: Any
    ) -> IdentificationResult:  # pragma: no cover - interface
        raise NotImplementedError

    def __repr__(self) -> str:
        return f"<identifier {self.name}: {self.description}>"


@cache
def _entry_points() -> dict[str, Any]:
    return {ep.name: ep for ep in entry_points(group=ENTRY_POINT_GROUP)}


def available_identifiers() -> dict[str, Any]:
    """Registered identifier names mapped to their (not yet loaded) entry points."""
    return dict(_entry_points())


def get_identifier(name: str | Identifier) -> Identifier:
    """Load an identifier by its registered name (or pass an object through)."""
    if not isinstance(name, str):
        if isinstance(name, Identifier):
            return name
        raise MorbenchError(f"not an identifier: {name!r} (needs name, description, identify)")
    eps = _entry_points()
    if name not in eps:
        raise UnknownNameError(
            f"unknown identifier '{name}'; the identifiers are "
            f"{', '.join(sorted(eps)) or '(none)'}"
        )
    try:
        obj = eps[name].load()
    except ImportError as e:
        raise MorbenchError(f"identifier '{name}' is unavailable: {e}") from None
    obj = obj() if isinstance(obj, type) else obj
    if not isinstance(obj, Identifier):
        raise MorbenchError(f"entry point '{name}' does not provide an identifier object")
    return obj
