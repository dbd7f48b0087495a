"""The headlines of the identification and diagnosis benches, read back from results/.

The front page of the HTML report shows the three benches side by side, and the README shows
the first.  Each is computed from what the benches leave under ``results/``, so that the page
can be rebuilt from a results folder alone (``morbench results`` writes the site last):

* :func:`reduction_headline` -- the best live reducer per case and band, from the rows of the
  reduction grid (``all.csv``);
* :func:`identification_headline` -- MSE over the Cramér–Rao bound, per identification case
  and identifier, from the ``ident_CASE.csv`` tables of ``morbench identify``;
* :func:`diagnosis_headline` -- per diagnosis record: the effects the loop kept, the SER before
  and after, the true noise ceiling or the best published model on the same validation record,
  from ``diagnosis_iterate.md`` and ``realdata.md``.

Both return ``None`` when their files are absent (a results folder of one bench only).
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import pandas as pd

if TYPE_CHECKING:
    from morbench.reduction.cases import Case

__all__ = ["diagnosis_headline", "identification_headline", "markdown_tables",
           "reduction_headline"]

def reduction_headline(df: pd.DataFrame, all_cases: Sequence[Case]) -> pd.DataFrame:
    """Per case-band (the thesis bands, then `full`): the best live reducer by SER_f, its
    distance to the oracle, and the published AWLS (of that band) and B-R rows.

    Parameters
    ----------
    df : pandas.DataFrame
        Every row of the reduction grid (``all.csv``), with ``oracle_gap_db``.
    all_cases : sequence of Case
        The cases, in the order of the table.
    """
    out = []
    for case in all_cases:
        for band_name in case.band_names:
            band = case.band(band_name)
            sub = df[(df["case"] == case.name) & (df["band_name"] == band.name)]
            live = sub[(sub["kind"] == "computed") & sub["ser_f_db"].notna()
                       & (sub["model"] != "oracle")]
            orc = sub[sub["model"] == "oracle"]
            best = live.sort_values("ser_f_db", ascending=False).iloc[0] if len(live) else None
            pub = {r["model"]: r for _, r in sub[sub["kind"] == "published"].iterrows()}
            awls = next((pub[k] for k, m in case.published.items()
                         if k.startswith("AWLS") and m.band in (None, band_name)
                         and k in pub), None)
            br = pub.get("BR")

            def pick(row: Any, col: str) -> float:
                return row[col] if row is not None else math.nan

            out.append({
                "case": case.name,
                "band [rad/s]": f"{band.name} [{band.w1:.3g}, {band.w2:.3g}]",
                "r": case.order,
                "best live": best["model"] if best is not None else "—",
                "live SER_f": pick(best, "ser_f_db"),
                "short of oracle": pick(best, "oracle_gap_db"),
                "live SER_t": pick(best, "ser_t_db"),
                "live hinf/sigma": pick(best, "hinf_over_bound"),
                "published AWLS SER_f": pick(awls, "ser_f_db"),
                "published BR SER_f": pick(br, "ser_f_db"),
                "oracle SER_f": orc["ser_f_db"].iloc[0] if len(orc) else math.nan,
            })
    return pd.DataFrame(out)


#: the columns an identification-case table must have to enter the headline
_IDENT_COLS = {"case", "identifier", "settings", "level", "mse_over_crlb", "failed", "runs"}


def identification_headline(out: str | Path) -> pd.DataFrame | None:
    """One row per identification case, one column per identifier (with its settings when the
    case runs it under several): the median over the parameters of MSE/CRLB at the case's
    lowest noise level, ``"k/n failed"`` appended where runs failed.

    Parameters
    ----------
    out : str or Path
        The results folder (``ident_*.csv`` written by ``morbench identify``).
    """
    frames = []
    for path in sorted(Path(out).glob("ident_*.csv")):
        df = pd.read_csv(path)
        if _IDENT_COLS <= set(df.columns):
            frames.append(df)
    if not frames:
        return None
    rows: dict[str, dict[str, str]] = {}
    for case, sub in pd.concat(frames, ignore_index=True).groupby("case", sort=False):
        low = sub[sub["level"] == sub["level"].min()]
        cells: dict[str, str] = {"case": str(case), "noise level": f"{low['level'].iloc[0]:.3g}"}
        several = low.groupby("identifier")["settings"].nunique()
        for (ident, setting), grp in low.groupby(["identifier", "settings"], sort=False):
            name = f"{ident} ({setting})" if several[ident] > 1 else str(ident)
            ratio = grp["mse_over_crlb"].median()
            text = "—" if pd.isna(ratio) else f"{ratio:.2f}"
            failed, kept = int(grp["failed"].max()), int(grp["runs"].max())  # runs: fits kept
            cells[name] = text + (f" ({failed}/{failed + kept} failed)" if failed else "")
        rows[str(case)] = cells
    return pd.DataFrame(list(rows.values())).fillna("")


def markdown_tables(text: str) -> list[list[dict[str, str]]]:
    """Every pipe table of a Markdown text, each a list of {header: cell} rows."""
    tables, lines = [], text.splitlines()
    i = 0
    while i < len(lines) - 1:
        if lines[i].startswith("|") and re.fullmatch(r"\|(\s*:?-+:?\s*\|)+", lines[i + 1]):
            head = [c.strip() for c in lines[i].strip("|").split("|")]
            body, i = [], i + 2
            while i < len(lines) and lines[i].startswith("|"):
                cells = [c.strip() for c in lines[i].strip().strip("|").split("|")]
                body.append(dict(zip(head, cells, strict=False)))
                i += 1
            tables.append(body)
        else:
            i += 1
    return tables


def _sections(text: str) -> list[tuple[str, str]]:
    """(title, body) of every ``## `` section."""
    parts = re.split(r"^## (.+)$", text, flags=re.M)
    return [(parts[k].strip(), parts[k + 1]) for k in range(1, len(parts) - 1, 2)]


