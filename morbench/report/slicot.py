"""The SLICOT collection's tables: ``results/slicot.md`` and ``results/slicot.csv``.

Per dense case (building, pde, cdplayer, heat, iss, beam) and order, every registered reducer
gets a row (:func:`morbench.reduction.mimo_rows.mimo_rows` on the case's ``full`` and ``dominant``
bands): the MIMO-capable ones scored (exact H-inf error by AB13DD, over ``sigma_{r+1}``, the
H2 error, band SER over all channels (Frobenius, eq. 3.2) in the full and the dominant band),
the others a row with the reason (``SISO only: ...``, ``unavailable: ...``).  A band-blind
reducer is one model scored in both bands (one row); a band-aware one (``uses_band``) is
reduced once per band and scored in that band (one row per band, the other SER ``-``).

Printed digits are deterministic: 3 significant digits, SER to 0.1 dB; an H-inf or H2 error
below ``1e-10 sigma_1`` is printed ``<1e-10 s1`` and an SER above 250 dB ``>250`` (the
rounding floor); run times are not written, so the same command writes the same bytes.  The
descriptor circuits (mna1, mna5) are listed with the reason they are not in the table.

The whole family took 131-137 s of CPU (4.5-10.5 min wall on two cores shared with five jobs,
one BLAS thread, pyMOR installed), far more than the ~2 minutes ``morbench results`` may add, so
it is written by ``make results-peers`` (``python -m morbench.report.slicot results``), with
pyMOR's ``irka`` scored when the extra is installed.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import Any

import pandas as pd

from morbench.core.mimo_score import hankel_singular_values_mimo
from morbench.core.plugins import available, get_reducer
from morbench.core.threads import single_threaded_blas
from morbench.reduction.matrixcase import all_matrix_cases, get_matrix_case
from morbench.reduction.mimo_rows import mimo_rows

__all__ = ["DENSE_CASES", "DESCRIPTOR_NOTE", "SLICOT_FIELDS", "slicot_table", "write_slicot"]

#: the cases with a dense standard form, in the collection's order
DENSE_CASES = ("building", "pde", "cdplayer", "heat", "iss", "beam")
#: columns of results/slicot.csv (and the table)
SLICOT_FIELDS = ["case", "reducer", "order", "band", "hinf_error", "hinf_over_sigma",
                 "h2_error", "ser_full_db", "ser_dominant_db", "note"]
#: why the descriptor circuits have no rows (docs/slicot.md has the evidence)
DESCRIPTOR_NOTE = (
    "mna1 (578 states) and mna5 (10,913) are descriptor plants with a singular E: morbench's "
    "reducers and scores need a standard (A, B, C, D) form and refuse them "
    "(`MatrixPlant.dense`). pyMOR's BTReductor fails on mna1 (dense Lyapunov solver: E "
    "singular, NaN); pyMOR's IRKAReductor reduces it (see docs/slicot.md).")
_FLOOR = 1e-10
_REFUSED = ("SISO only:", "unavailable:", "failed:")
#: the note of a SISO-only reducer on a 1 x 1 case: this table runs the MIMO-capable ones
_NOT_RUN = ("not run in this table: it scores the reducers that declare mimo = True (SISO "
            "reducers on the SISO cases of the collection are not done yet)")
_SER_CAP = 250.0


def _merge(rows: list[dict[str, Any]], case: str, siso: bool) -> list[dict[str, Any]]:
    """One row per band-blind (reducer, order); one per band for a band-aware reducer; one
    per refused (reducer, order)."""
    out: dict[tuple[str, int, str], dict[str, Any]] = {}
    for r in rows:
        refused = isinstance(r["note"], str) and r["note"].startswith(_REFUSED)
        aware = bool(getattr(get_reducer(r["reducer"]), "uses_band", False)) and not refused
        if siso and r["note"].startswith("SISO only:"):
            r = {**r, "note": _NOT_RUN}
        key = (r["reducer"], int(r["order"]), r["band_name"] if aware else "-")
        row = out.setdefault(key, {"case": case, "reducer": key[0], "order": key[1],
                                   "band": key[2], "hinf_error": r["hinf_error"],
                                   "hinf_over_sigma": r["hinf_over_bound"],
                                   "h2_error": r["h2_error"], "ser_full_db": math.nan,
                                   "ser_dominant_db": math.nan, "note": r["note"]})
        row[f"ser_{r['band_name']}_db"] = r["ser_f_db"]
    return list(out.values())


def slicot_table(cases: tuple[str, ...] = DENSE_CASES, reducers: list[str] | None = None
                 ) -> pd.DataFrame:
    """The rows of every case in ``cases`` (absent files are skipped), columns
    :data:`SLICOT_FIELDS`, plus ``sigma1`` (the plant's largest Hankel singular value)."""
    names = list(available()) if reducers is None else reducers
    frames = []
    for name in cases:
        case = get_matrix_case(name)
        if not case.available:
            continue
        siso = case.inputs == case.outputs == 1
        rows = _merge(mimo_rows(case, names, bands=["full", "dominant"]), name, siso)
        df = pd.DataFrame(rows, columns=SLICOT_FIELDS)
        df["sigma1"] = float(hankel_singular_values_mimo(case.load().statespace())[0])
        frames.append(df)
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame(
        columns=SLICOT_FIELDS + ["sigma1"])


def _err(x: float, s1: float) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "-"
    if math.isinf(x):
        return "inf"
    return "<1e-10 s1" if x < _FLOOR * s1 else f"{x:.3g}"


def _ratio(x: float) -> str:
    return "-" if math.isnan(x) else ("inf" if math.isinf(x) else f"{x:.3g}")


def _ser(x: float) -> str:
    return "-" if math.isnan(x) else (f">{_SER_CAP:.0f}" if x > _SER_CAP else f"{x:.1f}")


def _printed(df: pd.DataFrame) -> pd.DataFrame:
    out = df[SLICOT_FIELDS].copy().astype(object)
    for i, r in df.iterrows():
        out.at[i, "hinf_error"] = _err(r["hinf_error"], r["sigma1"])
        out.at[i, "h2_error"] = _err(r["h2_error"], r["sigma1"])
        out.at[i, "hinf_over_sigma"] = _ratio(r["hinf_over_sigma"])
        out.at[i, "ser_full_db"] = _ser(r["ser_full_db"])
        out.at[i, "ser_dominant_db"] = _ser(r["ser_dominant_db"])
        out.at[i, "note"] = " ".join(str(r["note"] or "").split()).replace("|", "/")
    return out


def _headline(df: pd.DataFrame) -> list[str]:
    """Per case and order: the scored reducer with the least H-inf error, and bt's."""
    lines = ["| case | r | least H-inf error (reducer) | / sigma_{r+1} | bt / sigma_{r+1} |",
             "| --- | --- | --- | --- | --- |"]
    scored = df[df["hinf_error"].notna() & (df["hinf_error"] < math.inf)]
    for (case, order), g in scored.groupby(["case", "order"], sort=False):
        best = g.sort_values(["hinf_error", "reducer"]).iloc[0]
        bt = g[g["reducer"] == "bt"]
        lines.append(f"| {case} | {order} | {_err(best['hinf_error'], best['sigma1'])} "
                     f"({best['reducer']}) | {_ratio(best['hinf_over_sigma'])} | "
                     f"{_ratio(bt['hinf_over_sigma'].iloc[0]) if len(bt) else '-'} |")
    return lines


def write_slicot(out: str | Path, cases: tuple[str, ...] = DENSE_CASES,
                 reducers: list[str] | None = None) -> list[Path]:
    """Write ``slicot.md`` and ``slicot.csv`` into the folder ``out``; the paths written.

    Parameters
    ----------
    out : str or Path
        The folder (made if absent).
    cases, reducers : optional
        The cases (default :data:`DENSE_CASES`) and reducers (default: every registered one).
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    with single_threaded_blas():
        df = slicot_table(cases, reducers)
    printed = _printed(df)
    csv = out / "slicot.csv"
    printed.to_csv(csv, index=False, lineterminator="\n")
    cols = ["case", "reducer", "r", "band", "H-inf", "/ sigma_{r+1}", "H2", "SER_f full dB",
            "SER_f dominant dB", "note"]
    lines = ["# The SLICOT model-reduction collection", "",
             "Chahlaoui and Van Dooren 2002 (SLICOT Working Note 2002-2); cases, conventions and "
             "agreement with the files and with pyMOR in docs/slicot.md. Written by "
             "`python -m morbench.slicot_results results` (`make results-peers`).", "",
             "## Headline", ""] + _headline(df) + [
             "", "## Every reducer, every order", "",
             "H-inf exact (SLICOT AB13DD); SER_f over all channels (Frobenius, eq. 3.2) in the "
             "case's full and dominant band; `band` is the band a band-aware reducer was given "
             "(`-`: band-blind, one model). `<1e-10 s1`: below the rounding floor.", "",
             "| " + " | ".join(cols) + " |", "|" + " --- |" * len(cols)]
    lines += ["| " + " | ".join(str(v) for v in r) + " |" for r in printed.itertuples(index=False)]
    present = [n for n in ("mna1", "mna5") if n in all_matrix_cases()]
    if present:
        lines += ["", "## Descriptor plants", "", DESCRIPTOR_NOTE]
    md = out / "slicot.md"
    md.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return [md, csv]


if __name__ == "__main__":  # pragma: no cover - make results-peers
    for p in write_slicot(sys.argv[1] if len(sys.argv) > 1 else "results"):
        print(p)
