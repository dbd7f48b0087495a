"""The ``identify`` and ``identifiers`` subcommands; :func:`register` adds them to the CLI."""

from __future__ import annotations

import argparse
from typing import Any

from morbench.core.errors import MorbenchError

__all__ = ["register"]


def _levels(text: str | None) -> list[float] | None:
    if text is None:
        return None
    out = []
    for part in text.split(","):
        try:
            out.append(float(part))
        except ValueError:
            raise MorbenchError(f"--nsr takes numbers separated by commas, got '{text}'") from None
    return out


def _identifier_options(pairs: list[str] | None) -> dict[str, dict[str, Any]]:
    from morbench.cli.options import parse_options

    out: dict[str, dict[str, Any]] = {}
    for key, v in parse_options(pairs).items():
        ident, dot, opt = key.partition(".")
        if not dot or not ident or not opt:
            raise MorbenchError(f"option '{key}' must be IDENTIFIER.KEY=VALUE, e.g. awls.fb=0.4")
        out.setdefault(ident, {})[opt] = v
    return out


def _cmd_identify(args: argparse.Namespace) -> int:
    import pandas as pd

    from morbench.core.output import emit as _emit
    from morbench.core.paths import check_output_path
    from morbench.identification.cases import names
    from morbench.identification.runner import run_case
    from morbench.identification.tables import efficiency_table, split_timings, to_markdown

    if args.runs is not None and args.runs < 2:
        raise MorbenchError(f"--runs must be at least 2 (a variance needs two runs), got "
                            f"{args.runs}")
    case_names = args.case.split(",") if args.case else names()
    idents = args.identifier.split(",") if args.identifier else None
    opts = _identifier_options(args.option)
    for path, option in ((args.out, "--out"), (args.timings, "--timings")):
        if path:
            check_output_path(path, overwrite=args.force, option=option)
    frames = [
        run_case(c, idents, levels=_levels(args.nsr), runs=args.runs, settings=args.settings,
                 options=opts, order=args.order, num_degree=args.num_degree,
                 workers=args.workers, dask=args.dask, quiet=args.quiet or args.json,
                 max_runs=args.max_runs)
        for c in case_names
    ]
    df, timings = split_timings(pd.concat(frames, ignore_index=True))
    if args.out:
        df.to_csv(args.out, index=False, float_format="%.6g")
    if args.timings:
        timings.to_csv(args.timings, index=False, float_format="%.3g")
    rows = df.to_dict(orient="records")
    _emit(rows, args.json, to_markdown(efficiency_table(df)))
    return 0


def _cmd_identifiers(args: argparse.Namespace) -> int:
    from morbench.core.output import emit as _emit
    from morbench.identification.registry import available_identifiers, get_identifier

    rows = []
    for name in sorted(available_identifiers()):
        try:
            ident = get_identifier(name)
            rows.append(dict(name=name, description=getattr(ident, "description", ""),
                             mimo=bool(getattr(ident, "mimo", False)),
                             options=list(getattr(ident, "option_names", ()) or ()),
                             available=True, reason=""))
        except MorbenchError as e:
            rows.append(dict(name=name, description="", mimo=False, options=[],
                             available=False, reason=str(e)))
    _emit(rows, args.json, "\n".join(
        f"{r['name']:8s} {r['description'] or r['reason']}"
        + (f"  (options: {', '.join(r['options'])})" if r["options"] else "") for r in rows))
    return 0


def register(sub: Any) -> None:
    """Add ``identify`` and ``identifiers`` to the subcommands ``sub``."""
    from morbench.cli.options import executor_options, positive_int

    p = sub.add_parser("identify", help="Monte Carlo of identifiers on identification cases: "
                                        "bias, variance, MSE over the Cramer-Rao bound")
    p.add_argument("--case", default=None,
                   help="identification case(s), comma-separated (default: all; a .toml path "
                        "works too)")
    p.add_argument("--identifier", default=None,
                   help="identifier(s), comma-separated (default: every registered one)")
    p.add_argument("--nsr", default=None,
                   help="noise levels, comma-separated (NSR %% or sigma as the case measures "
                        "them; default: the case's)")
    p.add_argument("--runs", type=int, default=None, help="runs per level (default: the case's)")
    p.add_argument("--max-runs", type=positive_int("--max-runs"), default=None, metavar="N",
                   help="refuse a Monte Carlo of more fits (runs x levels x identifiers) than "
                        "this (default 20000)")
    p.add_argument("--settings", default="source", choices=("source", "default"),
                   help="source: the case's settings per identifier (e.g. the thesis' Fb); "
                        "default: each identifier's own defaults")
    p.add_argument("--option", "-o", action="append", metavar="IDENT.KEY=VALUE",
                   help="an identifier option, e.g. awls.fb=0.4 (repeatable)")
    p.add_argument("--order", type=int, default=None,
                   help="the model order asked for (must be the case's)")
    p.add_argument("--num-degree", type=int, default=None,
                   help="the numerator degree asked for (must be the case's)")
    p.add_argument("--out", default=None, metavar="FILE.csv", help="write the table as CSV")
    p.add_argument("--timings", default=None, metavar="FILE.csv",
                   help="write the mean time per fit (per identifier and level) as CSV; the "
                        "tables never hold times, so the same command gives the same tables")
    p.add_argument("--force", action="store_true",
                   help="let --out/--timings replace an existing file")
    p.add_argument("--json", action="store_true")
    executor_options(p, default_workers=1)
    p.set_defaults(func=_cmd_identify)

    q = sub.add_parser("identifiers", help="list the registered identifiers")
    q.add_argument("--json", action="store_true")
    q.set_defaults(func=_cmd_identifiers)
