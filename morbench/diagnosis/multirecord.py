"""diagnose on several records of one system: which effect makes repeated experiments agree.

Denery (NASA TN D-6468, 1971, section 6.1.4) identified eight maneuvers of one aircraft and read
the model error off the scatter of the parameters across maneuvers: an effect that is really
there (an initial state, a trim input bias) makes the estimates of repeated experiments agree
once it is estimated, while a spurious one only fits noise.  This module runs the public
:func:`morbench.diagnosis.diagnose` on every record and, for the linear refit and for each
candidate effect, gathers the fitted model's parameters (monic denominator, numerator) across
records:

* ``scatter``: the relative parameter scatter, the mean over parameters of
  ``var_records(theta_i) / mean_records(theta_i)^2``
  (:func:`morbench.identification.scatter.relative_scatter`, the measure of ``morbench
  scatter``);
* ``scatter_ratio``: that over the linear refit's (below 1: the effect makes the records agree);
* ``delta_bic``: the BIC improvement over the linear refit summed over the records (independent
  records: the joint likelihood), and on how many records the single-record rule calls it
  significant;
* ``ser_gain_db``: the mean SER gain over the linear refit.

Effects are ranked by the summed ``delta_bic`` (the joint evidence of the residual); the verdict
names the first and says whether it also makes the records agree.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from morbench.core.errors import MorbenchError
from morbench.identification.scatter import relative_scatter

from .data import Data, load_csv
from .diagnose import SIGNIFICANT_DBIC, diagnose

__all__ = ["SCATTER_RULE", "diagnose_records", "load_records"]

SCATTER_RULE = (
    "scatter = mean over the model's parameters (monic denominator, numerator) of "
    "var(across records) / mean(across records)^2; scatter_ratio = an effect's scatter over the "
    "linear refit's; effects ranked by the BIC improvement over the linear refit summed over "
    "the records"
)


def load_records(paths: Sequence[str | Path], dt: float | None = None) -> list[Data]:
    """Read several CSV records; refuse a repeated file or an empty record, naming it."""
    paths = [str(p) for p in paths]
    if len(set(paths)) != len(paths):
        raise MorbenchError("a record is named twice; give each record of the system once")
    out = []
    for i, p in enumerate(paths):
        try:
            out.append(load_csv(p, dt=dt))
        except MorbenchError as e:
            raise MorbenchError(f"record {i + 1} of {len(paths)}: {e}") from None
    return out


def _theta(spec: dict[str, Any]) -> np.ndarray:
    den = np.asarray(spec["den"], dtype=float)
    num = np.asarray(spec["num"], dtype=float) / den[0]
    return np.concatenate([den[1:] / den[0], num])


def diagnose_records(records: Sequence[Data | str | Path], model: Any, *,
                     kinds: list[str] | None = None, intersample: str | None = None,
                     max_nfev: int = 120) -> dict[str, Any]:
    """Diagnose every record and rank the effects by the joint residual and the scatter.

    Parameters
    ----------
    records : two or more :class:`Data` (or CSV paths) of one system, one input and one output.
    model : the model as given (as :func:`diagnose`).
    kinds, intersample, max_nfev : passed to :func:`diagnose` for every record.

    Returns
    -------
    dict
        ``records`` (per record: source, samples, the linear refit's and each candidate's SER),
        ``linear_refit`` (``scatter``), ``candidates`` (per effect: ``scatter``,
        ``scatter_ratio``, ``delta_bic``, ``significant_records``, ``ser_gain_db``, the fitted
        effect parameters per record), ``rule`` and ``verdict``.

    Raises
    ------
    MorbenchError
        Fewer than two records, an empty record (named), records of different channel counts.
    """
    if len(records) < 2:
        raise MorbenchError("several-record diagnose needs two or more records of one system")
    data = []
    for i, r in enumerate(records):
        if isinstance(r, str | Path):
            r = load_records([r])[0]
        if r.n == 0:
            raise MorbenchError(f"record {i + 1} ({r.source}) is empty; give a record with "
                                "samples or leave it out")
        data.append(r)
    shapes = {(d.ninputs, d.noutputs) for d in data}
    if len(shapes) > 1:
        raise MorbenchError("the records have different numbers of inputs or outputs; give "
                            "records of one system")
    runs = [diagnose(d, model, kinds=kinds, intersample=intersample, max_nfev=max_nfev)
            for d in data]
    base = np.array([_theta(r["linear_refit"]["same_order"]["spec"]) for r in runs])
    s0 = relative_scatter(base)
    per_kind: dict[str, list[dict[str, Any]]] = {}
    for r in runs:
        for c in r["candidates"]:
            if c["applicable"]:
                per_kind.setdefault(c["kind"], []).append(c)
    cands = []
    for kind, cs in per_kind.items():
        if len(cs) != len(runs):  # not applicable on every record: no scatter across all
            continue
        th = np.array([_theta(c["spec"]) for c in cs])
        s = relative_scatter(th)
        cands.append({
            "kind": kind,
            "scatter": s,
            "scatter_ratio": s / s0 if s0 > 0 else float("nan"),
            "delta_bic": float(sum(c["delta_bic"] for c in cs)),
            "significant_records": int(sum(bool(c["significant"]) for c in cs)),
            "ser_gain_db": float(np.mean([c["gain_db"] for c in cs])),
            "params": [c["params"] for c in cs],
        })
    cands.sort(key=lambda c: -c["delta_bic"])
    return {
        "n_records": len(runs),
        "records": [{"source": d.source, "n_samples": d.n,
                     "linear_refit_ser_db": r["linear_refit"]["same_order"]["ser_db"],
                     "candidates_ser_db": {c["kind"]: c["ser_db"] for c in r["candidates"]
                                           if c["applicable"]}}
                    for d, r in zip(data, runs, strict=True)],
        "linear_refit": {"scatter": s0},
        "candidates": cands,
        "rule": SCATTER_RULE,
        "verdict": _verdict(cands, len(runs)),
    }


def _verdict(cands: list[dict[str, Any]], n: int) -> str:
    if not cands:
        return "no effect applies to every record"
    c = cands[0]
    if c["delta_bic"] < SIGNIFICANT_DBIC:
        return (f"no effect improves the joint fit of the {n} records (best: {c['kind']}, "
                f"summed delta BIC {c['delta_bic']:.1f} < {SIGNIFICANT_DBIC:g})")
    agree = ("and makes the records agree" if c["scatter_ratio"] < 1 else
             "but does not make the records agree")
    return (f"{c['kind']}: summed delta BIC {c['delta_bic']:.0f} over {n} records (significant "
            f"on {c['significant_records']}), {agree} (parameter scatter x "
            f"{c['scatter_ratio']:.3g} of the linear refit's)")


def text(res: dict[str, Any]) -> str:
    """The CLI's table."""
    lines = [f"{res['n_records']} records; linear refit parameter scatter "
             f"{res['linear_refit']['scatter']:.3g}",
             f"  {'effect':<16} {'sum dBIC':>9} {'signif.':>8} {'SER gain':>9} "
             f"{'scatter':>10} {'x refit':>8}"]
    for c in res["candidates"]:
        lines.append(f"  {c['kind']:<16} {c['delta_bic']:>9.1f} "
                     f"{c['significant_records']:>4}/{res['n_records']:<3} "
                     f"{c['ser_gain_db']:>7.2f}dB {c['scatter']:>10.3g} "
                     f"{c['scatter_ratio']:>8.3g}")
    lines.append(res["verdict"])
    return "\n".join(lines)


def run_cli(args: Any) -> int:
    """``morbench diagnose A.csv B.csv ... --model M`` (the hook in ``diagnosis/cli.py``)."""
    from morbench.core.output import emit

    from .compare import check_intersample

    if args.model is None:
        raise MorbenchError("give --model with the records (JSON spec, file or "
                            "CASE:published:NAME)")
    for opt in ("add", "save", "report", "plot"):
        if getattr(args, opt, None):
            raise MorbenchError(f"--{opt} works on one record; diagnose the records together "
                                f"without it, then --{opt} on one of them")
    dt = None
    if args.dt is not None:
        from .data import parse_dt

        dt = parse_dt(args.dt)
    res = diagnose_records(load_records(args.data, dt=dt), args.model,
                           intersample=None if args.intersample is None
                           else check_intersample(args.intersample))
    emit(res, args.json, text(res))
    return 0
