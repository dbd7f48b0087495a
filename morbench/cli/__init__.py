"""The ``morbench`` command line.

Every command takes ``--json``.  A problem with the request (unknown case, model or reducer,
malformed band or JSON, order out of range...) prints one line on stderr and exits with status 2;
the line names the command-line option at fault and, for a usage error, the command's own
``--help``.  A command never replaces an existing file it is asked to write unless given
``--force``.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import warnings
from collections.abc import Sequence
from typing import Any, NoReturn

from scipy.signal import BadCoefficients

from morbench.cli.boundary import failure_line, native_stdout_silenced
from morbench.cli.options import executor_options, parse_options, positive_int
from morbench.core.bands import parse_band
from morbench.core.errors import MorbenchError
from morbench.core.executors import map_ordered
from morbench.core.output import emit as _emit
from morbench.core.paths import check_output_path
from morbench.core.plugins import available, get_reducer, is_available
from morbench.core.progress import elapsed_progress
from morbench.core.systems import check_spec_keys, system_from_spec
from morbench.reduction import cases as cases_mod
from morbench.reduction.harness import grid_tasks, run_task, score_row
from morbench.reduction.modelspec import resolve_model

__all__ = ["main"]


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line on stderr and exit status 2.

    The line points to the help of the command at fault: an unknown option of ``morbench run``
    says ``see morbench run --help``, not ``morbench --help``.
    """

    def error(self, message: str) -> NoReturn:
        sys.stderr.write(f"{self.prog}: error: {message} (see {self.prog} --help)\n")
        raise SystemExit(2)

    def parse_args(self, args: Any = None, namespace: Any = None) -> argparse.Namespace:
        ns, extras = self.parse_known_args(args, namespace)
        if extras:  # argparse would report these with the top-level parser
            self._command_parser(ns).error(f"unrecognized arguments: {' '.join(extras)}")
        return ns

    def _command_parser(self, ns: argparse.Namespace) -> argparse.ArgumentParser:
        for action in self._actions:
            if isinstance(action, argparse._SubParsersAction):
                chosen = action.choices.get(getattr(ns, action.dest, None) or "")
                return chosen if chosen is not None else self
        return self


JSON_HELP = "print the result as JSON on stdout (non-finite numbers become null)"


def _json_option(p: argparse.ArgumentParser) -> None:
    p.add_argument("--json", action="store_true", help=JSON_HELP)


def _usable_reducer(name: str) -> Any:
    """Load a reducer by name and refuse it up front when its optional dependency is missing."""
    r = get_reducer(name)
    if not is_available(r):
        reason = getattr(r, "unavailable_reason", "") or "its optional dependency is missing"
        raise MorbenchError(f"reducer '{name}' is unavailable: {reason}")
    return r


def _option_names(reducer: Any) -> list[str]:
    """The ``-o`` options a reducer accepts (its ``option_names``; none when it has none)."""
    return [str(o) for o in (getattr(reducer, "option_names", ()) or ())]


def _load_model(case: cases_mod.Case, text: str) -> tuple[str, Any, str]:
    """``--model`` of ``score`` (see :mod:`morbench.reduction.modelspec`) -> (label, system, eq)."""
    src = resolve_model(text, default_case=case)
    if src.system is not None:
        return src.label, src.system, src.eq
    if isinstance(src.spec, dict) and src.spec.get("effects"):
        eff = src.spec["effects"]
        if not isinstance(eff, list):
            raise MorbenchError(
                f"--model {src.label}: 'effects' must be a list of {{\"kind\": ..., "
                "\"params\": ...} entries; score takes linear models, so leave it out"
            )
        kinds = ", ".join(str(e.get("kind", "?")) if isinstance(e, dict) else "?" for e in eff)
        raise MorbenchError(
            f"--model {src.label} has effects ({kinds}); score compares linear models with the "
            "plant: drop the effects, or compare the model with data (morbench compare)"
        )
    check_spec_keys(src.spec)
    return src.label, system_from_spec(src.spec), ""


