"""The ``compare`` and ``diagnose`` subcommands; :func:`register` adds them to morbench's CLI."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from morbench.core.errors import MorbenchError
from morbench.core.paths import check_model_path, check_output_path

from .compare import check_intersample, compare
from .data import load_csv, parse_dt
from .diagnose import add_warning, diagnose
from .effects import CATALOGUE

__all__ = ["register"]

_HOLD_HELP = ("the input between samples: zoh (held, a digital command), foh (linear, a sampled "
              "smooth signal) or auto (the better of the two, reported); default: the CSV's "
              "'# intersample: ...' line, else auto")


def _emit(obj: Any, as_json: bool, text: str) -> None:
    from morbench.core.output import emit

    emit(obj, as_json, text)




def _check_writable(path: str, option: str) -> None:
    """Refuse, before any fitting, an output whose folder cannot take a new file (a read-only
    or virtual file system): a loop of minutes should not fail at its last line."""
    import os
    import tempfile

    folder = Path(path).parent
    try:
        fd, name = tempfile.mkstemp(prefix=".morbench-probe.", dir=folder)
        os.close(fd)
        os.unlink(name)
    except OSError as e:
        raise MorbenchError(f"{option} {path}: cannot write into {folder} ({e.strerror}); "
                            "choose another folder") from None


def _f(v: Any) -> str:
    return "n/a" if v is None else f"{v:.2f}"


def _ceiling_text(s: dict[str, Any]) -> str:
    if s.get("noise_ceiling_db") is None:
        return f"noise ceiling: {s.get('noise_ceiling_note') or 'not estimable'}"
    bound = ">= " if s.get("noise_ceiling_lower_bound") else ""
    text = f"noise ceiling {bound}{_f(s['noise_ceiling_db'])} dB"
    if s.get("bla_ceiling_db") is not None:
        text += (f" ({s.get('noise_ceiling_method')})   best-linear ceiling "
                 f"{_f(s['bla_ceiling_db'])} dB   distortion "
                 f"{_f(s.get('distortion_over_noise_db'))} dB over the noise")
    return text


def _hold_text(b: dict[str, Any] | None) -> str:
    if not b:
        return ""
    sers = ", ".join(f"{h} {_f(v)} dB" for h, v in b["ser_db"].items())
    return f"intersample {b['chosen']} ({b['requested']}; {sers})"


def _compare_text(s: dict[str, Any]) -> str:
    x0 = ", ".join(f"{v:.4g}" for v in s["x0"])
    lines = [f"SER {_f(s['ser_db'])} dB   fit {_f(s['fit_percent'])} %   {_ceiling_text(s)}   "
             f"x0 [{x0}]   {_hold_text(s.get('intersample'))}"]
    for b in s["bands"]:
        lv = ("" if b.get("bla_ceiling_db") is None else
              f"  best-linear {_f(b['bla_ceiling_db'])} dB  noise {_f(b['noise_ceiling_db'])} dB"
              f"{'  (distortion-limited)' if b['limited_by'] == 'nonlinear distortion' else ''}")
        lines.append(f"  band [{b['band'][0]:.4g}, {b['band'][1]:.4g}] rad/s  SER "
                     f"{_f(b['ser_db'])} dB{lv}{'  FAILING' if b['failing'] else ''}")
    if s.get("levels_verdict"):
        lines.append("  " + s["levels_verdict"])
    w, i = s["whiteness"], s["independence"]
    lines.append(f"  residual white: {w['white']} (Ljung-Box p = {w['p_value']:.3g});"
                 f" independent of input: {i['independent']}")
    return "\n".join(lines)


def _cmd_compare(args: argparse.Namespace) -> int:
    paths = list(args.data)
    if len(paths) > 1 and args.periods is None:
        raise MorbenchError("several records are realizations of one multisine: give --periods "
                            "P, the number of periods each record holds")
    if len(set(paths)) != len(paths):
        raise MorbenchError("a record is named twice; give each realization once")
    records = [load_csv(p, dt=parse_dt(args.dt)) for p in paths]
    data = records[0]
    bands = "octaves" if args.octaves else args.bands
    res = compare(data, args.model, bands=bands, windows=args.windows, plot=args.plot,
                  intersample=None if args.intersample is None
                  else check_intersample(args.intersample),
                  noise_method=args.noise_method, periods=args.periods, x0=args.x0)
    summary = res.summary
    if len(records) > 1:  # Pintelon-Schoukens robust BLA over the realizations
        from .distortion import apply_realizations

        # compare has checked --periods on the first record; realizations_levels checks the rest
        summary = apply_realizations(summary, [d.siso("compare") for d in records],
                                     int(str(args.periods).strip()))
    _emit(summary, args.json, _compare_text(summary))
    return 0


def _cmd_diagnose(args: argparse.Namespace) -> int:
    if getattr(args, "max_steps", None) is not None and not args.iterate:
        raise MorbenchError("--max-steps limits the steps of --iterate; add --iterate (or drop "
                            "--max-steps)")
    if len(args.data) > 1:  # several records of one system: morbench.diagnosis.multirecord
        from .multirecord import run_cli

        return run_cli(args)
    args.data = args.data[0] if args.data else None
    data = None if args.data is None else load_csv(args.data, dt=parse_dt(args.dt))
    intersample = None if args.intersample is None else check_intersample(args.intersample)
    if data is not None and args.model is None:
        raise MorbenchError("give --model with the data (JSON spec, file or CASE:published:NAME)")
    if data is None and args.dt is not None:
        raise MorbenchError("--dt needs a data file")
    if args.save is not None:
        check_output_path(args.save, inputs=(args.data, args.model), overwrite=args.force,
                          option="--save")
        check_model_path(args.save, "--save")
        _check_writable(args.save, "--save")
    if args.report is not None:  # the page's figures go beside it unless --plot says where
        from morbench.report.html import report_folder

        args.plot = args.plot or str(report_folder(report_folder(args.report) / "figures"))
    if args.plot is not None and Path(args.plot).exists() and not Path(args.plot).is_dir():
        raise MorbenchError(f"--plot {args.plot} is a file; give a folder for the figures")
    if getattr(args, "validate", None) is not None and not args.iterate:
        raise MorbenchError("--validate scores the steps of --iterate; add --iterate")
    if args.iterate:
        from .iterate_cli import run_iterate

        return run_iterate(args, data, intersample)
    res = diagnose(data, args.model, add=args.add, bands=args.bands, windows=args.windows,
                   save=args.save, plot=args.plot, intersample=intersample,
                   max_order=args.max_order)
    b = res.get("intersample")
    lines = ["baseline: " + _compare_text(res["baseline"]).splitlines()[0],
             f"linear refit: SER {_f(res['linear_refit']['same_order']['ser_db'])} dB"]
    for c in res["candidates"]:
        if c["applicable"]:
            lines.append(f"  {c['kind']:<16} BIC {c['bic']:.0f}  SER {_f(c['ser_db'])} dB  gain "
                         f"{_f(c['gain_db'])} dB  {'SIGNIFICANT' if c['significant'] else ''}")
    lines.append(res["verdict"])
    if "long_record" in res:  # ranked on a window, the winner refitted on the whole record
        lines.append(res["long_record"]["rule"])
    if b and "delay_refit" in b:
        lines.append(f"intersample: {b['chosen']} ({b['reason']}; {b['basis']})")
    if "after" in res:
        lines.append("after: " + _compare_text(res["after"]).splitlines()[0])
        if "saved" in res:
            lines.append(f"saved {res['saved']}")
    if args.report is not None:
        from morbench.report.html import write_diagnosis_page

        lines.append(f"report {write_diagnosis_page(dict(res), args.report)}")
    _emit(dict(res), args.json, "\n".join(lines))
    warn = add_warning(res)
    if warn is not None:  # a warning, not an error: the fit and its output stand
        sys.stderr.write(f"morbench: warning: {warn}\n")
    return 0


def register(sub: Any) -> None:
    """Add ``compare`` and ``diagnose`` to the subparsers object of ``morbench.cli``."""
    c = sub.add_parser("compare", help="compare a model with measured data: where it fails")
    c.add_argument("data", nargs="+",
                   help="CSV with columns t,u,y (or u,y with --dt); several files: realizations "
                        "of one multisine (with --periods), the noise and distortion levels from "
                        "their spread (robust BLA), the model compared on the first")
    c.add_argument("--model", required=True,
                   help='JSON spec {"num":..,"den":..,"effects":[..]}, a JSON file, '
                        "or CASE:published:NAME[:printed]")
    c.add_argument("--dt", default=None, help="sample interval in s (data without a t column)")
    g = c.add_mutually_exclusive_group()
    g.add_argument("--bands", default=None, help="W1:W2,W3:W4 in rad/s (default: octaves)")
    g.add_argument("--octaves", action="store_true", help="octave bands over the excited range")
    c.add_argument("--windows", type=int, default=4, metavar="N",
                   help="split the record into N equal time windows and report the SER of each "
                        "(default 4; at most N_samples/8)")
    c.add_argument("--plot", default=None, metavar="DIR", help="write the figures into DIR")
    c.add_argument("--intersample", default=None, metavar="zoh|foh|auto", help=_HOLD_HELP)
    c.add_argument("--periods", default=None, metavar="P",
                   help="the record holds P periods of a periodic input (checked): the noise is "
                        "their period-to-period variance")
    c.add_argument("--noise-method", default="auto", metavar="auto|periodic|nonlinear|linear",
                   help="how noise is told from nonlinear distortion (default auto: periods when "
                        "the input repeats, else a cross-validated polynomial NFIR residual)")
    c.add_argument("--x0", default="lstsq", metavar="lstsq|observer",
                   help="the initial-state estimate: least squares on the free response "
                        "(default) or Shen's Appendix C reversed-time Luenberger observer")
    c.add_argument("--json", action="store_true",
                   help="print the full result as JSON (bands, windows, whiteness, noise ceiling)")
    c.set_defaults(func=_cmd_compare)

    d = sub.add_parser("diagnose", help="find the physical effect a model misses; --add it")
    d.add_argument("data", nargs="*", default=[],
                   help="CSV data (default: the first shipped demo and its model); several "
                        "records of one system: each effect's parameter scatter across them too")
    d.add_argument("--model", default=None,
                   help='the model to diagnose: JSON spec {"num":..,"den":..,"effects":[..]}, '
                        "a JSON file, or CASE:published:NAME[:printed]")
    d.add_argument("--dt", default=None, help="sample interval in s (data without a t column)")
    d.add_argument("--bands", default=None, help="W1:W2,... in rad/s (default: octaves)")
    d.add_argument("--windows", type=int, default=4, metavar="N",
                   help="time windows for the per-window SER of each compare (default 4)")
    d.add_argument("--add", action="append", default=None, metavar="KIND[=k:v,...]",
                   help="refit with these effects added, values start the fit, e.g. lag=pole:4 "
                        "or offset,cubic_stiffness (repeatable; kinds: "
                        f"{', '.join(CATALOGUE)})")
    d.add_argument("--report", default=None, metavar="DIR",
                   help="write an HTML page of this diagnosis (DIR/index.html and its figures)")
    d.add_argument("--save", default=None, metavar="OUT.json",
                   help="write the model after --add (or the final model of --iterate)")
    d.add_argument("--force", action="store_true", help="let --save replace an existing file")
    d.add_argument("--max-order", type=int, default=None, metavar="N",
                   help="highest model order taken (default 12; the cost grows as its cube)")
    d.add_argument("--plot", default=None, metavar="DIR", help="write compare figures into DIR")
    d.add_argument("--intersample", default=None, metavar="zoh|foh|auto", help=_HOLD_HELP)
    d.add_argument("--json", action="store_true",
                   help="print the full result as JSON (candidates, refits, before/after table)")
    from .iterate_cli import add_arguments as add_iterate_arguments

    add_iterate_arguments(d)
    d.set_defaults(func=_cmd_diagnose)
