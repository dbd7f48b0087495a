"""``morbench plot``: the case figure of any models of a case and band.

Without ``--models`` it is the figure of ``morbench results`` (the oracle, the best three live
reducers, the published AWLS and B-R models); ``--models a,b,c`` draws exactly those (reducer
names, run live, and published names of the case, e.g. ``BR`` or ``published:AWLS``);
``--all`` draws every model one panel each.  :func:`register` adds the subcommand to
:mod:`morbench.cli`, :func:`run` executes it.
"""

from __future__ import annotations

import argparse
import math
from typing import Any

from morbench.core.bands import parse_band
from morbench.core.errors import MorbenchError
from morbench.core.paths import check_output_path
from morbench.core.plugins import available, get_reducer, is_available
from morbench.core.score import hankel_bound, ser_f
from morbench.reduction import cases as cases_mod
from morbench.reduction.harness import computed_rows
from morbench.report.figures import Shown, all_models_figure, case_figure

__all__ = ["register", "run"]


def _published(case: cases_mod.Case, name: str) -> Any:
    key = name.removeprefix("published:")
    if key in case.published:
        return case.published[key]
    return None


def _models(case: cases_mod.Case, band: Any, names: list[str] | None) -> tuple[list[Shown],
                                                                               list[str]]:
    """The :class:`Shown` entries asked for (all reducers and published models when ``names``
    is None) and the notes of reducers that failed."""
    reducers = sorted(n for n in available() if is_available(get_reducer(n)))
    if names is None:
        wanted_pub = [m.name for m in case.published.values()
                      if band.name == "full" or m.band in (None, band.name)]
        wanted_red = reducers
    else:
        wanted_pub, wanted_red = [], []
        for n in names:
            if _published(case, n) is not None:
                wanted_pub.append(_published(case, n).name)
            elif n in available():
                r = get_reducer(n)
                if not is_available(r):
                    raise MorbenchError(f"--models: reducer '{n}' is unavailable: "
                                        f"{getattr(r, 'unavailable_reason', '')}")
                wanted_red.append(n)
            else:
                raise MorbenchError(
                    f"--models: '{n}' is neither a reducer ({', '.join(reducers)}) nor a "
                    f"published model of {case.name} ({', '.join(case.published)})")
    shown, failed = [], []
    for name in wanted_pub:
        m = case.published[name]
        shown.append(Shown(f"{m.name} ({m.eq})", m.name, m.system, kind="published",
                           ser_f_db=ser_f(case.plant, m.system, band)))
    for name in wanted_red:
        systems: dict = {}
        row = computed_rows(case, name, [band], models=systems)[0]
        system = systems.get((case.name, name, band.name))
        if system is None:
            failed.append(f"{name}: {row['note'].removeprefix('failed: ')}")
            continue
        shown.append(Shown(name, name, system, kind="oracle" if name == "oracle" else "live",
                           ser_f_db=float(row["ser_f_db"])))
    return shown, failed


def run(args: argparse.Namespace) -> int:
    """Draw the figure; print the file written and the models drawn."""
    from morbench.core.output import emit as _emit

    case = cases_mod.get(args.case, plant=args.plant)
    band = parse_band(args.band, case) if args.band else case.band(None)
    names = None
    if args.models is not None:
        names = [n.strip() for n in args.models.split(",") if n.strip()]
        if not names:
            raise MorbenchError("--models names no model; give e.g. aaa,hankel,BR")
        if len(set(names)) != len(names):
            raise MorbenchError("--models lists a model more than once; give each once")
    stem = f"{case.name}-{band.name}" + ("-all" if args.all else "")
    out = check_output_path(args.out or f"{stem}.png", overwrite=args.force)
    shown, failed = _models(case, band, names)
    if not shown:
        raise MorbenchError("no model to draw: " + "; ".join(failed))
    if args.all:  # both write atomically (morbench.core.paths.atomic_output)
        all_models_figure(case, band, shown, out)
    else:
        sigma = hankel_bound(case.plant, case.order)
        case_figure(case, band, shown, out, hankel_sigma=sigma, select=names is None)
    drawn = [m.label for m in shown] if (args.all or names is not None) else None
    if drawn is None:
        from morbench.report.figures import select_shown

        drawn = [m.label for m in select_shown(shown)]
    result = {"file": str(out), "case": case.name, "band": [band.w1, band.w2],
              "models": drawn, "failed": failed,
              "ser_f_db": {m.label: (m.ser_f_db if math.isfinite(m.ser_f_db) else None)
                           for m in shown if m.label in drawn}}
    _emit(result, args.json, f"wrote {out} ({', '.join(drawn)})"
          + ("".join(f"\n  failed {f}" for f in failed)))
    return 0


def register(sub: Any) -> None:
    """Add ``plot`` to the subparsers object of ``morbench.cli``."""
    p = sub.add_parser("plot", help="draw a case figure of chosen models (PNG)")
    p.add_argument("--case", required=True, help="case name (see morbench cases)")
    p.add_argument("--band", default=None,
                   help="band name of the case or W1:W2 in rad/s (default: the case's)")
    p.add_argument("--models", default=None, metavar="A,B,C",
                   help="reducers (run live) and published models of the case, e.g. "
                        "aaa,hankel,BR (default: oracle, best three live, AWLS and B-R)")
    p.add_argument("--all", action="store_true", help="every model, one panel each")
    p.add_argument("--plant", default=None, help="plant variant of the case (e.g. printed)")
    p.add_argument("--out", default=None, metavar="FILE.png",
                   help="file to write (default: CASE-BAND.png here)")
    p.add_argument("--force", action="store_true", help="let --out replace an existing file")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=run)
