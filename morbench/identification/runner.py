"""The identification harness: Monte Carlo runs of identifier plugins on a case.

:func:`run_case` is the entry point (``morbench identify`` and ``morbench results`` call it).
Every noisy record goes through every identifier (as in Shen §2.4), so the identifiers are
compared on the same data.  Run ``r`` of level ``l`` draws from
``default_rng(SeedSequence(case.seed, spawn_key=(level_key(l), r)))`` — X0 first, then the
noise — so a table does not depend on how the runs are split among workers (``--workers``,
``--dask``: byte-identical; the timing column is split off by
:func:`~morbench.identification.tables.split_timings`).  A failing identifier becomes a failed
run with its reason; it never stops the grid.
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import pandas as pd
from scipy import signal

from morbench.core.errors import MorbenchError
from morbench.core.executors import map_ordered
from morbench.core.limits import check_max_runs, check_run_count
from morbench.core.threads import single_threaded_blas
from morbench.identification.registry import available_identifiers, check_options, get_identifier

from .cases import IdentCase
from .cases import get as get_case
from .experiment import Experiment, crlb

__all__ = ["RunSpec", "TABLE_COLUMNS", "failed_fit", "not_applicable", "run_case", "run_rng",
           "summarize"]

#: Runs per task: the unit of work given to a worker.
CHUNK = 25

#: Columns of the table :func:`run_case` returns (one row per identifier, level, parameter).
TABLE_COLUMNS = [
    "case", "identifier", "settings", "level", "param", "true", "mean", "mean_se", "bias",
    "var", "var_se", "mse", "crlb", "mse_over_crlb", "mse_over_crlb_se", "coverage95",
    "printed_table", "printed_mean", "printed_var", "ser_db_median", "runs", "failed",
    "converged", "iterations", "ms_per_fit", "failure",
]


@dataclass(frozen=True)
class RunSpec:
    """One task: runs ``[start, stop)`` of level ``level`` for every identifier."""

    case: IdentCase
    level: int
    start: int
    stop: int
    identifiers: tuple[str, ...]
    options: tuple[tuple[str, tuple[tuple[str, Any], ...]], ...]


def _options_for(case: IdentCase, name: str, settings: str,
                 extra: dict[str, dict[str, Any]] | None) -> dict[str, Any]:
    opts = case.settings_for(name) if settings == "source" else {}
    opts.update((extra or {}).get(name, {}))
    return opts


def _ser_db(ref: np.ndarray, model: Any, t: np.ndarray, u: np.ndarray) -> float:
    """SER (dB) of ``model`` simulated from rest with the case input (FOH) against the true
    model simulated the same way."""
    try:
        sys = model if hasattr(model, "ninputs") else None
        if sys is None:
            return float("nan")
        import control as ct

        ss = ct.ss(sys)
        _, yout, _ = signal.lsim((ss.A, ss.B, ss.C, ss.D), u, t, interp=True)
        yout = np.asarray(yout, float).reshape(ref.shape)
        if not np.all(np.isfinite(yout)):
            return float("-inf")
        err = float(np.sum((ref - yout) ** 2))
        return float(10 * math.log10(np.sum(ref**2) / err)) if err > 0 else float("inf")
    except Exception:  # noqa: BLE001 - a score that cannot be computed is a nan, not a crash
        return float("nan")


def level_key(level: float) -> int:
    """The seed key of a noise level: the same level draws the same records whatever else is
    run with it."""
    return int(round(level * 10000))


def run_rng(case: IdentCase, level: int, r: int) -> np.random.Generator:
    """The generator of run ``r`` of level index ``level`` (X0 first, then the noise)."""
    key = level_key(case.noise.labels[level])
    return np.random.default_rng(np.random.SeedSequence(case.seed, spawn_key=(key, r)))


def _run_chunk(spec: RunSpec) -> dict[str, dict[str, Any]]:
    with single_threaded_blas(), warnings.catch_warnings():
        warnings.simplefilter("ignore")  # per-run warnings are counted, not printed
        return _run_chunk_st(spec)


def _run_chunk_st(spec: RunSpec) -> dict[str, dict[str, Any]]:
    case = spec.case
    exp = Experiment(case)
    t, u = exp.t, exp.u
    uu = u[:, 0] if case.n_inputs == 1 else u
    # the FOH-simulated truth, the reference of SER
    import control as ct

    tss = ct.ss(case.model())
    _, yref, _ = signal.lsim((tss.A, tss.B, tss.C, tss.D), u, t, interp=True)
    yref = np.asarray(yref, float).reshape(t.size, -1)
    # the identifiers' inter-sample assumption: a smooth (exactly simulated) input is closest
    # to first-order hold
    intersample = "zoh" if case.simulation == "zoh" else "foh"
    k = spec.stop - spec.start
    npar = case.theta.size
    opts = {name: dict(o) for name, o in spec.options}
    idents = {}
    out: dict[str, dict[str, Any]] = {}
    for name in spec.identifiers:
        out[name] = dict(theta=np.full((k, npar), np.nan), std=np.full((k, npar), np.nan),
                         ser=np.full(k, np.nan), sec=np.full(k, np.nan),
                         conv=np.zeros(k, bool), iters=np.zeros(k), failures=[])
        try:
            idents[name] = get_identifier(name)
        except MorbenchError as e:
            out[name]["failures"] = [str(e)] * k
    for r in range(spec.start, spec.stop):
        i = r - spec.start
        _, y = exp.record(spec.level, run_rng(case, spec.level, r))
        yy = y[:, 0] if case.n_outputs == 1 else y
        for name, ident in idents.items():
            o = out[name]
            t0 = time.perf_counter()
            try:
                kw = {"intersample": intersample} | opts[name]  # an option overrides it
                res = ident.identify(t, uu, yy, case.order, num_degree=case.num_degree, **kw)
                th = np.asarray(res.params, dtype=float)
                if th.shape != (npar,):
                    raise MorbenchError(f"returned {th.size} parameters, the case has {npar}")
            except Exception as e:  # noqa: BLE001 - a failing plugin is a failed run
                o["sec"][i] = time.perf_counter() - t0
                o["failures"].append(f"{type(e).__name__}: {e}".splitlines()[0][:200])
                continue
            o["sec"][i] = time.perf_counter() - t0
            ser = _ser_db(yref, res.model, t, u)
            why = failed_fit(res, ser)
            if why:  # a diverged fit is a failed run, its digits are noise
                o["failures"].append(why)
                continue
            o["theta"][i] = th
            sd = res.std()
            if sd is not None and sd.shape == (npar,):
                o["std"][i] = sd
            o["conv"][i] = bool(res.converged)
            o["iters"][i] = res.iterations
            o["ser"][i] = ser
    return out


def failed_fit(res: Any, ser_db: float) -> str:
    """Why a returned estimate counts as a failed run ("" when it does not).

    * the identifier says so (``res.failure``: e.g. Denery's iteration ended above the cost of
      its equation-error start, :func:`morbench.identification.quasilin.divergence`);
    * its response from rest is further from the true one than zero is (SER < 0 dB; -inf when
      the response overflowed).  Such a model carries no information on the system, and its
      digits are the iteration's noise: another machine's rounding gives others.
    """
    failure = getattr(res, "failure", "")
    if failure:
        return str(failure)
    if ser_db < 0:
        return ("diverged: the model's response from rest is further from the true one than "
                "zero (SER below 0 dB)")
    return ""


def with_levels(c: IdentCase, levels: Sequence[float] | None) -> tuple[IdentCase, list[int]]:
    """The case with the requested noise levels (the case's own by default); a level the case
    does not list is added (same law, that level for every output)."""
    if levels is None:
        return c, list(range(len(c.noise.labels)))
    what = "NSR" if c.noise.measure == "nsr" else "sigma"
    hi = 1000.0 if what == "NSR" else float("inf")
    vals = []
    for lv in levels:
        try:
            v = float(lv)
        except (TypeError, ValueError):
            raise MorbenchError(f"--nsr: a noise level must be a number, got {lv!r}") from None
        if not (math.isfinite(v) and 0 <= v <= hi):
            raise MorbenchError(f"--nsr: noise level {lv} is out of range; {what} levels are "
                                + ("percentages in [0, 1000]" if what == "NSR"
                                   else "non-negative standard deviations"))
        vals.append(v)
    if len(set(vals)) != len(vals):
        raise MorbenchError("--nsr: a noise level is listed twice")
    rows = []
    for v in vals:
        hit = [i for i, x in enumerate(c.noise.labels) if abs(x - v) <= 1e-9 * max(1.0, v)]
        rows.append(c.noise.levels[hit[0]] if hit else np.full(c.n_outputs, v))
    noise = replace(c.noise, levels=np.array(rows))
    return replace(c, noise=noise), list(range(len(vals)))


def not_applicable(case: IdentCase, name: str) -> str:
    """Why identifier ``name`` does not apply to ``case`` ("" when it does): a SISO-only
    identifier on a multi-input or multi-output case."""
    if case.siso or getattr(get_identifier(name), "mimo", False):
        return ""
    return (f"not applicable: SISO only (case '{case.name}' has {case.n_inputs} input(s) and "
            f"{case.n_outputs} output(s))")


def _check_option_names(options: dict[str, dict[str, Any]] | None,
                        names: Sequence[str]) -> None:
    """Refuse options for an identifier that is not registered or not in this run (a typo
    such as ``awsl.fb`` would else be dropped without a word)."""
    known = available_identifiers()
    for ident in (options or {}):
        if ident not in known:
            raise MorbenchError(f"an option names identifier '{ident}', which is unknown; the "
                                f"identifiers are {', '.join(sorted(known))}")
        if ident not in names:
            raise MorbenchError(f"options for identifier '{ident}' are given, but this run "
                                f"does not include it (identifiers: {', '.join(names)}); add "
                                "it to --identifier or drop its options")


def _check_request(case: IdentCase, identifiers: Sequence[str], levels: Sequence[int],
                   runs: int) -> None:
    known = available_identifiers()
    for name in identifiers:
        if name not in known:
            raise MorbenchError(f"unknown identifier '{name}'; the identifiers are "
                                f"{', '.join(sorted(known)) or '(none)'}")
        ident = get_identifier(name)
        if not_applicable(case, name):
            continue  # a row saying so (run_case), not a refusal
        supports = getattr(ident, "supports", None)
        if callable(supports):
            why = supports(case.order, case.num_degree)
            if why:
                raise MorbenchError(f"identifier '{name}' cannot identify case '{case.name}' "
                                    f"(order {case.order}, numerator degree "
                                    f"{case.num_degree}): {why}")
    if isinstance(runs, bool) or not isinstance(runs, int | np.integer) or runs < 2:
        raise MorbenchError(f"--runs must be an integer >= 2 (mean and variance need two "
                            f"runs), got {runs!r}")
    if not levels:
        raise MorbenchError("--nsr: no noise level chosen")


def run_case(
    case: str | IdentCase,
    identifiers: Sequence[str] | None = None,
    *,
    levels: Sequence[float] | None = None,
    runs: int | None = None,
    settings: str = "source",
    options: dict[str, dict[str, Any]] | None = None,
    order: int | None = None,
    num_degree: int | None = None,
    workers: int | None = 1,
    dask: str | None = None,
    quiet: bool = True,
    estimates: dict[tuple[float, str], np.ndarray] | None = None,
    max_runs: int | None = None,
) -> pd.DataFrame:
    """Monte Carlo of ``identifiers`` on ``case``; one row per identifier, level, parameter.

    Parameters
    ----------
    case : name or :class:`~morbench.identification.cases.IdentCase`
    identifiers : registered identifier names (default: every registered one)
    levels : noise levels to run (NSR % or sigma, as the case measures them; default: the
        case's; a level the case does not list is added)
    runs : Monte Carlo runs per level (default: the case's)
    settings : ``"source"`` (the case's ``[identifiers.NAME]`` settings, e.g. the thesis'
        Fb = 0.4 Hz) or ``"default"`` (each identifier's own defaults)
    options : extra options per identifier, ``{name: {option: value}}``
    order, num_degree : the model structure asked for; refused unless it is the case's (the
        bias, variance and bound are of the case's true parameters)
    workers, dask : executors (:func:`morbench.core.executors.map_ordered`)
    estimates : dict, optional
        Filled with every run's estimate, ``{(level, identifier): (runs, n_theta) array}``
        (NaN rows for failed runs), for paired comparisons on the same records.
    max_runs : the most fits (runs x levels x identifiers) allowed, checked before anything
        is built (:func:`morbench.core.limits.check_run_count`; None: the default limit)

    Returns
    -------
    pandas.DataFrame
        Columns :data:`TABLE_COLUMNS`; ``df.attrs`` holds the case name, ``||y0||``, the
        seconds taken and the failure reasons.
    """
    max_runs = check_max_runs(max_runs)
    c = get_case(case)
    names = list(identifiers) if identifiers is not None else sorted(available_identifiers())
    _check_option_names(options, names)
    if settings not in ("source", "default"):
        raise MorbenchError(f"settings must be 'source' or 'default', got {settings!r}")
    for what, asked, has in (("order", order, c.order), ("num_degree", num_degree,
                                                          c.num_degree)):
        if asked is not None and asked != has:
            raise MorbenchError(f"case '{c.name}' has a true model of {what} {has}; "
                                f"{what} {asked} does not match it (the Monte Carlo scores the "
                                "true parameters); drop the option or choose another case")
    c, idx = with_levels(c, levels)
    n_runs = c.runs if runs is None else runs
    _check_request(c, names, idx, n_runs)
    check_run_count({"runs per level": n_runs, "noise levels": len(idx),
                     "identifiers": len(names)}, max_runs, what="Monte Carlo")
    skipped = {name: why for name in names if (why := not_applicable(c, name))}
    run_names = [name for name in names if name not in skipped]
    checked = {}
    for name in run_names:
        opts = _options_for(c, name, settings, options)
        checked[name] = tuple(sorted(check_options(get_identifier(name), opts).items()))
    specs = [
        RunSpec(c, li, s, min(s + CHUNK, n_runs), tuple(run_names), tuple(checked.items()))
        for li in idx for s in range(0, n_runs, CHUNK)
    ] if run_names else []
    t0 = time.perf_counter()
    parts = map_ordered(_run_chunk, specs, workers=workers, dask=dask, quiet=quiet,
                        desc=f"identify {c.name}") if specs else []
    merged: dict[tuple[int, str], dict[str, Any]] = {}
    for spec, part in zip(specs, parts, strict=True):
        for name, o in part.items():
            m = merged.setdefault((spec.level, name), {k: [] for k in o})
            for key, v in o.items():
                m[key].append(v)
    for name, why in skipped.items():  # every run of an identifier that does not apply
        for li in idx:
            merged[(li, name)] = dict(theta=[np.full((n_runs, c.theta.size), np.nan)],
                                      std=[np.full((n_runs, c.theta.size), np.nan)],
                                      ser=[np.full(n_runs, np.nan)], sec=[np.zeros(0)],
                                      conv=[np.zeros(n_runs, bool)], iters=[np.zeros(n_runs)],
                                      failures=[[why] * n_runs])
    if estimates is not None:
        for (li, name), m in merged.items():
            estimates[(float(c.noise.labels[li]), name)] = np.vstack(m["theta"])
    df = summarize(c, merged, names, idx, settings)
    df.attrs.update(case=c.name, seconds=time.perf_counter() - t0, runs=n_runs)
    return df


def _var_se(v: np.ndarray) -> np.ndarray:
    R = v.shape[0]
    mean = v.mean(0)
    var = v.var(0, ddof=1)
    m4 = ((v - mean) ** 4).mean(0)
    return np.sqrt(np.maximum(m4 - var**2 * (R - 3) / (R - 1), 0.0) / R)


def summarize(case: IdentCase, merged: dict[tuple[int, str], dict[str, Any]],
              names: Sequence[str], levels: Sequence[int], settings: str) -> pd.DataFrame:
    """The table of :func:`run_case` from the per-run arrays."""
    exp = Experiment(case)
    truth = case.theta
    pnames = case.param_names
    printed = {(p.identifier, p.level, p.settings): p for p in case.printed}
    rows = []
    for li in levels:
        label = case.noise.labels[li]
        n_runs = sum(len(a) for a in merged[(li, names[0])]["theta"]) if names else 0
        # the runs' own initial states: the bound is their mean bound (experiment.crlb)
        x0s = (np.array([exp.draw_x0(run_rng(case, li, r)) for r in range(n_runs)])
               if case.initial_state.random else None)
        bounds: dict[bytes, np.ndarray] = {}
        for name in names:
            m = merged[(li, name)]
            theta = np.vstack(m["theta"])
            std = np.vstack(m["std"])
            ok = np.all(np.isfinite(theta), axis=1)
            # over the runs this identifier returned (all of them, usually: one bound per level)
            if ok.tobytes() not in bounds:
                sel = x0s[ok] if x0s is not None else None
                bounds[ok.tobytes()] = np.diag(crlb(exp, li, sel))
            C = bounds[ok.tobytes()]
            fails = [f for part in m["failures"] for f in part]
            v, R = theta[ok], int(ok.sum())
            sec = np.concatenate(m["sec"])
            conv = np.concatenate(m["conv"])[ok]
            its = np.concatenate(m["iters"])[ok]
            ser = np.concatenate(m["ser"])[ok]
            pr = printed.get((name, label, settings))
            for j, pn in enumerate(pnames):
                base = dict(case=case.name, identifier=name, settings=settings, level=label,
                            param=pn, true=truth[j], crlb=C[j], runs=R,
                            failed=len(theta) - R,
                            printed_table=pr.table if pr else "",
                            printed_mean=pr.mean.get(pn, np.nan) if pr else np.nan,
                            printed_var=pr.var.get(pn, np.nan) if pr else np.nan,
                            ms_per_fit=1e3 * float(np.nanmean(sec)) if sec.size else np.nan,
                            failure=max(set(fails), key=fails.count) if fails else "")
                if R >= 2:
                    x = v[:, j]
                    err2 = (x - truth[j]) ** 2
                    mse = float(err2.mean())
                    sd = std[ok, j]
                    has_sd = np.isfinite(sd)
                    cover = (float(np.mean(np.abs(x[has_sd] - truth[j]) <= 1.96 * sd[has_sd]))
                             if has_sd.any() else np.nan)
                    base.update(
                        mean=float(x.mean()), mean_se=float(x.std(ddof=1) / math.sqrt(R)),
                        bias=float(x.mean() - truth[j]), var=float(x.var(ddof=1)),
                        var_se=float(_var_se(v)[j]), mse=mse,
                        mse_over_crlb=mse / C[j] if C[j] > 0 else np.nan,
                        mse_over_crlb_se=(float(err2.std(ddof=1) / math.sqrt(R) / C[j])
                                          if C[j] > 0 else np.nan),
                        coverage95=cover, converged=float(conv.mean()),
                        iterations=float(its.mean()),
                        ser_db_median=float(np.median(ser)) if ser.size else np.nan)
                rows.append(base)
    df = pd.DataFrame(rows)
    for col in TABLE_COLUMNS:
        if col not in df.columns:
            df[col] = np.nan
    return df[TABLE_COLUMNS]
