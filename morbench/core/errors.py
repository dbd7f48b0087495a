"""Exceptions raised by morbench.

Every error a user can cause (bad input, unknown names, orders out of range)
is a :class:`MorbenchError`.  The CLI turns it into one line on stderr and exit
status 2; library callers can catch it like any ``ValueError``.
"""

from __future__ import annotations


class MorbenchError(ValueError):
    """A problem with what the user asked for; the message names it and the fix."""


class UnknownNameError(MorbenchError, KeyError):
    """An unknown case, model, band or reducer name."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0]) if self.args else ""


class MorbenchWarning(UserWarning):
    """Something a method did that the user should know and that did not stop it
    (non-convergence, spurious poles, a bound not met, a fallback taken).  Issued with
    :func:`warnings.warn`, never silenced globally; filter it by category."""