def _cmd_cases(args: argparse.Namespace) -> int:
    out, lines = [], []
    for name in cases_mod.names():
        c = cases_mod.get(name)
        bands = {k: list(c.band(k).edges) for k in c.band_names}
        out.append(
            {
                "name": c.name,
                "title": c.title,
                "source": c.source,
                "order": c.order,
                "plant_order": c.plant_order,
                "response": c.response,
                "horizon": c.horizon,
                "default_band": c.default_band,
                "bands": bands,
                "plants": list(c.plants),
                "default_plant": c.default_plant,
                "awls": {
                    k: {"fs": s.fs, "n_samples": s.n_samples, "wb": s.wb, "w0": s.w0, "M": s.M}
                    for k, s in c.awls.items()
                },
                "published": [
                    {"name": m.name, "eq": m.eq, "method": m.method, "band": m.band}
                    for m in c.published.values()
                ],
            }
        )
        lines.append(
            f"{c.name}  order {c.plant_order} -> {c.order}  {c.response} [0, {c.horizon:g}] s"
            f"  {c.title}"
        )
        lines.append(
            "    bands: "
            + ", ".join(f"{k}=[{v[0]:.4g}, {v[1]:.4g}]" for k, v in bands.items())
            + f"  (default: {c.default_band})"
        )
        lines.append(
            "    published: " + ", ".join(f"{m.name} ({m.eq})" for m in c.published.values())
        )
    mout, mlines = _matrix_cases_listing()
    _emit(out + mout, args.json, "\n".join(lines + mlines))
    return 0


def _matrix_cases_listing() -> tuple[list[dict[str, Any]], list[str]]:
    """The matrix-file cases (SLICOT collection): JSON entries and a text section."""
    from morbench.reduction.matrixcase import all_matrix_cases, data_folder

    out: list[dict[str, Any]] = []
    lines = ["", f"SLICOT collection (matrix files in {data_folder()}):"]
    for c in all_matrix_cases().values():
        ok = c.available
        out.append({"name": c.name, "title": c.title, "source": c.source, "kind": "matrix",
                    "files": [str(p) for p in c.paths], "available": ok, "states": c.states,
                    "inputs": c.inputs, "outputs": c.outputs, "descriptor": c.descriptor,
                    "orders": list(c.orders), "default_band": c.default_band,
                    "bands": {k: list(v) for k, v in c.bands.items()},
                    "references": list(c.references)})
        ports = f"{c.outputs} x {c.inputs}" if c.inputs > 1 or c.outputs > 1 else "SISO"
        lines.append(f"{c.name}  {c.states} states, {ports}"
                     f"{', descriptor' if c.descriptor else ''}  orders "
                     f"{', '.join(map(str, c.orders))}  {c.title}"
                     + ("" if ok else "  [file absent]"))
        lines.append("    bands: " + ", ".join(f"{k}=[{v[0]:.4g}, {v[1]:.4g}]"
                                              for k, v in c.bands.items())
                     + f"  (default: {c.default_band})  references: "
                     + (", ".join(c.references) or "none"))
    return out, lines


def _row_text(r: dict[str, Any]) -> str:
    def f(v: Any, d: int = 2) -> str:
        return (
            "nan"
            if v is None or (isinstance(v, float) and math.isnan(v))
            else (f"{v:.{d}f}" if isinstance(v, float) else str(v))
        )

    return (
        f"{r['case']} {r['model']:<16} band {r['band_name']} [{r['w1']:.4g}, {r['w2']:.4g}]"
        f"  SER_f {f(r['ser_f_db'])} dB  SER_t {f(r['ser_t_db'])} dB"
        f"  Hinf {f(r['hinf_error'], 4)}  stable {r['stable']}"
        + (f"  ({r['note']})" if r.get("note", "").startswith("failed") else "")
    )


def _band_row_fields(row: dict[str, Any]) -> dict[str, Any]:
    row = dict(row)
    row["band"] = [row.pop("w1"), row.pop("w2")]
    return row


def _cmd_score(args: argparse.Namespace) -> int:
    case = cases_mod.get(args.case, plant=args.plant)
    band = parse_band(args.band, case)
    label, model, eq = _load_model(case, args.model)
    row = score_row(case, model, band, kind="scored", name=label, eq=eq)
    _emit(_band_row_fields(row), args.json, _row_text(row))
    return 0


