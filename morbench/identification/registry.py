"""The identifier plugin contract and registry (the identification bench's twin of
:mod:`morbench.core.plugins`).

An identifier is a small object with

* ``name`` (str) — what ``--identifier`` / ``morbench.fit(..., method=name)`` call it;
* ``description`` (str) — one line;
* ``mimo`` (bool) — whether it takes several inputs/outputs (``u`` of shape (N, m), ``y`` of
  shape (N, p)); a SISO-only identifier gets 1-D arrays;
* ``identify(t, u, y, order, *, num_degree=None, intersample="zoh", **options)`` returning an
  :class:`IdentificationResult`;
* ``holds`` (tuple, optional) — the holds (:mod:`morbench.core.hold`) it estimates under exactly
  (default both); ``hold_note`` says why when it is fewer.

The hold (``intersample``).  Every identifier estimates under the record's hold, and the SER it
reports is under the same hold.  For a subclass of :class:`IdentifierBase` the contract is kept
by :func:`identify_under_hold`, which wraps its ``identify``: ``"zoh"``/``"foh"`` is passed on
when the identifier declares it and refused in one line otherwise (never silently replaced);
``"auto"`` is decided by the one rule (:data:`morbench.core.hold.RULE`) on the *fitted* models: the
identifier is run under each hold it declares, each estimate is simulated under its own hold
with its least-squares initial state, and the likelihood ratio (1) of :mod:`morbench.core.hold`
picks one (both have the same parameters); an identifier with one hold is run under it and its
estimate judged under both holds as given, with a ``MorbenchWarning`` when the data clearly
favour the hold it cannot honour.  ``info["intersample"]`` is the hold used and
``info["intersample_choice"]`` how it was chosen.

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

import functools
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, ClassVar, Protocol, runtime_checkable

import control as ct
import numpy as np

from morbench.core.entrypoints import entry_points_in, load_named
from morbench.core.errors import MorbenchError, MorbenchWarning
from morbench.core.hold import HOLDS, check_hold, free_x0_rss, judge_hold, judge_model
from morbench.core.plugins import Option
from morbench.core.plugins import check_options as _check_reducer_options

__all__ = [
    "ENTRY_POINT_GROUP", "IdentificationResult", "Identifier", "IdentifierBase",
    "available_identifiers", "check_declared", "check_options", "get_identifier",
    "identify_under_hold", "param_names", "tf_params",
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

    ``option_spec`` declares the options (:class:`morbench.core.plugins.Option` per name); callers
    check them once with :func:`check_options` before calling ``identify``.
    """

    name: ClassVar[str] = ""
    description: ClassVar[str] = ""
    #: True when the identifier takes u (N, m) and y (N, p) with m or p above one.
    mimo: ClassVar[bool] = False
    #: The options: name -> :class:`~morbench.core.plugins.Option`.
    option_spec: ClassVar[dict[str, Option]] = {}
    option_names: ClassVar[tuple[str, ...]] = ()
    #: The holds the identifier estimates under exactly (:mod:`morbench.core.hold`).
    holds: ClassVar[tuple[str, ...]] = HOLDS
    #: Why it is fewer than both (printed when a hold is refused).
    hold_note: ClassVar[str] = ""
    #: Readings of the input it understands besides the holds (passed on as they are).
    extra_readings: ClassVar[tuple[str, ...]] = ()

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        cls.option_names = tuple(sorted(cls.option_spec))
        raw = cls.__dict__.get("identify")
        if raw is not None and not hasattr(raw, "__wrapped__"):
            cls.identify = _hold_guarded(raw)  # the hold contract (module docstring)

    def identify(
        self, t: np.ndarray, u: np.ndarray, y: np.ndarray, order: int, **options: Any
    ) -> IdentificationResult:  # pragma: no cover - interface
        raise NotImplementedError

    def __repr__(self) -> str:
        return f"<identifier {self.name}: {self.description}>"


