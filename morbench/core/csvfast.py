"""A fast path for the numeric body of a CSV file: numpy's C reader (:func:`numpy.loadtxt`).

:func:`morbench.diagnosis.data.load_csv` reads a record line by line with Python's ``float``
so that each refusal names its line; on 10^6 lines that cost 4 s, more than the whole ``fit``
(a long record).  :func:`numeric_rows` parses the same lines with numpy's C reader
and returns ``None`` whenever they are anything but a plain table of numbers with the expected
number of fields per line, so that the caller's line-by-line loop then runs and says what is
wrong.  The values are Python's ``float`` of each field, bit for bit (checked on 5 x 10^5
random 3- to 25-digit fields in ``tests/test_longrecord.py``); a field ``float`` refuses is
never a number here (no comments, no quoting, only the characters of decimal numbers, inf and
nan pass the first check).
"""

from __future__ import annotations

import re

import numpy as np

__all__ = ["numeric_rows"]

_PLAIN = re.compile(r"[0-9eE+\-.,\sinfatyINFATY]*")


def numeric_rows(body: list[str], ncols: int) -> np.ndarray | None:
    """``(len(body), ncols)`` floats from the data lines ``body``, or ``None`` (read them line
    by line) when a line is not ``ncols`` plain numbers separated by commas."""
    if not body or ncols < 1:
        return None
    text = "\n".join(body)
    if not text.strip() or text.count(",") != len(body) * (ncols - 1) or not _PLAIN.fullmatch(text):
        return None
    try:
        arr = np.loadtxt(body, delimiter=",", dtype=float, comments=None,
                         quotechar=None, ndmin=2)
    except ValueError:
        return None
    return arr if arr.shape == (len(body), ncols) else None
