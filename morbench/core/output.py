"""How commands print a result: JSON (non-finite numbers as null) or the human text.

Shared by every command-line front end (``morbench.cli``, the diagnosis commands), so none of
them imports another's privates.
"""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np

__all__ = ["emit", "json_safe"]


def json_safe(v: Any) -> Any:
    """JSON-safe values: non-finite floats become null, numpy scalars become Python ones."""
    if isinstance(v, dict):
        return {k: json_safe(x) for k, x in v.items()}
    if isinstance(v, list | tuple):
        return [json_safe(x) for x in v]
    if isinstance(v, np.generic):
        v = v.item()
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def emit(obj: Any, as_json: bool, text: str) -> None:
    """Print ``obj`` as indented JSON when ``as_json``, else ``text``."""
    if as_json:
        print(json.dumps(json_safe(obj), indent=2, allow_nan=False))
    else:
        print(text)