def _hold_guarded(raw: Callable[..., IdentificationResult]) -> Callable[..., IdentificationResult]:
    @functools.wraps(raw)
    def identify(self: Any, t: Any, u: Any, y: Any, order: int,
                 **options: Any) -> IdentificationResult:
        if "intersample" not in options:  # the identifier's own default
            return raw(self, t, u, y, order, **options)
        hold = options.pop("intersample")
        return identify_under_hold(self, t, u, y, order, hold,
                                   call=lambda **kw: raw(self, t, u, y, order, **kw), **options)
    return identify


def _refuse(ident: Any, hold: str) -> MorbenchError:
    name = getattr(ident, "name", "?")
    holds = tuple(getattr(ident, "holds", HOLDS))
    note = getattr(ident, "hold_note", "") or "it declares no other"
    return MorbenchError(
        f"identifier '{name}' cannot estimate under intersample '{hold}' ({note}); give "
        f"intersample (--intersample) {' or '.join(holds)} if the data are so, or use one "
        "that estimates under both holds "
        "(oe, srivc, output-error, combined, equation-error, subspace)")


def identify_under_hold(ident: Any, t: Any, u: Any, y: Any, order: int, intersample: Any, *,
                        declared: str | None = None,
                        call: Callable[..., IdentificationResult] | None = None,
                        **options: Any) -> IdentificationResult:
    """``ident.identify(t, u, y, order, **options)`` under the hold ``intersample``, by the
    contract of the module docstring (``"zoh"``, ``"foh"`` or ``"auto"``; ``declared``: the
    record's own hold, kept by ``auto`` where the holds fit alike).  ``call`` runs the
    identifier with keyword options (default: its ``identify``)."""
    extra = tuple(getattr(ident, "extra_readings", ()))
    hold = check_hold(intersample, extra=extra)
    if call is None:
        raw = getattr(type(ident).identify, "__wrapped__", None)
        if raw is not None:
            def call(**kw: Any) -> IdentificationResult:
                return raw(ident, t, u, y, order, **kw)
        else:
            def call(**kw: Any) -> IdentificationResult:
                return ident.identify(t, u, y, order, **kw)
    if hold in extra:  # a reading that is not a hold (Denery's average, next)
        return call(intersample=hold, **options)
    holds = tuple(getattr(ident, "holds", HOLDS))
    if hold != "auto":
        if hold not in holds:
            raise _refuse(ident, hold)
        res = call(intersample=hold, **options)
        res.info["intersample"] = hold
        res.info["intersample_choice"] = {"requested": hold, "chosen": hold,
                                          "reason": "as given"}
        return res
    return _auto(ident, t, u, y, order, holds, declared, call, options)


def _data_hold(res: IdentificationResult, t: Any, u: Any, y: Any, order: int,
               options: dict[str, Any], declared: str | None) -> tuple[Any, str]:
    """The data's hold by the rule, for an identifier that estimates under one hold only: its
    own estimate is biased under the other hold (and may well prefer the wrong one), so the
    rule is applied to ``srivc``'s estimates under both holds (exact under each; SISO), and to
    the identifier's estimate as given when that is not possible."""
    N = int(np.asarray(t).size)
    uu, yy = np.asarray(u, dtype=float), np.asarray(y, dtype=float)
    if uu.ndim == 1 and yy.ndim == 1:
        try:
            ref = get_identifier("srivc")
            nd = options.get("num_degree")
            with warnings.catch_warnings():  # the reference's own iterations are not reported
                warnings.simplefilter("ignore", MorbenchWarning)
                rss = {h: free_x0_rss(ref.identify(t, uu, yy, order, num_degree=nd,
                                                   intersample=h).model, t, u, y, h)
                       for h in HOLDS}
            return judge_hold(rss, N, u, declared), "srivc's estimates under both holds"
        except (MorbenchError, ValueError, np.linalg.LinAlgError):
            pass
    choice, _ = judge_model(res.model, t, u, y, declared)
    return choice, "its own estimate under both holds"


