"""Turn pytest-benchmark's JSON into a Markdown table of medians and ratios to a reference.

Usage: ``python -m morbench.benchreport results/benchmarks.json results/benchmarks.md``.
Ratios are taken within each benchmark group (one case) against ``bt-matchdc`` measured in the
same run, so machine speed cancels.
"""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

import pandas as pd

from .report import markdown_table

REFERENCE = "bt-matchdc"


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
    ref = df[df["benchmark"] == REFERENCE].set_index("group")["median_ms"]
    df[f"ratio to {REFERENCE}"] = [
        r.median_ms / ref[r.group] if r.group in ref.index else float("nan")
        for r in df.itertuples()
    ]
    return df.sort_values(["group", "benchmark"]).reset_index(drop=True)


def main(argv: list[str] | None = None) -> int:
    args = argv if argv is not None else sys.argv[1:]
    src, dst = Path(args[0]), Path(args[1])
    df = table(src)
    machine = json.loads(src.read_text())["machine_info"]
    head = (
        "# Benchmarks (pytest-benchmark, `make bench`)\n\n"
        f"Machine: {machine.get('cpu', {}).get('brand_raw', '?')}, "
        f"Python {machine.get('python_version', '?')}. Medians of repeated rounds; the ratio "
        f"is to `{REFERENCE}` on the same case in the same run.\n\n"
    )
    dst.write_text(
        head
        + markdown_table(df, {"median_ms": ".3f", "iqr_ms": ".3f", f"ratio to {REFERENCE}": ".2f"}),
        encoding="utf-8",
    )
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
