"""``morbench diagnose --iterate``: the options, the text output and the report of the loop."""

from __future__ import annotations

import argparse
from typing import Any

from morbench.core.errors import MorbenchError

from .iterate import iterate, steps_table

__all__ = ["MAX_STEPS", "add_arguments", "iterate_text", "run_iterate"]

#: ``--max-steps`` when not given: at most this many effects are added.
MAX_STEPS = 6


def add_arguments(d: argparse.ArgumentParser) -> None:
    """The ``--iterate`` options of the ``diagnose`` subparser."""
    d.add_argument("--iterate", action="store_true",
                   help="run the loop: add the best significant effect, refit everything, "
                        "rank again, until nothing is significant or the residual is at the "
                        "noise ceiling (JSON steps[]; --save writes the final model)")
    d.add_argument("--max-steps", type=int, default=None, metavar="K",
                   help=f"with --iterate: add at most K effects (default {MAX_STEPS})")
    d.add_argument("--validate", metavar="FILE.csv", default=None,
                   help="with --iterate: a validation record (same columns); every step is "
                        "scored on it and the loop stops when its SER there stops rising")


def _f(v: Any) -> str:
    return "n/a" if v is None else f"{v:.2f}"


def iterate_text(res: dict[str, Any]) -> str:
    def val(block: dict[str, Any]) -> str:
        v = block.get("validation")
        return "" if v is None else f"   validation SER {_f(v['ser_db'])} dB"

    lines = []
    if res.get("long_record"):
        lines.append(res["long_record"]["rule"])
    if res.get("validation"):
        lines.append(f"validation record: {res['validation']['source']} "
                     f"({res['validation']['n_samples']} samples); {res['validation']['rule']}")
    lines.append(f"start: {res['start']['model']}   SER {_f(res['start']['ser_db'])} dB   noise "
                 f"ceiling {_f(res['start']['noise_ceiling_db'])} dB{val(res['start'])}   "
                 f"intersample {res['intersample']}")
    for s in res["steps"]:
        bits = ", ".join(
            f"{k} = {v:.4g}" + (f" +/- {s['uncertainty'][k]:.2g}" if s["uncertainty"].get(k)
                                else "")
            for k, v in s["params"].items() if v is not None and k not in ("r0", "r1", "input"))
        lines.append(f"step {s['step']}: +{s['kind']} ({bits})   SER {_f(s['ser_db'])} dB   "
                     f"noise ceiling {_f(s['noise_ceiling_db'])} dB{val(s)}   BIC "
                     f"{s['delta_bic_eff']:.0f} below the linear refit on {s['n_eff']:.0f} "
                     "effective samples")
    lines.append(f"stopped: {res['stop_reason']}")
    for pr in res.get("pruned", []):
        lines.append(f"backward check, {pr['kind']}: {pr['reason']}")
    if res.get("final"):
        lines.append(f"final: {res['final']['model']}   SER {_f(res['final']['ser_db'])} dB"
                     f"{val(res['final'])}")
    if res.get("advice"):
        lines.append(f"advice: {res['advice']}")
    if res.get("saved"):
        lines.append(f"saved {res['saved']}")
    return "\n".join(lines)


def run_iterate(args: argparse.Namespace, data, intersample: str | None) -> int:
    """The ``--iterate`` branch of ``diagnose`` (arguments checked by the caller)."""
    from morbench.core.output import emit

    if args.add:
        raise MorbenchError("--iterate chooses the effects itself; drop --add (or drop "
                            "--iterate to add effects by hand)")
    max_steps = MAX_STEPS if args.max_steps is None else args.max_steps
    if max_steps < 1:
        raise MorbenchError(f"--max-steps must be at least 1, got {max_steps}")
    validate = None
    if args.validate is not None:
        from .data import has_time_column, load_csv, parse_dt

        # --dt is the estimation record's; a validation file with its own t column keeps it
        # (the intervals are compared in iterate)
        dt = None if has_time_column(args.validate) else parse_dt(args.dt)
        validate = load_csv(args.validate, dt=dt)
    res = iterate(data, args.model, bands=args.bands, windows=args.windows,
                  max_steps=max_steps, save=args.save, intersample=intersample,
                  validate=validate)
    text = iterate_text(res)
    if args.plot is not None or args.report is not None:
        from .iterate_plots import iterate_figures, write_iterate_page

        figs = iterate_figures(res, args.plot)
        res["figures"] = [str(p) for p in figs]
        if args.report is not None:
            text += f"\nreport {write_iterate_page(dict(res), args.report, figs)}"
    emit(dict(res), args.json, text + "\n" + "\n".join(
        f"  step {r['step']} {r['kind']:<20} SER {_f(r['ser_db'])} dB  gap to the noise "
        f"ceiling {_f(r['gap_db'])} dB" for r in steps_table(res)))
    return 0
