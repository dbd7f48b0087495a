"""The bridge to pyMOR (optional extra ``morbench[peers]``): import on demand, models both ways.

Used by the pyMOR peer reducers and by the reducers that hand a large sparse plant to pyMOR's
low-rank solvers (``bt`` through :class:`pymor.reductors.bt.BTReductor`).  pyMOR is imported
only when called, so importing this module never needs it.
"""

from __future__ import annotations

import importlib
import importlib.util
from typing import Any

import control as ct
import numpy as np

from .errors import MorbenchError

__all__ = ["INSTALL_HINT", "PYMOR_AVAILABLE", "PYMOR_REASON", "pymor_attr", "pymor_model",
           "to_statespace"]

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
    try:  # keep pyMOR's INFO logging out of the benchmark's output
        from pymor.core.logger import set_log_levels

        set_log_levels({"pymor": "WARNING"})
    except ImportError:  # pragma: no cover
        pass
    return getattr(mod, attr)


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
    from .plants import SparsePlant
    from .systems import as_ss

    lti = pymor_attr("models.iosys", "LTIModel", reducer)
    if isinstance(plant, SparsePlant):
        return plant.to_pymor()
    s = as_ss(plant)
    return lti.from_matrices(np.asarray(s.A), np.asarray(s.B), np.asarray(s.C), np.asarray(s.D))
