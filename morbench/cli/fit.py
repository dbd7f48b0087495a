"""The ``fit`` subcommand: identify a transfer function from a CSV file with any identifier.

:func:`register` adds it to morbench's CLI; :func:`fit_report` does the computing (so the CLI
only parses and prints).
"""

from __future__ import annotations

import argparse
import math
import sys
from typing import Any

import numpy as np

from morbench.core.errors import MorbenchError
from morbench.core.paths import atomic_write_text, check_model_path, check_output_path
from morbench.identification.registry import available_identifiers

__all__ = ["fit_report", "free_x0_ser", "register", "run"]

_MFT = ("ls", "wls", "awls")


def _check(args: argparse.Namespace) -> None:
    """Range checks of ``fit``'s options, so that the message names the option as typed."""
    if args.order < 1:
        raise MorbenchError(f"--order must be >= 1 (the denominator degree), got {args.order}")
    for opt, v, unit in (("--fb", args.fb, "Hz"), ("--wb", args.wb, "rad/s")):
        if v is not None and not (math.isfinite(v) and v > 0):
            raise MorbenchError(f"{opt} must be a positive bandwidth in {unit}, got {v:g}")
    if args.M is not None and args.M < 0:
        raise MorbenchError(f"--M must be >= 0 (a modulating index), got {args.M}")
    if args.num_degree is not None and not 0 <= args.num_degree <= args.order:
        raise MorbenchError(
            f"--num-degree must be between 0 and --order ({args.order}), got {args.num_degree}"
        )
    if args.dt is not None and not (math.isfinite(args.dt) and args.dt > 0):
        raise MorbenchError(f"--dt must be a positive number of seconds, got {args.dt:g}")
    known = available_identifiers()
    if args.method not in known:
        raise MorbenchError(f"--method: unknown identifier '{args.method}'; the identifiers "
                            f"are {', '.join(sorted(known))}")
    mft_only = [o for o, v in (("--fb", args.fb), ("--wb", args.wb), ("--M", args.M),
                               ("--stable", args.stable or None)) if v is not None]
    if mft_only and args.method not in _MFT:
        raise MorbenchError(f"{', '.join(mft_only)} set(s) the modulating bandwidth of ls, wls "
                            f"and awls; identifier '{args.method}' takes -o KEY=VALUE options")


def fit_report(path: str, order: int, method: str = "awls", *, dt: float | None = None,
               num_degree: int | None = None, intersample: str | None = None,
               loaded: Any = None, **options: Any) -> dict[str, Any]:
    """Fit ``method`` to the CSV ``path`` and return what ``morbench fit`` prints
    (``loaded``: the file's :class:`~morbench.diagnosis.data.Data` when already read).

    The model is estimated under the hold ``intersample`` (default the file's
    ``# intersample:`` line, else ``auto``, decided by the one rule of :mod:`morbench.core.hold`
    through :func:`morbench.identification.registry.identify_under_hold`), and every SER it reports
    is
    under the hold the estimate used (``intersample.chosen``); the SER of the same model under
    the other hold is reported beside it (``intersample.ser_db``)."""
    from morbench.core.hold import check_hold
    from morbench.core.score import ser_db
    from morbench.core.signals import simulate
    from morbench.core.systems import coefficients
    from morbench.diagnosis.data import load_csv
    from morbench.identification.fit import fit

    data = load_csv(path, dt=dt) if loaded is None else loaded
    if "intersample" in options:  # -o intersample=... is the same request as --intersample
        if intersample:
            raise MorbenchError("the hold is given twice (--intersample and -o intersample); "
                                "give --intersample only")
        intersample = options.pop("intersample")
    req = check_hold(intersample if intersample else data.intersample, what="--intersample")
    record = data.to_record()
    u, y = data.siso("fit")
    model = fit(record, order, method, num_degree=num_degree, intersample=req, **options)
    res = model.info
    hold = str(res.info.get("intersample", req))
    num, den = coefficients(model)
    sims = {h: simulate(model, data.t - data.t[0], u, method=h) for h in ("zoh", "foh")}
    y_hat = sims[hold]
    stable = bool(np.all(np.real(np.roots(den)) < 0))
    spec = {"num": [float(v) for v in num], "den": [float(v) for v in den]}
    free = free_x0_ser(data, spec, hold) if stable else None
    choice = dict(res.info.get("intersample_choice") or {})
    choice.pop("rule", None)
    out = {
        "data": str(path), "method": method, "order": order, "stable": stable,
        **spec, "model": spec,
        "params": dict(zip(res.param_names, (float(v) for v in res.params), strict=True)),
        "std": (dict(zip(res.param_names, (float(v) for v in res.std()), strict=True))
                if res.covariance is not None and np.all(np.isfinite(res.std())) else None),
        "iterations": res.iterations, "converged": res.converged,
        "ser_db": ser_db(y, y - y_hat),
        "ser_from_rest_db": ser_db(y, y - y_hat),
        "ser_free_x0_db": None if free is None else free[0],
        "ser_free_x0_intersample": None if free is None else free[1],
        "note": (f"estimated under {hold.upper()}; ser_db = ser_from_rest_db: the model "
                 f"simulated from rest with the measured input ({hold.upper()}); "
                 "ser_free_x0_db: with the initial state fitted by least squares, as compare "
                 "computes it (the same number compare prints with --intersample "
                 f"{hold}" + (")" if stable else
                               "; not computed: compare refuses an unstable model)")),
        "intersample": {**choice, "requested": req, "chosen": hold, "estimated_under": hold,
                        "ser_db": {h: ser_db(y, y - v) for h, v in sims.items()}},
    }
    if res.warnings:
        out["warnings"] = list(res.warnings)
    for k in ("M", "w0", "wb", "bandwidth_rule", "cost"):
        if k in res.info:
            out[k] = res.info[k]
    if not out["ser_db"] > 0:  # a "stable" model at -28.6 dB said nothing
        out["warning"] = (f"the model's SER is {out['ser_db']:.1f} dB, worse than predicting "
                          "zero: try --method awls, --stable, another --order or bandwidth")
    return out


