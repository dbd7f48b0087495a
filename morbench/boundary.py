"""What the CLI says when a command fails in a way no check foresaw: one line, exit status 2.

:func:`morbench.cli.main` catches every exception that reaches it.  A
:class:`~morbench.errors.MorbenchError` is the user's problem and says so itself; the rest are
sorted here into a file-system failure (the path and the system's reason), a numerical failure
(the data or model is beyond what the solvers handle: rescale it), memory, an interrupt, or an
internal error (a bug: the line says how to get the traceback, ``MORBENCH_DEBUG=1``).
"""

from __future__ import annotations

import numpy as np

__all__ = ["failure_line"]

_DEBUG = "rerun with MORBENCH_DEBUG=1 for the traceback"


def _where(e: BaseException) -> str:
    """``module.py:line`` of the innermost frame inside morbench (for the bug report)."""
    tb, where = e.__traceback__, ""
    while tb is not None:
        f = tb.tb_frame.f_code.co_filename
        if "morbench" in f or "reducers" in f or "identifiers" in f:
            where = f"{f.rsplit('/', 1)[-1]}:{tb.tb_lineno}"
        tb = tb.tb_next
    return where


def _short(e: BaseException, limit: int = 200) -> str:
    text = " ".join(str(e).split()) or type(e).__name__
    return text if len(text) <= limit else text[: limit - 3] + "..."


def failure_line(e: BaseException) -> str:
    """The one line printed for an exception that reached the CLI boundary."""
    if isinstance(e, KeyboardInterrupt):
        return "morbench: interrupted; nothing more was written"
    if isinstance(e, OSError):
        path = e.filename if e.filename is not None else ""
        reason = e.strerror or _short(e)
        what = f"{path}: " if path else ""
        return (f"morbench: error: file system: {what}{reason}; check the path, its folder and "
                "the free space, then run again")
    if isinstance(e, MemoryError):
        return ("morbench: error: out of memory (the request is too large for this machine); "
                "use a shorter record, a lower order or fewer runs")
    at = _where(e)
    at = f" at {at}" if at else ""
    if isinstance(e, ArithmeticError | np.linalg.LinAlgError | FloatingPointError):
        return (f"morbench: error: numerical failure ({type(e).__name__}{at}: {_short(e)}); "
                "the data or model is outside what the solvers handle: rescale time or "
                f"amplitudes, or lower the order ({_DEBUG})")
    if isinstance(e, ValueError) and ("inf" in str(e) or "NaN" in str(e) or "nan" in str(e)):
        return (f"morbench: error: numerical failure ({type(e).__name__}{at}: {_short(e)}); "
                "non-finite numbers appeared: rescale time or amplitudes of the data or model "
                f"({_DEBUG})")
    return (f"morbench: error: internal error ({type(e).__name__}{at}: {_short(e)}); this is a "
            f"bug, please report it ({_DEBUG})")
