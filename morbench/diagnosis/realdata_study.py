"""the modelling loop on real measurements (DaISy and the cascaded tanks).

For each dataset: a linear model is fitted on the estimation record (output error, free initial
state, :func:`morbench.fit` with ``method="oe"``), then the diagnosis loop runs on it
(:func:`iterate_effects`: diagnose, add the best significant effect, refit, repeat) and every
step is scored on the estimation record *and* on a validation record nobody fitted (free initial
state, :func:`morbench.diagnosis.compare`, under the hold the diagnosis chose).  What the loop
names is set against the known physics of the system (:data:`PHYSICS`).

The data live outside the project (``../shared/data`` beside the repository, see its README);
:func:`data_dir` finds them and every entry point here says so plainly when they are absent.

:func:`iterate_effects` is the one place that knows how the loop is driven: by
``diagnose --iterate`` (:mod:`morbench.diagnosis.iterate`) where it exists, else by one
:func:`diagnose` to rank and one with ``add=[kind]`` to refit per step; both give the same
step records.
"""

from __future__ import annotations

import csv
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from morbench.core.errors import MorbenchError

from .compare import compare
from .data import Data, from_arrays
from .diagnose import diagnose

__all__ = ["DATASETS", "PHYSICS", "Dataset", "data_dir", "iterate_effects", "load_dataset",
           "run_study", "write_realdata"]

#: the environment variable that points to another copy of the data folder
DATA_ENV = "MORBENCH_SHARED_DATA"


def data_dir() -> Path:
    """``$MORBENCH_SHARED_DATA``, else ``../shared/data`` beside the repository."""
    env = os.environ.get(DATA_ENV)
    if env:
        return Path(env)
    return Path(__file__).resolve().parents[2].parent / "shared" / "data"


@dataclass(frozen=True)
class Dataset:
    """One real record: how to split it into estimation and validation data, and its model."""

    name: str
    file: str
    dt: float
    order: int
    dt_note: str
    split: str  # "columns": u_est,y_est,u_val,y_val; "halves": first/second half
    num_degree: int | None = None


DATASETS: dict[str, Dataset] = {
    "cascaded-tanks": Dataset(
        "cascaded-tanks", "cascaded-tanks.csv", 4.0, 2,
        "s, the benchmark's sampling interval", "columns"),
    "robot-arm": Dataset(
        "robot-arm", "daisy-robot-arm.csv", 1.0, 2,
        "(an assumption: not given in our copy; time in samples, frequencies in rad/sample)",
        "halves"),
    "ball-and-beam": Dataset(
        "ball-and-beam", "daisy-ball-and-beam.csv", 0.1, 3,
        "s (DaISy 96-004)", "halves"),
}

#: what is known of each system, and which catalogue effects would stand for it
PHYSICS: dict[str, dict[str, Any]] = {
    "cascaded-tanks": {
        "known": "square-root (Torricelli) outflow of both tanks: a level-dependent, concave "
                 "static nonlinearity; overflow of the upper tank on large inputs: a hard "
                 "saturation of the level",
        "matches": {
            "sqrt_outflow": "yes: Torricelli's square-root outflow of both tanks, acting on "
                            "the levels (the states)",
            "overflow": "yes: the overflow (the upper tank spills, a share into the lower "
                        "one; the lower tank's level saturates)",
            "saturation": "partly: overflow is a saturation of the upper tank's level, not of "
                          "the pump voltage; a saturation at the input stands in for it",
            "deadzone": "partly: below a pump voltage nothing reaches the lower tank in a "
                        "square-root outflow near empty; a deadzone at the input mimics it",
            "offset": "no physics of its own: the level's operating point, which a free "
                      "initial state of a linear model cannot hold for a whole record",
            "lag": "no physical lag is known (the two tank levels are the model's two "
                   "states): a third real pole that lets a linear model follow the "
                   "level-dependent time constants of the square-root outflow better on "
                   "average, not the nonlinearity itself",
            "hammerstein": "partly: a concave (square-root-like) map at the input stands in "
                           "for the square-root outflow, which acts on the levels",
            "wiener": "partly: a saturating map at the output has the overflow's shape (the "
                      "level cannot rise above the tank's top)",
        },
    },
    "robot-arm": {
        "known": "lightly damped flexible modes of the arm on a motor: resonances a low-order "
                 "rigid model lacks",
        "matches": {"resonance": "yes: a flexible mode"},
    },
    "ball-and-beam": {
        "known": "ball position from beam angle: a near double integrator (rolling ball), "
                 "run under feedback",
        "matches": {},
    },
}


