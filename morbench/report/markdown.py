"""GitHub Markdown tables of pandas frames, the one table writer every results page uses.

Its own module (not the results orchestrator's) so that the rooms that print tables
(identification, the studies, the benchmark report) import it without importing the writer of
results/ that runs them.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import pandas as pd

from morbench.core.floors import floored_text

__all__ = ["markdown_table"]


def _fmt(v: Any, digits: int = 4) -> str:
    if isinstance(v, bool) or v is None:
        return "" if v is None else ("yes" if v else "**no**")
    if isinstance(v, float):
        if math.isnan(v):
            return "—"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return f"{v:.{digits}g}"
    if isinstance(v, list):
        return "[" + ", ".join(_fmt(x, 6) for x in v) + "]"
    return str(v).replace("|", "\\|").replace("\n", " ")


def markdown_table(df: pd.DataFrame,
                   formats: dict[str, str | Callable[[float], str]] | None = None) -> str:
    """A GitHub Markdown table of ``df``.

    Written here rather than with ``DataFrame.to_markdown`` to avoid a dependency on
    ``tabulate`` for ten lines of string joining, and to format dB values to a fixed 2 decimals.
    A format is a format spec or a function of the (finite) value.  A column of
    :data:`morbench.core.floors.FLOORED_COLUMNS` prints its values at the rounding floor as
    ``"< 1e-10"``.
    """
    formats = formats or {}
    cols = list(df.columns)
    lines = ["| " + " | ".join(cols) + " |", "|" + "|".join("---" for _ in cols) + "|"]
    for _, row in df.iterrows():
        cells = []
        for c in cols:
            v = row[c]
            f = formats.get(c)
            floored = floored_text(c, v)
            if floored is not None:
                cells.append(floored)
            elif f and isinstance(v, float) and math.isfinite(v):
                cells.append(f(v) if callable(f) else format(v, f))
            else:
                cells.append(_fmt(v))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
