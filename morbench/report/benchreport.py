"""Turn pytest-benchmark's JSON into a Markdown table of medians and ratios to a reference.

Usage: ``python -m morbench.report.benchreport results/benchmarks.json results/benchmarks.md``.
Ratios are taken within each benchmark group (one case) against ``bt-matchdc`` measured in the
same run, so machine speed cancels.
"""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

import pandas as pd

from morbench.report.markdown import markdown_table

REFERENCE = "bt-matchdc"
#: the reference of a group: bt-matchdc where measured, else pyMOR's IRKA (the scale groups,
#: the peer a user with a large sparse plant would pick), else bt
FALLBACKS = (REFERENCE, "pymor-irka", "bt")


def table(bench_json: str | Path) -> pd.DataFrame:
    data = json.loads(Path(bench_json).read_text(encoding="utf-8"))
    rows = []
    for b in data["benchmarks"]:
        params = b.get("params") or {}
        name = params.get("reducer_name") or re.sub(r"^test_", "", b["name"].split("[")[0])
        label = name if "n" not in params else f"{name} N={params['n']}"
        rows.append(
            {
                "group": b.get("group") or "",
                "benchmark": label,
                "median_ms": b["stats"]["median"] * 1e3,
                "iqr_ms": b["stats"]["iqr"] * 1e3,
                "rounds": b["stats"]["rounds"],
            }
        )
    df = pd.DataFrame(rows)
    refs: dict[str, tuple[str, float]] = {}
    for group, sub in df.groupby("group"):
        for name in FALLBACKS:  # the reference measured in the same group
            hit = sub[sub["benchmark"].isin([name, f"scale_{name.replace('-', '_')}"])]
            if len(hit):
                refs[group] = (name, float(hit["median_ms"].iloc[0]))
                break
    df["reference"] = [refs.get(g, ("—", 0.0))[0] for g in df["group"]]
    df["ratio"] = [m / refs[g][1] if g in refs else float("nan")
                   for g, m in zip(df["group"], df["median_ms"], strict=True)]
    return df.sort_values(["group", "benchmark"]).reset_index(drop=True)


def main(argv: list[str] | None = None) -> int:
    args = argv if argv is not None else sys.argv[1:]
    src, dst = Path(args[0]), Path(args[1])
    df = table(src)
    machine = json.loads(src.read_text())["machine_info"]
    head = (
        "# Benchmarks (pytest-benchmark, `make bench`)\n\n"
        f"Machine: {machine.get('cpu', {}).get('brand_raw', '?')}, "
        f"Python {machine.get('python_version', '?')}. Medians of repeated rounds; `ratio` is "
        f"the median over that of `reference` in the same group (same case) and the same run: "
        f"`{REFERENCE}`, or pyMOR's IRKA (`scale_pymor_irka`) in the heat-rod scale groups.\n\n"
    )
    dst.write_text(
        head
        + markdown_table(df, {"median_ms": ".3f", "iqr_ms": ".3f", "ratio": ".4g"}),
        encoding="utf-8",
    )
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
