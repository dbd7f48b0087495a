"""Long records in ``diagnose``: rank on a bounded window, refit the winner on the whole record.

A diagnosis fits the model as given, two linear refits, every catalogue effect and (with
``auto``) both holds, each by output error; its baseline ``compare`` estimates the noise and
distortion levels.  All of that grows with the record: on 10^6 samples it did not finish in
10 minutes.  Above :data:`WHOLE_LIMIT` samples the rule is:

1. the candidates are ranked on one contiguous window of :data:`RANK_SAMPLES` samples, the one
   of the record's consecutive non-overlapping windows whose input has the largest variance
   (a contiguous window keeps the input's hold, ZOH or FOH, exact; a decimated record would
   not be held the same way between its samples);
2. the winner (the model after ``--add`` when given, else the lowest-BIC significant
   candidate, else the same-order linear refit) is refitted by output error on the whole
   record, started from its window fit, and scored there (SER overall and per band, beside
   the model as given simulated under the same hold).

``out["long_record"]`` says the rule, the window and the whole-record numbers; ``diagnose``'s
text output prints the rule.  Records of at most :data:`WHOLE_LIMIT` samples are diagnosed
whole, as before.
"""

from __future__ import annotations

import json
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from morbench.core.paths import atomic_write_text
from morbench.core.score import ser_db

from .data import Data

__all__ = ["RANK_SAMPLES", "WHOLE_LIMIT", "diagnose_long", "ranking_window", "window_of"]

#: Longest record diagnosed whole (``benchmarks/test_bench_diagnose.py`` times 1e5).
WHOLE_LIMIT = 100_000
#: Samples on which a longer record's candidates are ranked.  On 10^6 samples (two cores
#: shared with five other jobs) ranking on 5e4 took 29 s and the whole-record refit 10 s;
#: ranking on 1e5 brought the total to 110 s, too close to the 120 s target.
RANK_SAMPLES = 50_000


def ranking_window(data: Data, limit: int | None = None,
                   whole: int | None = None) -> tuple[int, int] | None:
    """``(start, stop)`` of the ranking window of a record longer than ``whole`` samples, or
    None for a record diagnosed whole: of the consecutive windows ``[k limit, (k+1) limit)``
    (the last one ending at the record's end), the one whose input has the largest variance.
    ``limit`` and ``whole`` default to :data:`RANK_SAMPLES` and :data:`WHOLE_LIMIT`."""
    limit = RANK_SAMPLES if limit is None else int(limit)
    whole = WHOLE_LIMIT if whole is None else int(whole)
    n = data.n
    if n <= max(whole, limit):
        return None
    starts = list(range(0, n - limit + 1, limit))
    if starts[-1] != n - limit:
        starts.append(n - limit)
    u = data.u[:, 0]
    var = [float(np.var(u[s:s + limit])) for s in starts]
    s = starts[int(np.argmax(var))]
    return s, s + limit


def window_of(data: Data, window: tuple[int, int]) -> Data:
    """``data`` restricted to the samples ``window = (start, stop)`` (its hold kept)."""
    i0, i1 = window
    return replace(data, t=data.t[i0:i1], u=data.u[i0:i1], y=data.y[i0:i1],
                   source=f"{data.source}[{i0}:{i1}]")


def _winner(out: dict[str, Any]):
    """The window's winning fit and its label (see the module's rule, step 2)."""
    fits = out.fits
    if "after" in fits:
        return fits["after"], "the model after --add"
    sig = [c for c in out["candidates"] if c.get("applicable") and c.get("significant")]
    if sig:
        best = min(sig, key=lambda c: c["bic"])
        return fits[best["kind"]], f"+{best['kind']} (the lowest-BIC significant candidate)"
    return fits["linear_refit"], "the same-order linear refit (no significant candidate)"


def diagnose_long(run, data: Data, model: Any, window: tuple[int, int], *,
                  save: str | Path | None = None, max_nfev: int = 120,
                  **kwargs: Any) -> dict[str, Any]:
    """``run`` (:func:`morbench.diagnosis.diagnose`) on ``data[window]``, then the winner
    refitted and scored on the whole ``data`` (the module's rule).  ``save`` writes the
    whole-record model after ``add`` (atomically)."""
    from .refit import band_sers, refit_under

    i0, i1 = window
    part = window_of(data, window)
    t_start = time.perf_counter()
    out = run(part, model, save=None, max_nfev=max_nfev, **kwargs)
    t_ranked = time.perf_counter()
    hold = out["intersample"]["chosen"]
    u, y = data.siso("diagnose")
    dt = data.dt
    best, label = _winner(out)
    whole = refit_under(best, u, y, dt, hold, max_nfev)
    t_whole = time.perf_counter()
    given = out.compares["baseline"].model
    given_ser = None  # the model as given, from rest (the Duffing model needs its x0)
    if given.effect("cubic_stiffness") is None:
        given_ser = ser_db(y, y - given.simulate(u, dt, hold)[0][:, 0])
    bands = [b["band"] for b in out["baseline"]["bands"]]
    t0, t1 = float(data.t[i0]), float(data.t[i1 - 1])
    rule = (f"long record: {data.n:,} samples; candidates ranked on samples {i0:,}..{i1 - 1:,} "
            f"(t = {t0:.6g}..{t1:.6g} s, {i1 - i0:,} samples: the window of largest input "
            f"variance); the winner, {label}, refitted on the whole record: SER "
            f"{ser_db(y, whole.residual):.2f} dB")
    out["data"]["n_samples_ranked"] = i1 - i0
    out["data"]["n_samples"] = data.n
    out["data"]["source"] = data.source
    out["long_record"] = {
        "rule": rule,
        "rank_samples": i1 - i0,
        "window": {"start": i0, "stop": i1, "t": [t0, t1]},
        "winner": label,
        "seconds": {"ranking": t_ranked - t_start, "whole_record_refit": t_whole - t_ranked},
        "whole_record": {
            "model": whole.model.to_spec(), "ser_db": ser_db(y, whole.residual),
            "given_ser_db_from_rest": given_ser, "bic": whole.bic, "converged": whole.converged,
            "uncertainty": whole.uncertainty, "hold": hold,
            "bands": band_sers(y, whole.residual, dt, bands),
        },
    }
    out.fits["whole_record"] = whole
    if "after" in out.fits:
        out["model"] = whole.model.to_spec()
        if save is not None:
            out["saved"] = str(atomic_write_text(Path(save), json.dumps(out["model"], indent=2)
                                                 + "\n", option="--save"))
    return out
