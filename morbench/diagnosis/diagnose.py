"""diagnose: compare, refit, rank every catalogue effect (:mod:`morbench.diagnosis.rank`), or
run the whole loop (:mod:`morbench.diagnosis.iterate`); and the shipped demos."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from morbench.core.errors import MorbenchError
from morbench.core.hold import judge_hold
from morbench.core.score import ser_db

from ._threads import single_threaded_blas
from .compare import check_intersample, check_output_varies, parse_bands
from .data import Data, load_csv
from .effects import parse_adds
from .limits import check_diagnose_order
from .longrecord import diagnose_long, ranking_window
from .model import Model, load_model, require_stable
from .rank import (
    SIGNIFICANT_DBIC,
    Diagnosis,
    add_warning,
    beats_linear,
    best_fit,
    check_adds,
    check_kinds,
    decide_hold,
    diagnose_under,
    refit_command,
)
from .refit import refit_under

__all__ = ["SIGNIFICANT_DBIC", "Diagnosis", "add_warning", "beats_linear", "demo_dir",
           "demo_names", "diagnose", "load_demo", "refit_command"]


def demo_dir(intersample: str = "zoh") -> Path:
    """The shipped demos: ``cases/demos`` (simulated under ZOH) or ``cases/demos/foh``."""
    import morbench_cases

    d = Path(morbench_cases.__file__).parent / "demos"
    if check_intersample(intersample) == "foh":
        return d / "foh"
    if intersample != "zoh":
        raise MorbenchError("the demos exist under intersample zoh and foh; choose one")
    return d


def demo_names(intersample: str = "zoh") -> list[str]:
    d = demo_dir(intersample)
    return sorted(p.stem for p in d.glob("*.csv")) if d.is_dir() else []


def load_demo(name: str | None = None,
              intersample: str = "zoh") -> tuple[Data, Model, dict[str, Any]]:
    """A shipped demo: (data, the model to start from, its metadata incl. the hidden effect).

    ``intersample``: the set simulated with the input held (``"zoh"``) or linear (``"foh"``)
    between samples; the data carry it (:attr:`Data.intersample`).
    """
    names = demo_names(intersample)
    if not names:
        raise MorbenchError("no demo datasets found; run cases/demos/make_demos.py")
    d = demo_dir(intersample)
    meta_all = json.loads((d / "index.json").read_text(encoding="utf-8"))
    if name is None:
        name = meta_all["default"]
    if name not in names:
        raise MorbenchError(f"unknown demo '{name}'; choose one of {names}")
    meta = meta_all["demos"][name]
    data = load_csv(d / f"{name}.csv")
    model = load_model(str(d / f"{name}.model.json"))
    return data, model, meta


def diagnose(
    data: Data | None = None,
    model: Any = None,
    *,
    add: list[str] | None = None,
    kinds: list[str] | None = None,
    bands: str | None = None,
    windows: int = 4,
    save: str | Path | None = None,
    plot: str | Path | None = None,
    max_nfev: int = 120,
    intersample: str | None = None,
    max_order: int | None = None,
    iterate: bool = False,
    max_steps: int = 6,
) -> Diagnosis:
    """Compare, refit, try every catalogue effect, rank them; with ``add``, refit with them.

    Parameters
    ----------
    data, model : the measurements and the model as given.  With neither, the first shipped demo
        (``cases/demos``) and its model are used.
    add : effects to add, ``"KIND"`` or ``"KIND=name:value,..."`` (the values start the fit).
    kinds : restrict the catalogue (default: every effect).
    bands : bands for every per-band table (default: octaves over the excited range).
    save : write the spec of the model after ``add`` to this JSON file.
    plot : folder for the compare figures of the baseline (and the model after ``add``).
    intersample : ``"zoh"``, ``"foh"`` or ``"auto"``; None (default): the data's own
        (:attr:`Data.intersample`, ``auto`` unless the CSV declares it).  ``auto``:
        :func:`decide_hold` gives a first choice and the whole diagnosis runs under it; its
        best model (lowest BIC) is then refitted under the other hold, weighed by the same rule,
        and if the other hold wins the diagnosis runs again under it.
        ``out["intersample"]`` says what was chosen and why, with the SERs under both holds.
    max_order : the highest model order taken (default
        :data:`~morbench.diagnosis.limits.MAX_DIAGNOSE_ORDER`, 12); above it a refusal.
    iterate : run the whole loop instead (:func:`morbench.diagnosis.iterate.iterate`: add the
        best significant effect, refit, rank again, until nothing is significant or the residual
        is at the noise ceiling); returns its :class:`~morbench.diagnosis.iterate.Iteration`.
        Refused together with ``add``.
    max_steps : with ``iterate``, at most this many effects are added.
    """
    data, model = _data_and_model(data, model)
    if iterate:
        if add:
            raise MorbenchError("--iterate chooses the effects itself; drop --add (or drop "
                                "--iterate to add effects by hand)")
        from .iterate import iterate as run_loop

        check_diagnose_order(load_model(model).order, max_order)  # before any fit
        return run_loop(data, model, kinds=kinds, bands=bands, windows=windows,
                        max_steps=max_steps, save=save, intersample=intersample,
                        max_nfev=max_nfev)
    if isinstance(data, str | Path):
        data = load_csv(data)
    given = load_model(model)
    check_diagnose_order(given.order, max_order)  # before any fit runs
    require_stable(given, "diagnose")
    if not given.siso:
        raise MorbenchError("diagnose needs a SISO model; give num/den or a one-input state space")
    u, y = data.siso("diagnose")
    check_output_varies(data)
    window = ranking_window(data)  # a long record is ranked on a bounded window
    if window is not None:
        return diagnose_long(diagnose, data, model, window, add=add, kinds=kinds, bands=bands,
                             windows=windows, save=save, plot=plot, max_nfev=max_nfev,
                             intersample=intersample, max_order=max_order)
    dt = data.dt
    blist = parse_bands(bands, data.u, dt)
    screen = kinds is None  # the default catalogue is screened, named kinds are fitted
    kinds = check_kinds(kinds)
    adds = parse_adds(list(add or []))
    check_adds(given, adds)
    if save is not None and not adds:
        raise MorbenchError("--save writes the model after --add; give at least one --add")
    req = check_intersample(data.intersample if intersample is None else intersample)
    args = (data, given, u, y, dt, blist, kinds, adds, windows, save, plot, max_nfev, screen)
    return _under_the_hold(req, args)


def _data_and_model(data: Data | str | Path | None, model: Any) -> tuple[Any, Any]:
    """The records and the model as given, or (neither given) the first shipped demo's."""
    if data is None:
        if model is not None:
            raise MorbenchError("give the data as well as the model (or neither, for the demo)")
        data, model, _ = load_demo()
    if model is None:
        raise MorbenchError("give a model with --model (JSON spec, file or CASE:published:NAME)")
    return data, model


