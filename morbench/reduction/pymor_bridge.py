"""The bridge to pyMOR (optional extra ``morbench[peers]``): import on demand, models both ways,
and pyMOR's warnings as :class:`morbench.core.errors.MorbenchWarning`.

Used by the pyMOR peer reducers and by the reducers that hand a large sparse plant to pyMOR's
low-rank solvers (``bt`` through :class:`pymor.reductors.bt.BTReductor`).  pyMOR is imported
only when called, so importing this module never needs it.

pyMOR reports trouble (an ADI iteration that misses its residual tolerance, an ill-conditioned
solve, a Loewner rank mismatch) through its own loggers, which do not propagate to Python's
root logger and are printed, not raised.  Every call into pyMOR runs inside
:func:`pymor_warnings`, which takes those records (WARNING and above) for the duration of the
call and re-issues each as a ``MorbenchWarning`` -- so
:func:`morbench.core.reduction_result.run_and_collect`
puts them on the reduction result and the results row says them.
"""

from __future__ import annotations

import importlib
import importlib.util
import logging
import math
import threading
import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import control as ct
import numpy as np

from morbench.core.errors import MorbenchError, MorbenchWarning

__all__ = ["INSTALL_HINT", "PYMOR_AVAILABLE", "PYMOR_REASON", "irka_convergence", "pymor_attr",
           "pymor_model", "pymor_warnings", "to_statespace"]

INSTALL_HINT = "pip install 'morbench[peers]'"


def _find_pymor() -> tuple[bool, str]:
    try:
        found = importlib.util.find_spec("pymor") is not None
    except (ImportError, ValueError):  # pragma: no cover - broken installs
        found = False
    return (True, "") if found else (False, f"pyMOR is not installed: {INSTALL_HINT}")


PYMOR_AVAILABLE, PYMOR_REASON = _find_pymor()


def pymor_attr(module: str, attr: str, reducer: str) -> Any:
    """Import ``pymor.<module>.<attr>`` or raise the plugin's 'unavailable' error."""
    try:
        mod = importlib.import_module(f"pymor.{module}")
    except ImportError as e:
        raise MorbenchError(
            f"reducer '{reducer}' is unavailable (pyMOR could not be imported: {e}): {INSTALL_HINT}"
        ) from None
    if not hasattr(mod, attr):
        raise MorbenchError(
            f"reducer '{reducer}' is unavailable: the installed pyMOR has no {module}.{attr}; "
            "upgrade with pip install -U pymor"
        )
    return getattr(mod, attr)


class _Collect(logging.Handler):
    """Keeps the records it is given (WARNING and above)."""

    def __init__(self) -> None:
        super().__init__(level=logging.WARNING)
        self.records: list[logging.LogRecord] = []

    def emit(self, record: logging.LogRecord) -> None:
        self.records.append(record)


_CAPTURE_LOCK = threading.RLock()


def _pymor_loggers() -> dict[str, logging.Logger]:
    return {n: lg for n, lg in list(logging.root.manager.loggerDict.items())
            if (n == "pymor" or n.startswith("pymor.")) and isinstance(lg, logging.Logger)}


