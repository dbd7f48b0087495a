"""What the CLI says when a command fails in a way no check foresaw: one line, exit status 2.

:func:`morbench.cli.main` catches every exception that reaches it.  A
:class:`~morbench.core.errors.MorbenchError` is the user's problem and says so itself; the rest are
sorted here into a file-system failure (the path and the system's reason), a numerical failure
(the data or model is beyond what the solvers handle: rescale it), memory, an interrupt, or an
internal error (a bug: the line says how to get the traceback, ``MORBENCH_DEBUG=1``).
"""

from __future__ import annotations

import os
import sys
from collections.abc import Iterator
from contextlib import contextmanager, suppress

import numpy as np

__all__ = ["failure_line", "native_stdout_silenced"]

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


@contextmanager
def native_stdout_silenced() -> Iterator[None]:
    """Send what compiled code writes straight to file descriptor 1 to ``os.devnull``.

    LAPACK's ``xerbla`` prints "On entry to DLASCL parameter number 4 had an illegal value" on
    the process's standard output before numpy raises ``LinAlgError``; that line would be mixed
    into a command's JSON or text.  Python's own output keeps going where ``sys.stdout`` goes
    (a new stream over a copy of the real descriptor when ``sys.stdout`` is the terminal or a
    pipe), so only the native lines disappear.  Nothing changes when descriptors cannot be
    duplicated.
    """
    try:
        sys.stdout.flush()
        real = sys.stdout.fileno() == 1
    except (AttributeError, OSError, ValueError):
        real = False
    try:
        saved = os.dup(1)
        devnull = os.open(os.devnull, os.O_WRONLY)
    except OSError:
        yield
        return
    old = sys.stdout
    try:
        if real:
            sys.stdout = os.fdopen(os.dup(saved), "w", encoding=getattr(old, "encoding", None),
                                   errors=getattr(old, "errors", None))
        os.dup2(devnull, 1)
        yield
    finally:
        if real:
            try:
                sys.stdout.flush()
            except BrokenPipeError:  # the reader went away: main() reports nothing either
                pass
            with suppress(OSError):
                sys.stdout.close()
            sys.stdout = old
        os.dup2(saved, 1)
        os.close(saved)
        os.close(devnull)