def _cmd_run(args: argparse.Namespace) -> int:
    names = [args.case] if args.case else cases_mod.names()
    reducers = [args.reducer] if args.reducer else sorted(available())
    if args.reducer:  # unknown, or named but cannot run: fail before any work
        _usable_reducer(args.reducer)  # (a broken plugin in the whole grid is a failed row)
    options = parse_options(args.option)
    chosen, bands_by_case = [], {}
    for name in names:
        case = cases_mod.get(name, plant=args.plant)
        chosen.append(case)
        if args.band in (None, "all"):
            bands = [case.band(b) for b in case.band_names]
        else:
            bands = [parse_band(args.band, case)]
        bands_by_case[case.name] = bands
        if args.order is not None and not 1 <= args.order < case.plant_order:
            raise MorbenchError(
                f"--order must be between 1 and {case.plant_order - 1} for case {case.name}, "
                f"got {args.order}"
            )
    tasks = grid_tasks(chosen, reducers, bands_by_case, order=args.order, options=options)
    results = map_ordered(run_task, tasks, workers=args.workers, dask=args.dask,
                          quiet=args.quiet or args.json, desc="reducing")
    rows = [r for rows_, _ in results for r in rows_]
    if (
        args.case
        and args.reducer
        and rows
        and all(str(r["note"]).startswith("failed") for r in rows)
    ):
        raise MorbenchError(rows[0]["note"].removeprefix("failed: "))
    out = [_band_row_fields(r) for r in rows]
    _emit(out, args.json, "\n".join(_row_text(r) + f"  {r['time_s'] * 1e3:.1f} ms" for r in rows))
    return 0


def _cmd_reducers(args: argparse.Namespace) -> int:
    out = []
    for name in sorted(available()):
        try:
            r = get_reducer(name)
            row = {
                "name": name,
                "description": r.description,
                "needs": r.needs,
                "available": is_available(r),
                "options": _option_names(r),
            }
            if not row["available"]:
                row["reason"] = getattr(r, "unavailable_reason", "")
            out.append(row)
        except MorbenchError as e:
            out.append(
                {"name": name, "description": "", "needs": "", "available": False,
                 "options": [], "reason": str(e)}
            )
    _emit(
        out,
        args.json,
        "\n".join(
            f"{r['name']:<12} needs {r['needs'] or '?':<6} "
            f"{r['description'] or r.get('reason', '')}"
            + ("" if r["available"] else f"  [unavailable: {r.get('reason', '')}]")
            + f"\n{'':<12} -o options: {', '.join(r['options']) or 'none'}"
            for r in out
        ),
    )
    return 0