def _read_columns(path: Path) -> dict[str, np.ndarray]:
    with open(path, encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    if not rows:
        raise MorbenchError(f"{path}: no data rows")
    return {k.strip(): np.array([float(r[k]) for r in rows]) for k in rows[0]}


def load_dataset(name: str, folder: str | Path | None = None) -> tuple[Data, Data]:
    """(estimation, validation) records of ``name`` (a key of :data:`DATASETS`).

    The cascaded tanks have both records in the file; the DaISy records are split in halves
    (first half estimation, second half validation).
    """
    if name not in DATASETS:
        raise MorbenchError(f"unknown real dataset '{name}'; choose one of {sorted(DATASETS)}")
    ds = DATASETS[name]
    path = Path(folder or data_dir()) / ds.file
    if not path.is_file():
        raise MorbenchError(f"{path} is not there: the real data live in ../shared/data beside "
                            f"the repository (or ${DATA_ENV}); see that folder's README")
    cols = _read_columns(path)
    if ds.split == "columns":
        recs = [(cols["u_est"], cols["y_est"]), (cols["u_val"], cols["y_val"])]
    else:
        h = cols["u"].size // 2
        recs = [(cols["u"][:h], cols["y"][:h]), (cols["u"][h:], cols["y"][h:])]
    return tuple(from_arrays(u, y, dt=ds.dt, source=f"{ds.file} ({part})")
                 for (u, y), part in zip(recs, ("estimation", "validation"), strict=True))


def linear_start(est: Data, order: int, num_degree: int | None = None) -> dict[str, Any]:
    """The linear model the loop starts from: output error, free initial state (``oe``)."""
    from morbench.core.systems import coefficients
    from morbench.identification.fit import fit

    u, y = est.siso("the real-data study")
    num, den = coefficients(fit(est.t, u, y, order, "oe", num_degree=num_degree))
    return {"num": [float(v) for v in np.trim_zeros(num, "f")], "den": [float(v) for v in den]}


def _rejected(d: dict[str, Any], chosen: str | None) -> list[dict[str, str]]:
    """The candidates of diagnosis ``d`` not added, and why (as ``steps[].rejected``)."""
    out = []
    for c in d["candidates"]:
        if c["kind"] == chosen:
            continue
        if not c["applicable"]:
            why = f"not applicable: {c['reason']}"
        elif c.get("significant"):
            why = f"significant but weaker (BIC {c['bic']:.0f})"
        else:
            why = f"not significant (BIC {c['delta_bic']:.0f} below the linear refit)"
        out.append({"kind": c["kind"], "reason": why})
    return out


def _record(kind: str | None, spec: dict[str, Any], fit: dict[str, Any], hold: str,
            chosen_by: dict[str, Any] | None, next_diagnosis: dict[str, Any] | None) -> dict:
    """One step: what was added (from the diagnosis ``chosen_by``) and what the diagnosis of
    the new model says next (``next_diagnosis``: its verdict)."""
    return {"kind": kind, "model": spec, "params": fit.get("params", {}),
            "uncertainty": fit.get("uncertainty", {}), "ser_db": fit["ser_db"],
            "bic": fit.get("bic"), "bands": fit["bands"], "hold": hold,
            "delta_bic_eff": fit.get("delta_bic_eff"), "n_eff": fit.get("n_eff"),
            "rejected": [] if chosen_by is None else _rejected(chosen_by, kind),
            "verdict": None if next_diagnosis is None else next_diagnosis["verdict"]}


def _pass_by_add(est: Data, model: dict[str, Any], max_steps: int, hold: str | None):
    """Effects added one at a time: :func:`diagnose` ranks, ``diagnose(add=[kind])`` refits."""
    steps: list[dict[str, Any]] = []
    current = model
    d = diagnose(est, current, intersample=hold)
    hold = d["intersample"]["chosen"]
    first = d
    while len(steps) < max_steps:
        sig = [c for c in d["candidates"] if c.get("significant")]
        if not sig:
            break
        kind = sig[0]["kind"]
        a = diagnose(est, current, add=[kind], kinds=[kind], intersample=hold)
        eff = next(e for e in a["model"].get("effects", []) if e["kind"] == kind)
        fit = {"params": dict(eff["params"]), "ser_db": a["after"]["ser_db"],
               "uncertainty": {k.split(".", 1)[1]: v for k, v in a["uncertainty"].items()
                               if k.startswith(kind + ".")},
               "bic": a["after"]["bic"], "bands": a["after"]["bands"]}
        current = a["model"]
        chosen_by, d = d, diagnose(est, current, intersample=hold)
        steps.append(_record(kind, current, fit, hold, chosen_by, d))
    return steps, first, d, hold


def _pass_by_iterate(iterate: Any, est: Data, model: dict[str, Any], max_steps: int,
                     hold: str | None, validate: Data | None = None):
    """The same pass by ``diagnose --iterate`` (:func:`morbench.diagnosis.iterate.iterate`),
    every step scored on ``validate`` (the loop stops when its SER there stops rising)."""
    res = iterate(est, model, max_steps=max_steps, intersample=hold, validate=validate)
    hold, ds = res["intersample"], list(res.diagnoses)
    steps = [_record(s["kind"], s["spec"], s, hold, ds[k],
                     ds[k + 1] if k + 1 < len(ds) else None)
             for k, s in enumerate(res["steps"])]
    if res["stopped"] == "validation stopped improving":  # the next diagnosis' pick was undone
        if steps:
            steps[-1]["verdict"] = f"{res['stopped']}: {res['stop_reason']}"
        else:
            ds[0] = {**ds[0], "verdict": f"{res['stopped']}: {res['stop_reason']}"}
    if steps and steps[-1]["verdict"] is None:  # stopped without diagnosing the last model
        steps[-1]["verdict"] = f"{res['stopped']}: {res['stop_reason']}"
    last = ds[-1] if res["stopped"] == "nothing significant" else None
    return steps, ds[0], last, hold


def iterate_effects(est: Data, model: dict[str, Any], *, max_steps: int = 4,
                    intersample: str | None = None,
                    validate: Data | None = None) -> list[dict[str, Any]]:
    """The diagnosis loop on ``est`` from ``model``: a list of steps, the first the model given.

    **The adapter** (the one place that knows how the loop is driven).  One *pass* adds
    effects until none is significant: by ``diagnose --iterate``
    (:func:`morbench.diagnosis.iterate.iterate`) when that module exists, otherwise by
    :func:`diagnose` once per step to rank the catalogue on the current model and once with
    ``add=[kind]`` to refit every parameter with the first *significant* candidate (output
    error, free initial state).  When a pass ends on diagnose's advice "refit with order
    n+1" (its one-order-higher linear refit wins), that refit (effects kept) becomes the next
    step, recorded as kind ``"order n+1"``, and another pass starts.  At most ``max_steps``
    steps in all; the hold is chosen on the model as given and kept.  With ``validate`` every
    step is scored on that record: ``diagnose --iterate --validate`` stops (undoing the step)
    when its SER there does not rise, and an "order n+1" step is taken only when it raises it.

    Returns
    -------
    list of dict
        ``kind`` (None for the starting model), ``model`` (spec), ``params`` and
        ``uncertainty`` of the added effect, ``ser_db`` (free initial state, estimation
        record), ``bic``, ``bands``, ``hold``, ``rejected`` (the other candidates of the
        diagnosis that chose this step, and why) and ``verdict`` (what the diagnosis of this
        step's model says).
    """
    try:
        from .iterate import iterate  # diagnose --iterate

        def one_pass(m, n, h):
            return _pass_by_iterate(iterate, est, m, n, h, validate)
    except ImportError:
        def one_pass(m, n, h):
            return _pass_by_add(est, m, n, h)

    current, hold = dict(model), intersample
    steps, first, last, hold = one_pass(current, max_steps, hold)
    base = first["linear_refit"]["same_order"]
    start = {"ser_db": first["baseline"]["ser_db"], "bic": base["bic"],
             "bands": first["baseline"]["bands"]}
    steps.insert(0, _record(None, current, start, hold, None, first))
    while len(steps) - 1 < max_steps and last is not None:
        up = last["linear_refit"]["order_plus_one"]
        if up is None or not last["verdict"].startswith("missing linear dynamics"):
            break
        if validate is not None:
            was = _validate(validate, steps[-1]["model"], hold)["ser_db"]
            now = _validate(validate, up["spec"], hold)["ser_db"]
            if not now > was:
                steps[-1]["verdict"] += (
                    f" Not taken: the order-{len(up['spec']['den']) - 1} refit's validation "
                    f"SER {now:.2f} dB does not rise above {was:.2f} dB (validation stopped "
                    "improving).")
                break
        current = up["spec"]
        left = max_steps - len(steps)  # after this order step
        if left > 0:
            more, d, last, hold = one_pass(current, left, hold)
        else:  # no step left: only what the diagnosis of this model says
            more, d = [], diagnose(est, current, intersample=hold)
        steps.append(_record(f"order {len(current['den']) - 1}", current, up, hold, None, d))
        steps += more
    return steps


def _validate(val: Data, spec: dict[str, Any], hold: str) -> dict[str, Any]:
    c = compare(val, spec, intersample=hold)
    s = c.summary
    return {"ser_db": s["ser_db"], "bands": s["bands"], "noise_ceiling_db": s["noise_ceiling_db"],
            "rmse": float(np.sqrt(np.mean(c.residual[:, 0] ** 2)))}


#: the known physics added by hand, one ``diagnose --add`` per step (the tanks)
PHYSICS_PATH: dict[str, tuple[str, ...]] = {"cascaded-tanks": ("sqrt_outflow", "overflow")}

#: published validation results on the cascaded-tanks benchmark: RMS simulation error (V) on
#: the validation record, as tabulated in Hindawi Math. Probl. Eng. 2021, 6613425, Table 2
#: (its column says "MSE"; the values are the RMS errors the cited papers report)
PUBLISHED_TANKS = (("BLA (best linear approximation)", 0.7574),
                   ("Volterra, 3rd degree (transient removal)", 0.54),
                   ("PNLSS (polynomial nonlinear state space)", 0.4498),
                   ("NLSS2", 0.3433))


def physics_path(name: str, est: Data, val: Data, start: dict[str, Any],
                 hold: str) -> list[dict[str, Any]]:
    """The known physics added by hand (:data:`PHYSICS_PATH`): ``diagnose(add=[kind])`` per
    step from ``start``, each step's significance by diagnose's rule, scored on ``val``."""
    steps = []
    current = start
    first = diagnose(est, current, intersample=hold)
    steps.append({"kind": None, "model": current, "params": {}, "uncertainty": {},
                  "ser_db": first["baseline"]["ser_db"], "bic": None, "hold": hold,
                  "significant": None, "delta_bic_eff": None, "n_eff": None})
    for kind in PHYSICS_PATH.get(name, ()):
        a = diagnose(est, current, add=[kind], kinds=[kind], intersample=hold)
        eff = next(e for e in a["model"]["effects"] if e["kind"] == kind)
        lin = a["linear_refit"]["same_order"]
        from .significance import effective_dbic

        after = a["after"]
        current = a["model"]
        steps.append({"kind": kind, "model": current, "params": dict(eff["params"]),
                      "uncertainty": {k.split(".", 1)[1]: v for k, v in a["uncertainty"].items()
                                      if k.startswith(kind + ".")},
                      "ser_db": after["ser_db"], "bic": after["bic"], "hold": hold,
                      "significant": bool(after["significant"]), "n_eff": after["n_eff"],
                      "delta_bic_eff": effective_dbic(lin["rss"], lin["n_params"],
                                                      after["rss"], after["n_params"],
                                                      after["n_eff"])})
    for s in steps:
        s["validation"] = _validate(val, s["model"], hold)
    return steps


def run_study(name: str, *, folder: str | Path | None = None, max_steps: int = 4,
              plot: str | Path | None = None) -> dict[str, Any]:
    """The loop on one real dataset, every step scored on estimation and validation data."""
    ds = DATASETS[name]
    est, val = load_dataset(name, folder)
    start = linear_start(est, ds.order, ds.num_degree)
    steps = iterate_effects(est, start, max_steps=max_steps, validate=val)
    for s in steps:
        s["validation"] = _validate(val, s["model"], s["hold"])
        s["physics"] = (None if s["kind"] is None else
                        "linear dynamics (diagnose's advice: refit one order higher)"
                        if s["kind"].startswith("order ") else
                        PHYSICS[name]["matches"].get(s["kind"], "no: not a known effect of "
                                                     "this system"))
    out = {"name": name, "file": ds.file, "dt": ds.dt, "dt_note": ds.dt_note,
           "order": ds.order, "split": ds.split, "n_est": est.n, "n_val": val.n,
           "known_physics": PHYSICS[name]["known"], "start": start, "steps": steps,
           "noise_ceiling_db": compare(est, start).summary["noise_ceiling_db"]}
    if name in PHYSICS_PATH:
        out["physics_path"] = physics_path(name, est, val, start, steps[0]["hold"])
        y = val.y[:, 0]
        out["published"] = [{"method": m, "rmse": v,
                             "ser_db": 20 * math.log10(math.sqrt(float(np.mean(y**2))) / v),
                             "ser_var_db": 20 * math.log10(float(np.std(y)) / v)}
                            for m, v in PUBLISHED_TANKS]
        out["val_y_rms"], out["val_y_std"] = math.sqrt(float(np.mean(y**2))), float(np.std(y))
    if plot is not None:
        out["figure"] = str(_figure(out, est, val, Path(plot)))
        if "physics_path" in out:
            out["physics_figure"] = str(_figure(
                {**out, "name": f"{name}-physics", "steps": out["physics_path"]}, est, val,
                Path(plot)))
    return out


def _figure(res: dict[str, Any], est: Data, val: Data, folder: Path) -> Path:
    """Validation output against the first and last models of the loop, and SER per step."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    folder.mkdir(parents=True, exist_ok=True)
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 6))
    t = val.t
    ax1.plot(t, val.y[:, 0], "k", lw=1, label="measured (validation)")
    for s, style in ((res["steps"][0], "C0--"), (res["steps"][-1], "C3-")):
        c = compare(val, s["model"], intersample=s["hold"])
        label = "linear" if s["kind"] is None else "after " + ", ".join(
            x["kind"] for x in res["steps"][1:])
        ax1.plot(t, c.yhat[:, 0], style, lw=1, label=f"{label} ({c.summary['ser_db']:.1f} dB)")
    ax1.set_xlabel("t [s]" if res["dt"] != 1.0 else "t [samples]")
    ax1.set_ylabel("y")
    ax1.legend(fontsize=8)
    k = np.arange(len(res["steps"]))
    ax2.plot(k, [s["ser_db"] for s in res["steps"]], "o-", label="estimation")
    ax2.plot(k, [s["validation"]["ser_db"] for s in res["steps"]], "s-", label="validation")
    ax2.set_xticks(k, ["linear"] + ["+" + s["kind"] for s in res["steps"][1:]])
    ax2.set_ylabel("SER [dB], free initial state")
    ax2.legend(fontsize=8)
    ax1.set_title(f"{res['name']}: the diagnosis loop, scored on data it did not see")
    p = folder / f"realdata-{res['name']}.png"
    fig.tight_layout()
    fig.savefig(p, dpi=90)
    plt.close(fig)
    return p


def _fmt(v: Any) -> str:
    return "n/a" if v is None or (isinstance(v, float) and not math.isfinite(v)) else f"{v:.2f}"


def _params_text(s: dict[str, Any]) -> str:
    bits = []
    for k, v in s["params"].items():
        if k in ("r0", "r1", "input"):
            continue
        sd = s["uncertainty"].get(k)
        bits.append(f"{k} = {v:.4g}" + (f" +/- {sd:.2g}" if sd else ""))
    return ", ".join(bits)


def markdown(results: list[dict[str, Any]]) -> str:
    """``results/realdata.md`` from :func:`run_study` results."""
    lines = ["# The modelling loop on real data", "",
             "<!-- generated by `morbench results` (morbench.diagnosis.realdata_study); "
             "do not edit -->", "",
             "A linear output-error model (free initial state) fitted on the estimation record, "
             "then the diagnosis loop (`iterate_effects`: diagnose, add the best significant "
             "effect, refit everything, repeat). Every step is scored with a free initial "
             "state on the estimation record and on the validation record, which no step saw; "
             "the loop stops when the validation SER stops rising (`diagnose --iterate "
             "--validate`), and significance counts the residual's correlation (the BIC gain "
             "on N_eff = N / tau effective samples, `morbench.diagnosis.significance`). "
             "What the data are and what is known: `../shared/data/README.md`; discussion: "
             "`docs/realdata.md`.", ""]
    for r in results:
        lines += [f"## {r['name']} (`{r['file']}`)", "",
                  f"dt = {r['dt']:g} {r['dt_note']}; start: linear order {r['order']} "
                  f"(`oe`), {r['n_est']} estimation / {r['n_val']} validation samples "
                  f"({'the two records of the file' if r['split'] == 'columns' else 'first and second half'}); "  # noqa: E501
                  f"noise ceiling of the estimation record {_fmt(r['noise_ceiling_db'])} dB. "
                  f"Known physics: {r['known_physics']}.", "",
                  "| step | added | parameters +/- standard error | SER est dB | SER val dB | "
                  "RMSE val | BIC | BIC gain on N_eff (N_eff) | matches the physics |",
                  "|---|---|---|---|---|---|---|---|---|"]
        for i, s in enumerate(r["steps"]):
            eff = ("" if s.get("delta_bic_eff") is None else
                   f"{s['delta_bic_eff']:.0f} ({s['n_eff']:.0f})")
            lines.append(f"| {i} | {s['kind'] or 'linear start'} | {_params_text(s)} | "
                         f"{_fmt(s['ser_db'])} | {_fmt(s['validation']['ser_db'])} | "
                         f"{s['validation']['rmse']:.3g} | {s['bic']:.0f} | {eff} | "
                         f"{s['physics'] or ''} |")
        last = r["steps"][-1]
        best = max(range(len(r["steps"])), key=lambda i: r["steps"][i]["validation"]["ser_db"])
        lines += ["", f"Best on the validation record: step {best} "
                  f"({_fmt(r['steps'][best]['validation']['ser_db'])} dB); the last step "
                  f"{_fmt(last['validation']['ser_db'])} dB. Final verdict of the loop: "
                  f"{last['verdict']}", ""]
        if "physics_path" in r:
            lines += _physics_lines(r)
    return "\n".join(lines)


def _physics_lines(r: dict[str, Any]) -> list[str]:
    """The physics path's table, why the loop did not take it, and the published results."""
    out = ["### The known physics, added by hand", "",
           "`diagnose --add " + "`, then `--add ".join(s["kind"] for s in r["physics_path"][1:])
           + "` from the same linear start (every parameter refitted, free initial state); "
           "each step's significance by diagnose's rule (BIC gain over the same-order linear "
           "refit on N_eff).", "",
           "| step | added | parameters +/- standard error | SER est dB | SER val dB | RMSE val | "
           "significant | BIC gain on N_eff (N_eff) |", "|---|---|---|---|---|---|---|---|"]
    for i, s in enumerate(r["physics_path"]):
        eff = ("" if s.get("delta_bic_eff") is None else
               f"{s['delta_bic_eff']:.0f} ({s['n_eff']:.0f})")
        sig = "" if s["significant"] is None else ("yes" if s["significant"] else "no")
        out.append(f"| {i} | {s['kind'] or 'linear start'} | {_params_text(s)} | "
                   f"{_fmt(s['ser_db'])} | {_fmt(s['validation']['ser_db'])} | "
                   f"{s['validation']['rmse']:.3g} | {sig} | {eff} |")
    why = [rj["reason"] for st in r["steps"][1:2] for rj in st["rejected"]
           if rj["kind"] == "sqrt_outflow"]
    out += ["", "Why the loop does not take this path by itself: at the first step "
            f"`sqrt_outflow` was {why[0] if why else 'not reached'}, and "
            f"{r['steps'][1]['kind'] if len(r['steps']) > 1 else 'nothing'} was added instead; "
            "a square-root cascade is not combined with a lag, and the loop then stopped: "
            f"{r['steps'][-1]['verdict']}", "",
           "Published validation results (RMS simulation error on the validation record), as "
           "SER against this record (||y_val|| = "
           f"{r['val_y_rms']:.3f} V, the SER above; and against its standard deviation "
           f"{r['val_y_std']:.3f} V):", "", "| method | RMSE val (V) | SER val dB | "
           "SER on the variance dB |", "|---|---|---|---|"]
    out += [f"| {p['method']} | {p['rmse']:.3g} | {p['ser_db']:.2f} | {p['ser_var_db']:.2f} |"
            for p in r["published"]]
    return out + [""]


def write_realdata(path: str | Path, *, folder: str | Path | None = None,
                   figures: str | Path | None = None) -> Path | None:
    """Run the studies and write ``path`` (Markdown); None, with a warning, without the data."""
    import warnings

    from morbench.core.errors import MorbenchWarning

    if not (Path(folder or data_dir()) / DATASETS["cascaded-tanks"].file).is_file():
        warnings.warn(f"results/realdata.md not written: no real data in {folder or data_dir()}"
                      " (../shared/data beside the repository)", MorbenchWarning, stacklevel=2)
        return None
    res = [run_study(n, folder=folder, plot=figures) for n in ("cascaded-tanks", "robot-arm")]
    p = Path(path)
    p.write_text(markdown(res), encoding="utf-8")
    return p


if __name__ == "__main__":  # python -m morbench.diagnosis.realdata_study OUT.md [FIGURES_DIR]
    import sys

    out_md = write_realdata(sys.argv[1], figures=sys.argv[2] if len(sys.argv) > 2 else None)
    print(out_md)
