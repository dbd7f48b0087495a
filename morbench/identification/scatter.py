"""Which effect makes repeated experiments agree: the parameter scatter across records.

Denery (NASA TN D-6468, 1971, section 6.1.4) identified eight maneuvers of one aircraft and read
the model error off the scatter of the parameters across maneuvers: an effect that is really
there (an initial state, a trim input bias) makes the estimates of repeated experiments agree
once it is estimated, while a spurious one only fits noise.  :func:`relative_scatter` is the
measure (``morbench scatter`` and the several-record ``diagnose``,
:mod:`morbench.diagnosis.multirecord`); :func:`effect_scatter` ranks Denery's effects by it,
each record identified by the combined algorithm (:func:`morbench.identification.quasilin.fit`).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from morbench.core.canonical import denery_structure
from morbench.core.errors import MorbenchError
from morbench.identification.quasilin import fit, uniform_dt

__all__ = ["effect_scatter", "relative_scatter"]


def relative_scatter(estimates: np.ndarray) -> float:
    """Mean over parameters of ``var(across records) / mean(across records)^2``.

    ``estimates`` is (records, parameters); NaN with fewer than two records.  The scatter
    measure of section 6.1.4's repeated maneuvers (``morbench scatter`` and the several-record
    ``diagnose``).
    """
    e = np.asarray(estimates, dtype=float)
    if e.ndim != 2 or e.shape[0] < 2:
        return float("nan")
    return float(np.mean(e.var(axis=0) / np.maximum(e.mean(axis=0) ** 2, 1e-300)))


def effect_scatter(records, order: int = 2, effects=None, *, reading: str = "average",
                   switch: int = 2, structure=None) -> pd.DataFrame:
    """For each candidate effect, the parameter scatter across records and the residual.

    ``records`` are (t, u, y) of one system.  Every candidate (``none``, ``initial-state``,
    ``input-bias``, ``initial-state+input-bias``) is identified on every record by the combined
    algorithm; the table gives the mean over parameters of the scatter (variance across
    records / squared mean), its ratio to ``none``, the mean residual M.S.E. and its ratio, and
    the non-convergence count, best scatter reduction first.  An effect that makes repeated
    experiments agree is physical evidence, not only a better fit.
    """
    if not records:
        raise MorbenchError("give at least two records of the system")
    for i, rec in enumerate(records):
        if len(rec[0]) == 0 or len(rec[2]) == 0:
            raise MorbenchError(f"record {i + 1} is empty; give a record with samples")
    if len(records) < 2:
        raise MorbenchError("the scatter across records needs at least two records")
    effects = effects or {
        "none": {}, "initial-state": {"estimate_x0": True}, "input-bias": {"estimate_bias": True},
        "initial-state+input-bias": {"estimate_x0": True, "estimate_bias": True},
    }
    st = denery_structure(tuple(structure) if structure is not None else (order,))
    if st.n != order:
        raise MorbenchError(f"the canonical structure {list(st.p)} sums to {st.n}, not the "
                            f"order {order}")
    out = []
    for name, opts in effects.items():
        ests, mses, bad = [], [], 0
        for t, u, y in records:
            dt = uniform_dt(t)
            r = fit(dt, u, y, st, schedule="combined", switch=switch, reading=reading, **opts)
            if not r.converged:
                bad += 1
                continue
            ests.append(r.theta)
            mses.append(float(np.mean(r.residual_mse)))
        scatter = relative_scatter(np.array(ests).reshape(len(ests), -1))
        out.append({"effect": name, "scatter": scatter, "residual_mse": float(np.mean(mses))
                    if mses else np.nan, "non-converged": bad})
    df = pd.DataFrame(out)
    base = df.loc[df["effect"] == "none"].iloc[0] if (df["effect"] == "none").any() else None
    if base is not None:
        df["scatter / none"] = df["scatter"] / base["scatter"]
        df["residual / none"] = df["residual_mse"] / base["residual_mse"]
    return df.sort_values("scatter").reset_index(drop=True)