def _under_the_hold(req: str, args: tuple) -> Diagnosis:
    """:func:`diagnose_under` under the requested hold; under ``auto``, :func:`decide_hold`'s
    first choice, confirmed on the best model found (refitted under the other hold) or run
    again under the other hold where that wins.  ``args``: diagnose_under's after the hold."""
    data, given, u, y, dt = args[:5]
    max_nfev = args[11]
    with single_threaded_blas():
        block = None
        hold = req
        if req == "auto":
            hold, block = decide_hold(data, given, max_nfev)
        out = diagnose_under(hold, *args)
        if block is None:
            block = dict(out["baseline"]["intersample"])
        else:  # confirm on the best model found; run again under the other hold if it wins
            other = "foh" if hold == "zoh" else "zoh"
            best = best_fit(out)
            alt = refit_under(best, u, y, dt, other, max_nfev)
            label = best.model.label
            block["best_model"] = {"kind": label, hold: ser_db(y, best.residual),
                                   other: ser_db(y, alt.residual)}
            # the same rule on the best model: where it fits both holds alike, the declared
            # hold, a staircase input, or (with a delay) the hold whose delay is whole samples
            delays = ({hold: float(best.model.effect("delay").params["tau"]),
                       other: float(alt.model.effect("delay").params["tau"])}
                      if "delay" in best.model.kinds else None)
            c = judge_hold({hold: best.rss, other: alt.rss}, y.size, data.u,
                           None if data.intersample == "auto" else data.intersample,
                           delays=delays, dt=dt)
            pick, why = c.hold, c.reason
            if pick != hold:
                out = diagnose_under(other, *args)
                block["chosen"] = other
                block["reason"] = f"best model ({label}): {why}"
                block["basis"] = (f"the best model found ({label}) under both holds; the "
                                  f"first choice ({hold}, {block['basis']}) was overturned")
            else:
                block["basis"] += f"; confirmed by the best model ({label}): {why}"
        out["intersample"] = block
        out["baseline"]["intersample"] = block
    return out