def free_x0_ser(data: Any, spec: dict[str, Any], intersample: str) -> tuple[float, str]:
    """(SER in dB, hold) of ``spec`` on ``data`` with a free initial state, as ``compare``.

    The same computation as :func:`morbench.diagnosis.compare.compare`'s ``ser_db``: the hold
    chosen by :func:`~morbench.diagnosis.compare.choose_hold` (``intersample`` given, or
    ``auto``), the initial state by least squares on the free response.
    """
    from morbench.diagnosis.compare import choose_hold, safe_ser_db
    from morbench.diagnosis.model import load_model

    declared = None if data.intersample == "auto" else data.intersample
    hold, sims, _ = choose_hold(load_model(spec), data.u, data.y, data.dt, intersample,
                                declared=declared)
    return safe_ser_db(data.y, data.y - sims[hold][0]), hold


def _text(out: dict[str, Any]) -> str:
    num = " ".join(f"{v:.6g}" for v in out["num"])
    den = " ".join(f"{v:.6g}" for v in out["den"])
    band = (f"  M {out['M']} (wB {out['wb']:.3g} rad/s"
            + (f", {out['bandwidth_rule']})" if "bandwidth_rule" in out else ")")
            if "M" in out and "wb" in out else "")
    return (f"num [{num}]  den [{den}]  under {out['intersample']['chosen'].upper()}  "
            f"{out['iterations']} iterations{band}  "
            f"SER {out['ser_from_rest_db']:.2f} dB from rest, "
            + ("n/a" if out["ser_free_x0_db"] is None else f"{out['ser_free_x0_db']:.2f} dB")
            + " with a free initial state (as compare)"
            + ("" if out["converged"] else "  (did NOT converge)")
            + ("" if out["stable"] else "  (UNSTABLE: try --stable)"))


