"""``morbench scatter A.csv B.csv ...``: which effect makes repeated experiments agree.

Several records of one system (Denery section 6.1.4's repeated maneuvers) are identified by the
combined algorithm with each candidate effect estimated (none, initial state, input bias, both);
the table ranks the effects by how much they reduce the parameter scatter across records, beside
the residual.  ``diagnose A.csv B.csv ... --model M`` (:mod:`morbench.diagnosis.multirecord`)
does the same for the diagnosis catalogue's effects, with the same scatter measure
(:func:`morbench.identification.scatter.relative_scatter`).
"""

from __future__ import annotations

import argparse
import json
from typing import Any

from morbench.core.errors import MorbenchError

__all__ = ["register", "run"]


def register(subparsers: Any) -> None:
    """Add the ``scatter`` subcommand."""
    p = subparsers.add_parser(
        "scatter", help="rank effects by how much they make several records of one system agree")
    p.add_argument("data", nargs="+", help="two or more CSV records (t,u,y or u,y with --dt)")
    p.add_argument("--order", type=int, required=True, help="model order n")
    p.add_argument("--structure", default=None,
                   help="Denery's p_i per output, comma-separated (default: n for one output)")
    p.add_argument("--switch", type=int, default=2,
                   help="equation-error passes before output error (default 2)")
    p.add_argument("--intersample", default="average",
                   help="input reading between samples: zoh, average, next, foh (default average)")
    p.add_argument("--dt", type=float, default=None, help="sample interval (data without t)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from morbench.diagnosis.data import load_csv
    from morbench.identification.scatter import effect_scatter

    if args.order < 1:
        raise MorbenchError(f"--order must be >= 1, got {args.order}")
    if args.switch < 0:
        raise MorbenchError(f"--switch must be >= 0 (equation-error passes), got {args.switch}")
    if len(args.data) < 2:
        raise MorbenchError("scatter needs two or more records of the same system")
    structure = None
    if args.structure is not None:
        try:
            structure = [int(v) for v in args.structure.split(",")]
        except ValueError:
            raise MorbenchError(
                f"--structure takes whole numbers separated by commas, got '{args.structure}'"
            ) from None
    recs = []
    for path in args.data:
        d = load_csv(path, dt=args.dt)
        recs.append((d.t - d.t[0], d.u, d.y))
    counts = {r[2].shape[1] for r in recs}
    if len(counts) > 1:
        raise MorbenchError("the records have different numbers of outputs; give one system")
    df = effect_scatter(recs, args.order, reading=args.intersample, switch=args.switch,
                        structure=structure)
    if args.json:
        print(json.dumps(df.to_dict(orient="records"), default=float))
    else:
        print(df.to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    return 0