def _int_list(text: str, what: str) -> Sequence[int]:
    """N (0..N-1), A:B or a comma list; N and A:B stay ranges (a billion seeds cost nothing
    until the sweep's size check has refused them)."""
    from morbench.reduction.sweep import refuse_repeats

    if ":" in text:  # A:B -> range(A, B)
        a, b = text.split(":", 1)
        try:
            return range(int(a), int(b))
        except ValueError:
            raise MorbenchError(f"{what} must be N, A:B or a comma list, got '{text}'") from None
    try:
        vals = [int(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise MorbenchError(f"{what} must be N, A:B or a comma list, got '{text}'") from None
    refuse_repeats(vals, what)
    return range(vals[0]) if len(vals) == 1 and "," not in text else vals


def _cmd_sweep(args: argparse.Namespace) -> int:
    from morbench.reduction.sweep import check_study, reduction_sweep, summarize

    out_path = (check_output_path(args.out, overwrite=args.force) if args.out else None)
    if args.force and not args.out:
        raise MorbenchError("--force applies only with --out (it lets --out replace a file)")
    # each mode's options are refused in the other mode rather than silently ignored
    study_only = [o for o, v in (("--runs", args.runs), ("--seed", args.seed),
                                 ("--exact-weights", args.exact_weights or None))
                  if v is not None]
    sweep_only = [o for o, v in (("--case", args.case), ("--reducer", args.reducer),
                                 ("--band", args.band), ("--nsr", args.nsr),
                                 ("--seeds", args.seeds)) if v is not None]
    if args.study and sweep_only:
        raise MorbenchError(
            f"{', '.join(sweep_only)} {'does' if len(sweep_only) == 1 else 'do'} not apply to "
            "--study (it has its own setup: --runs, --seed); drop "
            f"{'it' if len(sweep_only) == 1 else 'them'}, or drop --study")
    if not args.study and study_only:
        raise MorbenchError(
            f"{', '.join(study_only)} {'applies' if len(study_only) == 1 else 'apply'} only to "
            "--study shen-ch2; a --case sweep takes --seeds and --nsr instead")
    if args.study:
        if args.study != "shen-ch2":
            raise MorbenchError(f"unknown study '{args.study}'; the studies are: shen-ch2")
        from morbench.studies.mft_montecarlo import run_study

        check_study(200 if args.runs is None else args.runs,
                    0 if args.seed is None else args.seed, args.max_runs)
        df = run_study(n_runs=200 if args.runs is None else args.runs,
                       seed=0 if args.seed is None else args.seed,
                       exact_weights=args.exact_weights,
                       workers=args.workers, dask=args.dask, quiet=args.quiet)
        summary = df
    else:
        if not (args.case and args.reducer):
            raise MorbenchError("give --study shen-ch2, or --case and --reducer for a sweep")
        reducers = [r.strip() for r in args.reducer.split(",") if r.strip()]
        nsr = "0" if args.nsr is None else args.nsr
        try:
            levels = [float(v) for v in nsr.split(",")]
        except ValueError:
            raise MorbenchError(f"--nsr must be comma-separated percentages, got '{nsr}'") \
                from None
        seeds = _int_list("10" if args.seeds is None else args.seeds, "--seeds")
        # the sweep checks its inputs (sweep.check_reduction_sweep) before anything runs
        df = reduction_sweep(args.case, reducers, levels, seeds, band=args.band,
                             workers=args.workers, dask=args.dask, quiet=args.quiet,
                             max_runs=args.max_runs)
        summary = summarize(df)
    if out_path is not None:
        from morbench.core.paths import atomic_output

        with atomic_output(out_path) as tmp:
            df.to_csv(tmp, index=False, float_format="%.6g")
    _emit(summary.to_dict(orient="records"), args.json,
          summary.to_string(index=False, float_format=lambda v: f"{v:.4g}")
          + (f"\nwrote {out_path}" if out_path else ""))
    return 0


def _cmd_results(args: argparse.Namespace) -> int:
    from pathlib import Path

    from morbench.report.results import write_results

    out = Path(args.out)
    # writing into an existing folder is this command's job; a file, or a missing parent, is not
    if out.exists() and not out.is_dir():
        raise MorbenchError(f"--out {out} is a file; give a folder for the results")
    if not out.exists() and not out.parent.exists():
        raise MorbenchError(
            f"--out {out}: the folder {out.parent} does not exist; create it first")
    files = write_results(
        out, figures=not args.no_figures, readme=None if args.no_readme else "README.md",
        workers=args.workers, dask=args.dask, quiet=args.quiet or args.json,
    )
    if any(Path(f).name == "all.csv" for f in files):  # last: it links every table and note
        from morbench.report.html import write_site

        files += write_site(out)
    _emit([str(f) for f in files], args.json, f"wrote {len(files)} files under {args.out}/")
    return 0


def _add_score(sub: Any) -> None:
    """The ``score`` command: score a model against a case's plant."""
    s = sub.add_parser("score", help="score a model against a case's plant")
    s.add_argument("--case", required=True, help="case name (see morbench cases)")
    s.add_argument(
        "--model",
        required=True,
        help='published:NAME[:printed] (of --case), CASE:published:NAME[:printed], a JSON file, '
        'or inline JSON {"num":...,"den":...}',
    )
    s.add_argument("--band", default=None, help="band name of the case or W1:W2 in rad/s")
    s.add_argument("--plant", default=None, help="plant variant of the case (e.g. printed)")
    _json_option(s)
    s.set_defaults(func=_cmd_score)


def _add_run(sub: Any) -> None:
    """The ``run`` command: reduce a case's plant with a reducer and score it."""
    r = sub.add_parser("run", help="reduce a case's plant with a reducer and score it")
    r.add_argument("--case", default=None, help="case name (default: every case)")
    r.add_argument("--reducer", default=None, help="reducer name (default: every reducer)")
    r.add_argument("--order", type=int, default=None, help="reduced order (default: the case's)")
    r.add_argument("--band", default=None,
                   help="band name or W1:W2 in rad/s (default: every band of the case)")
    r.add_argument("--plant", default=None, help="plant variant of the case (e.g. printed)")
    r.add_argument(
        "--option",
        "-o",
        action="append",
        metavar="KEY=VALUE",
        help="reducer option (value parsed as JSON when it can be); repeatable; "
        "morbench reducers lists each reducer's options",
    )
    _json_option(r)
    executor_options(r, default_workers=1)
    r.set_defaults(func=_cmd_run)


def _add_sweep(sub: Any) -> None:
    """The ``sweep`` command: a Monte Carlo sweep or a built-in study."""
    w = sub.add_parser("sweep", help="Monte Carlo sweep: noise level x seed x reducer")
    w.add_argument("--study", default=None, help="a built-in study: shen-ch2 (Tables 2.3-2.5)")
    w.add_argument("--runs", type=int, default=None, help="runs per noise level (study; 200)")
    w.add_argument("--seed", type=int, default=None, help="master seed (study; 0)")
    w.add_argument("--exact-weights", action="store_true", help="Lemma 4 weights (study)")
    w.add_argument("--case", default=None, help="case to reduce (sweep; see morbench cases)")
    w.add_argument("--reducer", default=None, help="comma-separated reducer names")
    w.add_argument("--band", default=None, help="band name or W1:W2 (default: the case's)")
    w.add_argument("--nsr", default=None,
                   help="output-noise levels, %% of RMS, e.g. 0,5,10 (default 0)")
    w.add_argument("--seeds", default=None,
                   help="N (seeds 0..N-1), A:B, or a list 1,2,3 (default 10)")
    w.add_argument("--out", default=None, metavar="FILE.csv", help="write every run's row")
    w.add_argument("--force", action="store_true", help="let --out replace an existing file")
    w.add_argument("--max-runs", type=positive_int("--max-runs"), default=None, metavar="N",
                   help="refuse a sweep of more runs than this (default 20000)")
    _json_option(w)
    executor_options(w, default_workers=None)
    w.set_defaults(func=_cmd_sweep)


def _add_results(sub: Any) -> None:
    """The ``results`` command: regenerate the tables and figures."""
    g = sub.add_parser("results", help="regenerate every table and figure under results/")
    g.add_argument("--out", default="results", metavar="DIR",
                   help="folder to (re)write the tables and figures in (default: results)")
    g.add_argument("--no-figures", action="store_true", help="write the tables only")
    g.add_argument("--no-readme", action="store_true", help="do not update the README table")
    _json_option(g)
    executor_options(g, default_workers=None)
    g.set_defaults(func=_cmd_results)


def build_parser() -> argparse.ArgumentParser:
    """The ``morbench`` argument parser: one sub-command per task."""
    p = _Parser(prog="morbench", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    c = sub.add_parser("cases", help="list the cases, their bands and published models")
    _json_option(c)
    c.set_defaults(func=_cmd_cases)

    _add_score(sub)
    _add_run(sub)
    d = sub.add_parser("reducers", help="list the registered reducers")
    _json_option(d)
    d.set_defaults(func=_cmd_reducers)

    from morbench.cli.fit import register as register_fit

    register_fit(sub)
    from morbench.cli.identify import register as register_identify

    register_identify(sub)

    _add_sweep(sub)
    from morbench.cli.plot import register as register_plot

    register_plot(sub)
    from morbench.diagnosis.cli import register

    register(sub)
    from morbench.cli import scatter as scatter_cli

    scatter_cli.register(sub)
    for command in sub.choices.values():  # every command takes --json: one help for all
        for action in command._actions:
            if action.dest == "json" and action.help is None:
                action.help = JSON_HELP

    _add_results(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    """Run the CLI; returns the exit status (0 ok, 2 bad request)."""
    parser = build_parser()
    raw, argv, i = list(sys.argv[1:] if argv is None else argv), [], 0
    while i < len(raw):  # "--band -1:10" would read as an option: join it into --band=-1:10
        if raw[i] in ("--band", "--bands") and i + 1 < len(raw) and raw[i + 1].startswith("-"):
            argv.append(f"{raw[i]}={raw[i + 1]}")
            i += 2
        else:
            argv.append(raw[i])
            i += 1
    try:
        args = parser.parse_args(argv)
        with warnings.catch_warnings():
            # numerical warnings (an unstable model's response overflowing...) are not for
            # the user: the scores already say -inf or nan
            warnings.simplefilter("ignore", RuntimeWarning)
            warnings.simplefilter("ignore", BadCoefficients)  # scipy's tf normalization
            # LAPACK's "illegal value" lines are not output; one long computation shows its
            # elapsed time on a terminal past a second (the grids have their own bars)
            long = args.command in ("compare", "diagnose", "fit")
            with native_stdout_silenced(), elapsed_progress(args.command, enabled=None if long
                                                            else False):
                return int(args.func(args))
    except MorbenchError as e:
        sys.stderr.write(f"morbench: error: {e}\n")
        return 2
    except SystemExit as e:
        return int(e.code or 0)
    except BrokenPipeError:  # output piped into `head` and closed: not an error of ours
        sys.stderr.close()
        return 0
    except (Exception, KeyboardInterrupt) as e:  # the boundary: one line, never a traceback
        if os.environ.get("MORBENCH_DEBUG"):
            raise
        sys.stderr.write(failure_line(e) + "\n")
        return 2


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