@contextmanager
def pymor_warnings(source: str) -> Iterator[list[str]]:
    """Re-issue pyMOR's log records of the block (WARNING and above) as ``MorbenchWarning``.

    For the duration of the block every ``pymor.*`` logger hands its records to one collecting
    handler instead of pyMOR's stream handlers, so pyMOR prints nothing of its own; its INFO
    chatter (below WARNING) is dropped.  pyMOR's loggers do not propagate and
    :func:`pymor.core.logger.getLogger` resets a logger's handlers each time it is called (some
    pyMOR functions call it at run time), so the block also routes loggers (re)made inside it,
    through ``pymor.core.logger.default_handler``.  On exit every pyMOR logger gets its own
    handlers back (pyMOR's defaults for loggers made inside the block) and levels are never
    touched: Python's logging outside the block is as the user left it.  Each record becomes
    ``"<source>: pyMOR <logger>: <message>"``, issued with :func:`warnings.warn` as a
    :class:`MorbenchWarning` after the block (also when it raised); the block gets the list of
    those messages.  Nested blocks re-issue each record once (the innermost), and calls from
    several threads are serialized.  Without pyMOR the block runs unchanged.

    Parameters
    ----------
    source : str
        Who called pyMOR (a reducer's name), the first word of each warning.
    """
    messages: list[str] = []
    try:
        plog = importlib.import_module("pymor.core.logger")
    except ImportError:
        yield messages
        return
    with _CAPTURE_LOCK:
        handler = _Collect()
        saved = {n: list(lg.handlers) for n, lg in _pymor_loggers().items()}
        for lg in _pymor_loggers().values():
            lg.handlers = [handler]
        default_handler = plog.default_handler
        plog.default_handler = lambda filename=None: [handler]
        try:
            yield messages
        finally:
            plog.default_handler = default_handler
            for n, lg in _pymor_loggers().items():
                lg.handlers = saved[n] if n in saved else default_handler()
            for rec in handler.records:
                msg = " ".join(rec.getMessage().split())
                messages.append(f"{source}: pyMOR {rec.name.removeprefix('pymor.')}: {msg}")
            for m in dict.fromkeys(messages):
                warnings.warn(m, MorbenchWarning, stacklevel=3)


def to_statespace(rom: Any) -> ct.StateSpace:
    """A pyMOR LTIModel as a python-control StateSpace (descriptor E folded into A, B)."""
    a, b, c, d, e = rom.to_abcde_matrices(format="dense")
    a, b, c = (np.real_if_close(np.asarray(m)) for m in (a, b, c))
    d = np.zeros((c.shape[0], b.shape[1])) if d is None else np.real_if_close(np.asarray(d))
    if e is not None:
        e = np.real_if_close(np.asarray(e))
        try:
            a, b = np.linalg.solve(e, a), np.linalg.solve(e, b)
        except np.linalg.LinAlgError:
            raise MorbenchError(
                "the reduced descriptor model has a singular E (an improper part); try a lower "
                "order"
            ) from None
    if any(np.iscomplexobj(m) for m in (a, b, c, d)):
        raise MorbenchError("pyMOR returned a complex model; this plugin needs a real one")
    return ct.ss(np.asarray(a, float), np.asarray(b, float), np.asarray(c, float),
                 np.asarray(d, float))


def pymor_model(plant: Any, reducer: str) -> Any:
    """The plant as a pyMOR ``LTIModel``: sparse plants keep their sparse matrices."""
    from morbench.core.plants import SparsePlant
    from morbench.core.systems import as_ss

    lti = pymor_attr("models.iosys", "LTIModel", reducer)
    if isinstance(plant, SparsePlant):
        return plant.to_pymor()
    s = as_ss(plant)
    return lti.from_matrices(np.asarray(s.A), np.asarray(s.B), np.asarray(s.C), np.asarray(s.D))


def irka_convergence(reductor: Any, tol: float, source: str, fix: str
                     ) -> tuple[bool, int | None, list[float]]:
    """Whether pyMOR's IRKA met ``tol``: ``(converged, iterations, criterion history)``.

    pyMOR's ``IRKAReductor.reduce`` returns its last iterate without a word when ``maxit`` runs
    out; its ``conv_crit`` history says so.  A :class:`MorbenchWarning` naming ``fix`` is
    issued when the last criterion is not below ``tol``.
    """
    conv = [float(x) for x in (getattr(reductor, "conv_crit", None) or [])]
    its = len(conv) or None
    converged = bool(conv) and conv[-1] < tol
    if not converged:
        warnings.warn(
            f"{source}: pyMOR's IRKA did not converge in {its} iteration(s) (last criterion "
            f"{conv[-1] if conv else math.nan:.3g} >= tol {tol:g}); the model is the last "
            f"iterate ({fix})",
            MorbenchWarning, stacklevel=3,
        )
    return converged, its, conv