def _iterate_rows(text: str) -> list[dict[str, str]]:
    rows = []
    for title, body in _sections(text):
        ends = re.search(r"Ends at SER ([-\d.]+) dB: .*?true noise ceiling ([-\d.]+) dB", body)
        tables = markdown_tables(body)
        if not ends or not tables:
            continue
        kept: dict[str, bool] = {}
        for name, verdict in re.findall(r"^- backward check, ([\w ]+): (kept|dropped)", body,
                                        flags=re.M):
            kept[name] = verdict == "kept"
        truth = re.search(r"truth: (.+?)\.\s", body)
        rows.append({"record": title, "data": "synthetic (scipy)",
                     "truth": truth.group(1) if truth else "",
                     "effects found": ", ".join(k for k, v in kept.items() if v),
                     "SER before dB": tables[0][0].get("SER dB", ""),
                     "SER after dB": ends.group(1),
                     "reference dB": f"{ends.group(2)} (true noise ceiling)"})
    return rows


def _realdata_rows(text: str) -> list[dict[str, str]]:
    rows = []
    for title, body in _sections(text):
        tables = [t for t in markdown_tables(body) if t and "SER val dB" in t[0]]
        loop = [t for t in tables if "step" in t[0]]
        if not loop:
            continue
        steps = loop[0]
        published = [t for t in tables if "method" in t[0]]
        best = max(published[0], key=lambda r: float(r["SER val dB"])) if published else None
        rows.append({"record": title.split(" (")[0], "data": "measured (validation record)",
                     "truth": "",
                     "effects found": ", ".join(r["added"] for r in steps[1:]) or "none",
                     "SER before dB": steps[0]["SER val dB"],
                     "SER after dB": steps[-1]["SER val dB"],
                     "reference dB": (f"{best['SER val dB']} ({best['method']}, published)"
                                      if best else "")})
    return rows


def diagnosis_headline(out: str | Path) -> pd.DataFrame | None:
    """One row per diagnosis record of ``diagnosis_iterate.md`` (synthetic, the loop from the
    true linear part) and ``realdata.md`` (measured, scored on the validation record): the
    effects the loop kept, the SER before and after, and the reference (the true noise ceiling;
    the best published model on the same record).

    Parameters
    ----------
    out : str or Path
        The results folder.
    """
    out = Path(out)
    rows: list[dict[str, str]] = []
    for name, parse in (("diagnosis_iterate.md", _iterate_rows), ("realdata.md", _realdata_rows)):
        if (out / name).is_file():
            rows += parse((out / name).read_text(encoding="utf-8"))
    return pd.DataFrame(rows) if rows else None
