"""Checks of the printed thesis numbers against live computation.

The source is OCR text of a 1993 thesis; where a printed number cannot be reproduced this module
recomputes the evidence (see ``results/evidence.md``, written by ``morbench results``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from morbench.core.plugins import get_reducer
from morbench.core.systems import coefficients, tf_from_spec
from morbench.reduction.cases import Case

__all__ = ["br_reproduction"]


def br_reproduction(case: Case, plant: str | None = None, model: str = "BR") -> dict[str, Any]:
    """Compare ``bt-matchdc`` of the case's plant with the printed balanced-realization model.

    The printed numerators of H1..H5 omit the s^r (feedthrough) coefficient of MODRED's
    matched-DC model; the printed coefficients are compared with the computed ones of the same
    powers of s, and the dropped coefficient is reported.

    Returns
    -------
    dict
        ``den_rel_max`` and ``num_rel_max`` (largest relative deviations), ``num_rel_printed_max``
        (the same against the digits exactly as printed, which differs only where an OCR slip
        was corrected), ``dropped`` (the computed coefficient missing from print, or None), and
        the computed and printed coefficient lists.
    """
    sys_plant = case.plants[plant or case.default_plant]
    red = get_reducer("bt-matchdc").reduce(sys_plant, case.order)
    num_c, den_c = coefficients(red)
    pm = case.model(model)
    num_p, den_p = coefficients(pm.system)
    num_pp, _ = coefficients(tf_from_spec(pm.printed_spec or pm.spec))

    def rel(c: np.ndarray, p: np.ndarray) -> float:
        c = c[-p.size :]
        return float(np.max(np.abs(c - p) / np.maximum(np.abs(p), 1e-300)))

    dropped = float(num_c[0]) if num_c.size > num_p.size else None
    return {
        "case": case.name,
        "plant": plant or case.default_plant,
        "model": model,
        "eq": pm.eq,
        "den_rel_max": rel(den_c, den_p) if den_c.size == den_p.size else float("inf"),
        "num_rel_max": rel(num_c, num_p) if num_c.size >= num_p.size else float("inf"),
        "num_rel_printed_max": rel(num_c, num_pp) if num_c.size >= num_pp.size else float("inf"),
        "dropped": dropped,
        "num_computed": num_c.tolist(),
        "den_computed": den_c.tolist(),
        "num_printed": num_pp.tolist(),
        "den_printed": den_p.tolist(),
    }