def run(args: argparse.Namespace) -> int:
    from morbench.cli.options import parse_options
    from morbench.core.output import emit as _emit

    _check(args)
    from morbench.diagnosis.data import load_csv

    if args.save is not None:  # refused before any work, written atomically after it
        check_output_path(args.save, inputs=(args.data,), overwrite=args.force, option="--save")
        check_model_path(args.save, "--save")
    data = load_csv(args.data, dt=args.dt)
    if data.noutputs == 1 and getattr(args, "nu", None) is not None:
        raise MorbenchError("--nu weighs the outputs of a multi-output fit; this data has one "
                            "output: drop --nu")
    if data.ninputs > 1 or data.noutputs > 1:  # several channels: Shen's Algorithms 6-7
        if args.save is not None:
            raise MorbenchError("--save writes a SISO model; this data has several inputs or "
                                "outputs: use --json and keep its num/den")
        from morbench.core.hold import check_hold
        from morbench.identification.mimo_fit import run_fit_cli

        if check_hold(args.intersample or data.intersample, what="--intersample") == "zoh":
            raise MorbenchError("several channels are fitted by awls (Algorithms 6-7), which "
                                "cannot estimate under intersample 'zoh' (it reads the input as "
                                "smooth); give --intersample foh, or fit each output with oe")
        return run_fit_cli(args, data)
    opts = parse_options(args.option)
    if "intersample" in opts:  # the hold is one setting: --intersample or -o, the same thing
        hold = opts.pop("intersample")
        if args.intersample is not None and hold != args.intersample:
            raise MorbenchError(f"the hold is given twice and disagrees (-o intersample={hold}, "
                                f"--intersample {args.intersample}); give the hold once "
                                "(--intersample zoh|foh|auto)")
        if not isinstance(hold, str):
            raise MorbenchError(f"-o intersample must be zoh, foh or auto, got {hold!r}")
        args.intersample = hold
    for k, v in (("fb", args.fb), ("wb", args.wb), ("M", args.M)):
        if v is not None:
            opts[k] = v
    if args.stable:
        opts["stable"] = True
    intersample = args.intersample
    if "intersample" in opts:  # -o intersample=... is the same request as --intersample
        if intersample:
            raise MorbenchError("the hold is given twice (--intersample and -o intersample); "
                                "give --intersample only")
        intersample = opts.pop("intersample")
    out = fit_report(args.data, args.order, args.method, dt=args.dt,
                     num_degree=args.num_degree, intersample=intersample, loaded=data, **opts)
    _emit(out, args.json, _text(out))
    if "warning" in out:  # a warning, not an error: the fit and its output stand
        sys.stderr.write(f"morbench: warning: {out['warning']}\n")
    if args.save is not None:  # after the output: checked before the work, written atomically
        import json

        from morbench.diagnosis.modelfile import saved_model

        atomic_write_text(args.save, json.dumps(saved_model(out), indent=2) + "\n",
                          option="--save")
        if not args.json:
            print(f"saved {args.save}")
    return 0


def register(sub: Any) -> None:
    """Add ``fit`` to the subcommands ``sub``."""
    f = sub.add_parser("fit", help="identify a transfer function from CSV data")
    f.add_argument("data", help="CSV with columns t,u,y (or u,y with --dt)")
    f.add_argument("--order", type=int, required=True, help="denominator degree n")
    f.add_argument("--method", default="awls",
                   help="identifier (morbench identifiers lists them; default awls)")
    bw = f.add_mutually_exclusive_group()
    bw.add_argument("--fb", type=float, default=None,
                    help="ls/wls/awls: modulating bandwidth in Hz (default: M by the "
                         "estimator's predicted parameter variance)")
    bw.add_argument("--wb", type=float, default=None, help="ls/wls/awls: bandwidth in rad/s")
    bw.add_argument("--M", type=int, default=None, help="ls/wls/awls: highest modulating index")
    f.add_argument("--num-degree", type=int, default=None, help="numerator degree (default n-1)")
    f.add_argument("--stable", action="store_true", help="Algorithm 3: mirror unstable poles")
    f.add_argument("--dt", type=float, default=None, help="sample interval (data without t)")
    f.add_argument("--option", "-o", action="append", metavar="KEY=VALUE",
                   help="identifier option (value parsed as JSON when it can be); repeatable")
    f.add_argument("--intersample", default=None, metavar="zoh|foh|auto",
                   help="the input between samples, under which the model is estimated and "
                        "its SER reported (default: the CSV's '# intersample:' line, else "
                        "auto: by the one hold rule)")
    from morbench.identification.mimo_fit import add_fit_arguments  # --nu (several outputs)

    add_fit_arguments(f)
    f.add_argument("--save", default=None, metavar="OUT.json",
                   help="write the fitted model as a JSON spec (--model of compare, diagnose, "
                        "score)")
    f.add_argument("--force", action="store_true", help="let --save replace an existing file")
    f.add_argument("--json", action="store_true")
    f.set_defaults(func=run)