def _auto(ident: Any, t: Any, u: Any, y: Any, order: int, holds: tuple[str, ...],
          declared: str | None, call: Callable[..., IdentificationResult],
          options: dict[str, Any]) -> IdentificationResult:
    """``auto`` by :data:`morbench.core.hold.RULE` (the module docstring)."""
    name = getattr(ident, "name", "?")
    N = int(np.asarray(t).size)
    fits = {h: call(intersample=h, **options) for h in holds}
    if len(holds) == 2:
        rss = {h: free_x0_rss(f.model, t, u, y, h) for h, f in fits.items()}
        choice = judge_hold(rss, N, u, declared)
        basis = "each hold's estimate simulated under its own hold"
        res = fits[choice.hold]
    else:
        (only,) = holds
        res = fits[only]
        choice, basis = _data_hold(res, t, u, y, order, options, declared)
        if choice.hold != only and not choice.alike:
            msg = (f"{name} estimates under {only} only (" + (getattr(ident, "hold_note", "")
                   or "its declared hold") + f"); the data favour {choice.hold} "
                   f"({choice.reason}, {basis}): the estimate carries the hold's bias; for "
                   f"an estimate under {choice.hold} use oe, srivc, output-error or combined")
            res.warnings.append(msg)
            warnings.warn(msg, MorbenchWarning, stacklevel=3)
        basis = f"'{name}' estimates under {only} only; the data's hold judged by {basis}"
        choice = type(choice)(only, f"the only hold of '{name}' (the rule: {choice.hold}, "
                              f"{choice.reason})", choice.log_ratio, choice.alike, choice.rss)
    if choice.alike and len(holds) == 2:
        msg = f"{name}: intersample auto: {choice.reason}"
        res.warnings.append(msg)
        warnings.warn(msg, MorbenchWarning, stacklevel=3)
    res.info["intersample"] = choice.hold
    res.info["intersample_choice"] = {"requested": "auto", "basis": basis,
                                      **choice.to_dict()}
    return res


def check_options(identifier: Any, options: dict[str, Any]) -> dict[str, Any]:
    """``options`` checked against ``identifier.option_spec`` (the reducers' rule,
    :func:`morbench.core.plugins.check_options`): an unknown name is refused with the identifier's
    options, a wrong value with the option's type and range; a checked copy."""
    spec = getattr(identifier, "option_spec", None) or {}
    name = getattr(identifier, "name", "?")
    unknown = sorted(set(options) - set(spec)) if spec else []
    if unknown:
        raise MorbenchError(f"identifier '{name}' takes no option(s) {', '.join(unknown)}; its "
                            f"options: {', '.join(sorted(spec))} (`morbench identifiers` "
                            "lists them)")
    try:
        return _check_reducer_options(identifier, options)
    except MorbenchError as e:
        raise MorbenchError(f"identifier '{name}': {e}") from None


def check_declared(identifier: Any, options: dict[str, Any]) -> dict[str, Any]:
    """``options`` with every one ``identifier`` declares in ``option_spec`` checked against
    its :class:`~morbench.core.plugins.Option` (type and range, e.g. ``oe``'s ``max_nfev`` in
    1..100000), the rest passed on unchanged (an MFT identifier hands them to its estimator,
    which refuses a name it does not know).  The caller's dict is not modified."""
    spec = getattr(identifier, "option_spec", None) or {}
    try:
        return {k: spec[k].check(k, v) if k in spec else v for k, v in options.items()}
    except MorbenchError as e:
        raise MorbenchError(f"identifier '{getattr(identifier, 'name', '?')}': {e}") from None


def _entry_points() -> dict[str, Any]:
    return entry_points_in(ENTRY_POINT_GROUP)


def available_identifiers() -> dict[str, Any]:
    """Registered identifier names mapped to their (not yet loaded) entry points."""
    return dict(_entry_points())


def get_identifier(name: str | Identifier) -> Identifier:
    """Load an identifier by its registered name (or pass an object through)."""
    if not isinstance(name, str):
        if isinstance(name, Identifier):
            return name
        raise MorbenchError(f"not an identifier: {name!r} (needs name, description, identify)")
    return load_named(name, _entry_points(), "identifier", plural="identifiers", article="an",
                      accept=lambda obj: isinstance(obj, Identifier))
