"""diagnose --iterate: add the best significant effect, refit everything, rank again, repeat.

The loop (:func:`iterate`)::

    model_0 = the model as given
    step k: diagnose(model_{k-1})  -> candidates ranked by BIC (every parameter refitted jointly:
            linear part, the effects already in, the new one, free initial state)
            the best *significant* candidate (:data:`~morbench.diagnosis.rank.
            SIGNIFICANCE_RULE`, plausible: :func:`~morbench.diagnosis.rank.plausibility`)
            becomes model_k; compare(model_k) scores it (SER overall and per band, against the
            noise ceiling of compare's three levels)
            when only a linear model one order higher beats the best effect (an anonymous
            pole can stand in for two effects at once), that effect is added *tentatively*
            and kept only if the next step finds a significant effect on top of it
    prune:  at the end, every added effect (the last-added too) is dropped in turn and the
            rest refitted; an effect whose removal costs less than 10 in BIC goes (made
            redundant by later ones, or needed only by a wrong one); after a drop every
            remaining effect is tested again, until a pass drops nothing
    again:  when the backward check dropped something and the model is not at the noise
            ceiling, the loop ranks again (forward) without the dropped kinds, then checks
            backward again; at most :data:`MAX_REVISITS` times, so the refits stay bounded
    stop:   nothing significant ("nothing significant"), or the residual at the noise ceiling
            (SER within :data:`AT_CEILING_DB` of it, either side: "at the noise ceiling"; a model
            well above the estimate shows it was no ceiling, and significance alone decides),
            or, with a validation record (``validate=``, ``--validate``), a step whose SER on
            it does not rise ("validation stopped improving": that step is undone), or
            ``max_steps``.

Significance counts the residual's correlation: every BIC difference is taken on the effective
sample size ``N / tau`` of the candidate's residual (:mod:`~morbench.diagnosis.significance`;
``tau`` = 1 on white residuals, where the rule is the plain one).

Long records (more than :data:`~morbench.diagnosis.longrecord.WHOLE_LIMIT` samples): as in
``diagnose``, every step ranks the candidates on the window of
:data:`~morbench.diagnosis.longrecord.RANK_SAMPLES` samples of largest input variance, then
refits the winner on the whole record and scores it there (``long_record`` in the JSON says the
rule and the window; each step's ``ranked_on`` the window's SER and BIC).

JSON of the result (``Iteration``, a dict; ``morbench diagnose --iterate --json``)::

    {"data": {...}, "intersample": "zoh",
     "start": {"model": str, "spec": {...}, "ser_db": float, "bands": [BAND, ...],
               "noise_ceiling_db": float | None},
     "steps": [{"step": 1, "kind": "offset",
                "params": {name: value}, "uncertainty": {name: standard error},
                "evidence": str, "delta_bic": float (vs the step's same-order linear refit),
                "delta_bic_eff": float (the same on n_eff samples: what significance uses),
                "n_eff": float (N / tau of the step's residual), "bic": float, "n_params": int,
                "validation": {"ser_db", "bands", "noise_ceiling_db"} (with validate=),
                "ranked_on": {"samples", "ser_db", "bic"} (long records only),
                "ser_db": float, "bands": [BAND, ...], "noise_ceiling_db": float | None,
                "model": str, "spec": {...} (accepted by --model),
                "rejected": [{"kind": str, "reason": str}, ...],
                "tentative": str (only on a step added although a linear model one order
                higher fit better: why, and which next step confirmed it)}, ...],
     "stopped": "nothing significant" | "at the noise ceiling" | "validation stopped improving"
                | "max_steps",
     "validation": {"source", "n_samples", "rule", "undone": {step, kind, params, ser_db,
                    validation_ser_db} (the step that did not raise it)} (with validate=),
     "long_record": {"rule", "rank_samples", "window": {start, stop, t}} (long records),
     "stop_reason": str (a sentence), "advice": str | None (e.g. a refit command),
     "pruned": [{"kind", "kept": bool, "reason", "cost" (the BIC rise without it, on n_eff),
                 "round" (1, then 2.. after ranking again)}]
               (the backward check: each added effect dropped in turn, the rest refitted; it
               goes when that costs < 10 in BIC),
     "final": {model, spec, ser_db, bands, noise_ceiling_db} (only when something was pruned),
     "model": {...} (the final spec), "saved": path (with save=)}

    BAND = {"band": [w1, w2], "ser_db": float | None, "noise_ceiling_db": float | None}
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from morbench.core.errors import MorbenchError
from morbench.core.paths import atomic_write_text

from ._threads import single_threaded_blas
from .compare import check_intersample, compare, parse_bands
from .data import Data, load_csv
from .effects import CATALOGUE
from .longrecord import ranking_window, window_of
from .model import Model, load_model, require_stable
from .rank import check_kinds, decide_hold, diagnose_under
from .refit import existing_starts, refit_under

__all__ = ["AT_CEILING_DB", "MAX_REVISITS", "Iteration", "iterate"]

#: the residual is "noise" when the SER is within this many dB of the noise ceiling
AT_CEILING_DB = 0.5


class Iteration(dict):
    """The iterate result: a dict (JSON form); ``.models`` the model after each step (0: given),
    ``.compares`` their compare results, ``.diagnoses`` each step's diagnosis."""

    models: list[Model]
    compares: list[Any]
    diagnoses: list[Any]


def _bands(summary: dict[str, Any]) -> list[dict[str, Any]]:
    return [{"band": b["band"], "ser_db": b["ser_db"],
             "noise_ceiling_db": b.get("noise_ceiling_db")} for b in summary["bands"]]


def _at_ceiling(summary: dict[str, Any]) -> bool:
    """SER within :data:`AT_CEILING_DB` of the noise ceiling, on either side.

    A model well *above* the ceiling (more than ``AT_CEILING_DB``) shows that the estimate was
    not a ceiling for this record (the noise estimate of :func:`~morbench.diagnosis.compare.
    noise_floor` counted structure the model has as noise: a lower bound, as for a
    nonlinearity the NFIR basis cannot follow); the loop then goes on by significance alone
    instead of calling the residual noise.  On synthetic records the estimate is within 0.1
    dB of the true ceiling (``docs/noise-ceiling.md``; before the SER's reference and the FIR's
    degrees of freedom were fixed it read 4.6 dB under the true model on the delay + offset
    record).
    """
    c = summary.get("noise_ceiling_db")
    return c is not None and summary["ser_db"] is not None and \
        abs(summary["ser_db"] - c) <= AT_CEILING_DB


#: the backward check re-runs (forward ranking again, then the backward check) at most this
#: many times after a drop, so the number of refits stays bounded
MAX_REVISITS = 2


def _prune(model: Model, steps: list[dict[str, Any]], last_fit, data, u, y, dt, hold: str,
           max_nfev: int) -> tuple[Model, list[dict[str, Any]], Any]:
    """Backward check of the final model: an effect added early may be made redundant by those
    added after it (a static map standing in for an asymmetric spring and an offset), and an
    effect added while a wrong one was present may be needed only by that wrong one (a
    near-identity Hammerstein map beside a sensor lag that stands in for an actuator lag).

    Every added effect still in the model is tested, the last-added too, last added first: it is
    dropped and everything else refitted; when that costs less than the significance margin in
    BIC (on the effective sample size of the current model's residual,
    :mod:`~morbench.diagnosis.significance`) the effect goes and the model without it is the
    current one.  After a drop every remaining effect is tested again on the smaller model
    (last added first) until each has been kept on the current model; at most
    ``n (n + 1) / 2`` refits for ``n`` added effects.  ``last_fit``
    is the last step's joint fit.  Returns the model, one record per test (``kind``, ``kept``,
    ``reason``, ``cost``: the BIC rise without it) and the current fit."""
    from .oefit import fit
    from .rank import SIGNIFICANT_DBIC
    from .significance import effective_dbic, effective_samples

    added = list(dict.fromkeys(s["kind"] for s in steps))
    if len([k for k in added if k in model.kinds]) < 2:
        return model, [], last_fit

    def refit(m: Model, kinds: list[str]):
        st = {k: v for k, v in existing_starts(m).items() if k in kinds}
        if any(CATALOGUE[k].place == "restoring" for k in kinds):
            st["x0"] = (float(y[0]), float((y[1] - y[0]) / dt))
        base = m.with_effects([e for e in m.effects if e.kind in kinds])
        return fit(u, y, dt, base, kinds, starts=[st], max_nfev=max_nfev, label="prune",
                   hold=hold)

    pruned: list[dict[str, Any]] = []
    cur_model, cur = model, last_fit
    tested: set[str] = set()  # kept on the current model (emptied by every drop)
    while True:
        todo = [k for k in reversed(added) if k in cur_model.kinds and k not in tested]
        if not todo:
            break
        kind = todo[0]
        tested.add(kind)
        keep = [k for k in cur_model.kinds if k != kind]
        try:
            without = refit(cur_model, keep)
        except Exception as e:  # a refit that fails keeps the effect
            pruned.append({"kind": kind, "kept": True,
                           "reason": f"kept: the refit without it failed: {e}"})
            continue
        n_eff = effective_samples(cur.residual)
        cost = effective_dbic(without.rss, without.n_params, cur.rss, cur.n_params, n_eff)
        if cost < SIGNIFICANT_DBIC:
            pruned.append({"kind": kind, "kept": False, "cost": cost, "reason": (
                f"dropped: without it, the other effects refitted, the BIC rises only by "
                f"{cost:.1f} on {n_eff:.0f} effective samples (less than "
                f"{SIGNIFICANT_DBIC:g}); the other effects explain what it did"
                + (f"; {', '.join(sorted(tested - {kind}))} tested again without it"
                   if tested - {kind} else ""))})
            cur_model, cur = without.model, without
            tested = set()
        else:
            pruned.append({"kind": kind, "kept": True, "cost": cost,
                           "reason": f"kept: without it the BIC rises by {cost:.0f}"})
    if any(not p["kept"] for p in pruned):
        cur_model.label = "final (pruned)"
    return cur_model, pruned, cur


def _order_blocks(d: dict[str, Any]) -> bool:
    """True when the one-order-higher linear refit is what makes the effects not significant
    (it beats the same-order refit on the effective sample size of its residual)."""
    from .rank import order_up_wins

    return order_up_wins(d.fits["linear_refit"], d.fits.get("order_plus_one"))


def _validation_data(validate: Data | str | Path | None, data: Data) -> Data | None:
    """The validation record (a path or Data), checked against the estimation record."""
    if validate is None:
        return None
    val = load_csv(validate) if isinstance(validate, str | Path) else validate
    if val.ninputs != data.ninputs or val.noutputs != data.noutputs:
        raise MorbenchError(
            f"--validate: the validation record has {val.ninputs} input(s) and "
            f"{val.noutputs} output(s), the estimation record {data.ninputs} and "
            f"{data.noutputs}; give a record with the same columns")
    if not math.isclose(val.dt, data.dt, rel_tol=1e-6):
        raise MorbenchError(f"--validate: sampling interval {val.dt:g}, the estimation "
                            f"record's is {data.dt:g}; give a record sampled the same way")
    val.siso("--validate")
    return val


def _score(val: Data, model: Model, blist, windows: int, hold: str) -> dict[str, Any]:
    """A model scored on the validation record (free initial state, the loop's hold)."""
    c = compare(val, model, bands=blist, windows=min(windows, max(1, val.n // 8)),
                intersample=hold)
    s = c.summary
    return {"ser_db": s["ser_db"], "bands": _bands(s), "noise_ceiling_db": s["noise_ceiling_db"]}


def iterate(
    data: Data | str | Path,
    model: Any,
    *,
    kinds: list[str] | None = None,
    bands: str | None = None,
    windows: int = 4,
    max_steps: int = 6,
    save: str | Path | None = None,
    intersample: str | None = None,
    max_nfev: int = 120,
    validate: Data | str | Path | None = None,
    rank_samples: int | None = None,
    whole_limit: int | None = None,
) -> Iteration:
    """Run the modelling loop until what is left is noise (see the module docstring).

    Parameters
    ----------
    data, model : the measurements and the model to start from (any ``--model`` form; it may
        already hold effects).
    kinds : the catalogue to draw from (default: every registered effect).
    bands : bands of every per-band table (default: octaves over the excited range).
    max_steps : at most this many effects are added.
    save : write the final model's spec (accepted by ``--model``) to this JSON file.
    intersample : ``"zoh"``, ``"foh"``, ``"auto"`` or None (the data's own); the hold is chosen
        once, on the model as given, and kept for every step.
    validate : a validation record (path or Data, the same columns): every step is scored on
        it (free initial state) and the loop stops, undoing the step, when its SER there does
        not rise (``stopped = "validation stopped improving"``).
    rank_samples, whole_limit : the long-record rule of :mod:`~morbench.diagnosis.longrecord`
        (defaults :data:`~.longrecord.RANK_SAMPLES`, :data:`~.longrecord.WHOLE_LIMIT`): on a
        record longer than ``whole_limit`` every step ranks on the ``rank_samples`` window of
        largest input variance and refits and scores the winner on the whole record.

    Returns
    -------
    Iteration
        The JSON-able dict described in the module docstring.
    """
    if isinstance(data, str | Path):
        data = load_csv(data)
    given = load_model(model)
    require_stable(given, "diagnose")
    if not given.siso:
        raise MorbenchError("diagnose needs a SISO model; give num/den or a one-input state space")
    u, y = data.siso("diagnose")
    dt = data.dt
    blist = parse_bands(bands, data.u, dt)
    screen = kinds is None  # the default catalogue is screened, named kinds are fitted
    kinds = check_kinds(kinds)
    _check_steps_and_save(max_steps, save)
    val = _validation_data(validate, data)
    req = check_intersample(data.intersample if intersample is None else intersample)
    window = ranking_window(data, rank_samples, whole_limit)
    rank = data if window is None else window_of(data, window)
    ru, ry = rank.siso("diagnose")
    loop = _Loop(data, u, y, (rank, ru, ry, window), blist, kinds, windows, max_nfev, screen, val)
    with single_threaded_blas():
        hold = decide_hold(rank, given, max_nfev)[0] if req == "auto" else req
        loop.start(given, hold, max_steps)
        loop.run(max_steps)
        loop.finish(save)
    return loop.out


class _Loop:
    """One :func:`iterate` run: the record, the window it ranks on, the steps so far, and why
    it stopped (``stopped``, ``reason``, ``advice``); :meth:`run` is the module docstring's
    loop, :meth:`step` one ranking and addition, :meth:`backward` the backward check."""

    def __init__(self, data: Data, u, y, ranked, blist, kinds: list[str], windows: int,
                 max_nfev: int, screen: bool, val: Data | None) -> None:
        self.data, self.u, self.y, self.dt = data, u, y, data.dt
        self.rank, self.ru, self.ry, self.window = ranked
        self.blist, self.kinds, self.windows = blist, kinds, windows
        self.max_nfev, self.screen, self.val = max_nfev, screen, val
        self.out = Iteration()
        self.steps: list[dict[str, Any]] = []
        self.pruned: list[dict[str, Any]] = []
        self.banned: set[str] = set()  # kinds the backward check dropped: not offered again
        self.notes: list[str] = []
        #: (model before, verdict, advice, fit) of a tentative step
        self.pending: tuple[Model, str, Any, Any] | None = None
        self.ceiling: str | None = None
        self.advice: Any = None
        self.final_cmp: tuple[Model, Any] | None = None

    def compare(self, model: Model):
        return compare(self.data, model, bands=self.blist, windows=self.windows,
                       intersample=self.hold)

    def score(self, model: Model) -> dict[str, Any]:
        return _score(self.val, model, self.blist, self.windows, self.hold)

    def start(self, given: Model, hold: str, max_steps: int) -> None:
        """The model as given, compared (and scored on the validation record)."""
        self.hold = hold
        out, data = self.out, self.data
        start = self.compare(given)
        out.models, out.compares, out.diagnoses = [given], [start], []
        s0 = start.summary
        out["data"] = {"source": data.source, "n_samples": data.n, "dt": self.dt}
        out["intersample"] = hold
        if self.window is not None:
            out["long_record"] = _long_record(data, self.window)
            out["data"]["n_samples_ranked"] = self.window[1] - self.window[0]
        out["start"] = {"model": given.describe(), "spec": given.to_spec(),
                        "ser_db": s0["ser_db"], "bands": _bands(s0),
                        "noise_ceiling_db": s0.get("noise_ceiling_db")}
        self.best_val = -math.inf
        if self.val is not None:
            v0 = self.score(given)
            out["start"]["validation"] = v0
            self.best_val = v0["ser_db"]
            out["validation"] = {"source": self.val.source, "n_samples": self.val.n, "rule": (
                "every step is scored on the validation record (free initial state); the loop "
                "stops, undoing the step, when the validation SER does not rise")}
        self.current, self.last_fit = given, None
        self.stopped, self.reason = "max_steps", f"{max_steps} effects added (max_steps)"

    def run(self, max_steps: int) -> None:
        """Steps until one stops the loop, then the backward check; after a drop, again."""
        k0, budget = 1, max_steps
        for revisit in range(MAX_REVISITS + 1):
            self.pending, n_before, self.ceiling = None, len(self.steps), None
            for k in range(k0, k0 + max(0, budget)):
                if self.step(k):
                    break
            if revisit and len(self.steps) == n_before:  # nothing new: the last check stands
                break
            if not self.backward(revisit):
                break
            k0 = self.steps[-1]["step"] + 1
            budget = max_steps - sum(1 for s in self.steps if s["kind"] in self.current.kinds)
            if self.val is not None:
                self.best_val = self.score(self.current)["ser_db"]
            self.stopped = "max_steps"
            self.reason = f"{max_steps} effects in the model (max_steps)"
        if self.notes:
            self.reason = "; ".join(self.notes) + "; then " + self.reason

    def backward(self, revisit: int) -> bool:
        """The backward check (:func:`_prune`); True where it dropped an effect and the loop
        ranks again without it."""
        self.current, pr, self.last_fit = _prune(self.current, self.steps, self.last_fit,
                                                 self.data, self.u, self.y, self.dt, self.hold,
                                                 self.max_nfev)
        self.pruned += [{**p, "round": revisit + 1} for p in pr]
        drops = [p["kind"] for p in pr if not p["kept"]]
        if not drops:
            return False
        self.banned.update(drops)
        self.final_cmp = (self.current, self.compare(self.current))
        if _at_ceiling(self.final_cmp[1].summary) or revisit == MAX_REVISITS or \
                self.stopped == "validation stopped improving":
            return False
        # the backward check dropped an effect: what it stood in for may now be found
        self.notes.append(f"the backward check dropped {', '.join(drops)} after step "
                          f"{self.steps[-1]['step']}; the loop ranked again without "
                          f"{'it' if len(drops) == 1 else 'them'}")
        return True

    def step(self, k: int) -> bool:
        """Step ``k``: rank the candidates on the current model, add the best significant one;
        True where the loop stops."""
        current = self.current
        d = diagnose_under(self.hold, self.rank, current, self.ru, self.ry, self.dt, self.blist,
                            [kk for kk in self.kinds
                             if kk not in current.kinds and kk not in self.banned],
                            [], self.windows, None, None, self.max_nfev, self.screen)
        self.out.diagnoses.append(d)
        sig = [c for c in d["candidates"] if c.get("applicable") and c["significant"]]
        chosen = self.choose(k, d, sig)
        if chosen is None:
            return True
        sig, tentative, confirms = chosen
        return self.add(k, d, sig[0], tentative, confirms)

    def undo_pending(self) -> dict[str, Any]:
        """Undo the tentative step (its record, model and compare); returns its record."""
        undone = self.steps.pop()
        self.out.models.pop()
        self.out.compares.pop()
        self.current, self.last_fit = self.pending[0], self.pending[3]
        return undone

    def choose(self, k: int, d, sig: list[dict[str, Any]]):
        """(the candidates to add, tentative, confirms the tentative step before), or None
        where step ``k`` stops the loop (``stopped``, ``reason`` and ``advice`` say why)."""
        tentative = confirms = False
        if self.ceiling is not None:  # the step before reached the estimated ceiling
            if not sig:
                self.stopped, self.reason = "at the noise ceiling", self.ceiling + (
                    f"; step {k} confirms it: no effect is significant on top")
                return None
            self.notes.append(
                f"{self.ceiling}, but step {k} still finds {sig[0]['kind']} significant "
                "(the estimate was no ceiling: the NFIR basis of the noise floor "
                "does not follow every nonlinearity), so the loop went on")
            self.ceiling = None
        if not sig and self.pending is not None:  # the tentative step is not confirmed: undo it
            undone = self.undo_pending()
            self.stopped = "nothing significant"
            self.reason = (f"step {k}: nothing significant after the tentative "
                           f"+{undone['kind']}, which is undone; {self.pending[1]}")
            self.advice = self.pending[2]
            return None
        if not sig:
            ok = [c for c in d["candidates"]
                  if c.get("applicable") and c["delta_bic_eff"] >= 10]
            if not ok or not _order_blocks(d):
                self.stopped = "nothing significant"
                self.reason = f"step {k}: no effect meets the significance rule: {d['verdict']}"
                self.advice = d.get("advice")
                return None
            # a linear model one order higher beats every effect: that extra pole may be
            # standing in for two effects at once; add the best effect tentatively and keep
            # it only if the next step finds a significant effect on top of it
            sig, tentative = ok, True
        elif self.pending is not None:
            confirms = True
        return sig, tentative, confirms

    def add(self, k: int, d, best: dict[str, Any], tentative: bool, confirms: bool) -> bool:
        """Step ``k`` adds ``best`` (refitted on the whole of a long record); True where the
        validation record undoes it and the loop stops."""
        best_fit = d.fits[best["kind"]]
        if self.window is not None:  # the winner refitted on the whole record
            best_fit = refit_under(best_fit, self.u, self.y, self.dt, self.hold, self.max_nfev)
        new = best_fit.model
        new.label = f"step {k}: +{best['kind']}"
        cmp_new = self.compare(new)
        s = cmp_new.summary
        rejected = _rejected(d["candidates"], best, self.ry.size)
        step = _step(k, best, best_fit, d, new, s, rejected, self.window, self.ry.size)
        if self.val is not None and self.validation_stops(k, best, new, step, s):
            return True
        if confirms:
            self.steps[-1]["tentative"] = f"confirmed by step {k} (+{best['kind']})"
            self.pending = None
        self.steps.append(step)
        if tentative:
            self.steps[-1]["tentative"] = (
                "added although a linear model one order higher fits better (BIC "
                f"{d['linear_refit']['order_plus_one']['bic'] - best['bic']:.0f} against "
                "it); kept only if the next step finds a significant effect")
            self.pending = (self.current, d["verdict"], d.get("advice"), self.last_fit)
        self.out.models.append(new)
        self.out.compares.append(cmp_new)
        self.current, self.last_fit = new, best_fit
        if _at_ceiling(s) and not tentative:
            self.stopped = "at the noise ceiling"
            self.reason = (f"step {k}: SER {s['ser_db']:.2f} dB is within {AT_CEILING_DB:g} dB "
                           f"of the noise ceiling {s['noise_ceiling_db']:.2f} dB: what is left "
                           "is noise")
            self.ceiling = self.reason  # confirmed by one more ranking (nothing significant)
        return False

    def validation_stops(self, k: int, best: dict[str, Any], new: Model,
                         step: dict[str, Any], s: dict[str, Any]) -> bool:
        """Score step ``k``'s model on the validation record; True (the step undone, and the
        tentative step it would have confirmed) where the SER there does not rise."""
        vs = self.score(new)
        step["validation"] = vs
        if not vs["ser_db"] > self.best_val:
            self.out["validation"]["undone"] = {
                "step": k, "kind": best["kind"], "params": step["params"],
                "ser_db": s["ser_db"], "validation_ser_db": vs["ser_db"]}
            self.stopped = "validation stopped improving"
            self.reason = (f"step {k}: +{best['kind']} raises the estimation SER to "
                           f"{s['ser_db']:.2f} dB but the validation SER "
                           f"{vs['ser_db']:.2f} dB does not rise above {self.best_val:.2f} dB: "
                           "the step is undone")
            if self.pending is not None:  # the tentative step it would have confirmed
                undone = self.undo_pending()
                self.reason += f", and so is the unconfirmed tentative +{undone['kind']}"
            return True
        self.best_val = vs["ser_db"]
        return False

    def finish(self, save: str | Path | None) -> None:
        """The result's closing entries: the final model (after a drop), the steps, why the
        loop stopped; the model saved."""
        out = self.out
        if any(not p["kept"] for p in self.pruned):
            _final(out, self.current, self.final_cmp, self.data, self.blist, self.windows,
                   self.hold, self.val)
        out["pruned"] = self.pruned
        out["steps"] = self.steps
        out["stopped"] = self.stopped
        out["stop_reason"] = self.reason
        out["advice"] = self.advice
        out["model"] = self.current.to_spec()
        if save is not None:
            # atomic: a failed write leaves no half-written file, and names --save
            out["saved"] = str(atomic_write_text(save, json.dumps(self.current.to_spec(),
                                                                  indent=2) + "\n",
                                                 option="--save"))


def _check_steps_and_save(max_steps: Any, save: str | Path | None) -> None:
    """A positive whole ``max_steps``; a ``save`` path in a folder that exists."""
    if not isinstance(max_steps, int) or max_steps < 1:
        raise MorbenchError(f"max_steps must be a positive integer, got {max_steps!r}")
    if save is not None:
        p = Path(save)
        if p.parent and not p.parent.exists():
            raise MorbenchError(f"--save: folder '{p.parent}' does not exist; create it first")


def _long_record(data: Data, window: tuple[int, int]) -> dict[str, Any]:
    """The ``long_record`` block: the rule and the window every step ranks on."""
    i0, i1 = window
    return {
        "rule": (f"long record: {data.n:,} samples; every step ranks the candidates on "
                 f"samples {i0:,}..{i1 - 1:,} ({i1 - i0:,} samples: the window of "
                 "largest input variance) and refits and scores the winner on the "
                 "whole record"),
        "rank_samples": i1 - i0, "window": {"start": i0, "stop": i1,
                                            "t": [float(data.t[i0]),
                                                  float(data.t[i1 - 1])]}}


def _rejected(cands: list[dict[str, Any]], best: dict[str, Any],
              n_ranked: int) -> list[dict[str, str]]:
    """Why each candidate but the step's ``best`` was not added (``n_ranked`` samples ranked)."""
    rejected = []
    for c in cands:
        if c is best:
            continue
        if c.get("screened"):
            why = c["reason"]
        elif not c.get("applicable"):
            why = f"not applicable: {c['reason']}"
        elif c["significant"]:
            why = (f"significant but weaker (BIC {c['bic'] - best['bic']:.0f} above "
                   f"{best['kind']})")
        elif c.get("not_significant"):
            why = c["not_significant"]
        elif c["delta_bic_eff"] >= 10:
            why = (f"not significant: BIC {c['delta_bic_eff']:.1f} below the linear "
                   f"refit on {c['n_eff']:.0f} effective samples, but a linear model "
                   "one order higher fits better")
        else:
            why = (f"not significant: BIC only {c['delta_bic_eff']:.1f} below the "
                   f"linear refit on {c['n_eff']:.0f} effective samples of {n_ranked} "
                   f"(plain BIC {c['delta_bic']:.1f}; the rule asks for 10)")
        rejected.append({"kind": c["kind"], "reason": why})
    return rejected


def _step(k: int, best: dict[str, Any], best_fit, d, new: Model, s: dict[str, Any],
          rejected: list[dict[str, str]], window, n_ranked: int) -> dict[str, Any]:
    """The record of step ``k``: the effect ``best`` added (fit ``best_fit``, model ``new``,
    its compare summary ``s``), from the ranking ``d``; on a long record also what the window
    ranked."""
    eff = new.effect(best["kind"])
    step = {
        "step": k, "kind": best["kind"],
        "params": best["params"] if window is None else eff.reported(new),
        "uncertainty": best["uncertainty"] if window is None else {
            kk.split(".", 1)[1]: v for kk, v in best_fit.uncertainty.items()
            if kk.startswith(best["kind"] + ".")},
        "evidence": best["evidence"],
        "delta_bic": best["delta_bic"], "bic": best["bic"],
        "delta_bic_eff": best["delta_bic_eff"], "n_eff": best["n_eff"],
        "n_params": int(d.fits[best["kind"]].n_params),
        "ser_db": s["ser_db"], "bands": _bands(s),
        "noise_ceiling_db": s.get("noise_ceiling_db"),
        "model": new.describe(), "spec": new.to_spec(), "rejected": rejected,
    }
    if window is not None:
        step["ranked_on"] = {"samples": n_ranked, "ser_db": best["ser_db"],
                             "bic": best["bic"]}
        step["bic"] = best_fit.bic
    return step


def _final(out: Iteration, current: Model, final_cmp, data: Data, blist, windows: int,
           hold: str, val: Data | None) -> None:
    """After the backward check dropped an effect: the model it left, compared (``final``)."""
    if out.models[-1] is not current:
        if final_cmp is None or final_cmp[0] is not current:
            final_cmp = (current, compare(data, current, bands=blist, windows=windows,
                                          intersample=hold))
        out.models.append(current)
        out.compares.append(final_cmp[1])
    fs = out.compares[-1].summary
    out["final"] = {"model": current.describe(), "spec": current.to_spec(),
                    "ser_db": fs["ser_db"], "bands": _bands(fs),
                    "noise_ceiling_db": fs.get("noise_ceiling_db")}
    if val is not None:
        out["final"]["validation"] = _score(val, current, blist, windows, hold)


def steps_table(res: dict[str, Any]) -> list[dict[str, Any]]:
    """One row per step (0: the model as given): kind, SER, noise ceiling, gap to it."""
    rows = [{"step": 0, "kind": "(as given)", "ser_db": res["start"]["ser_db"],
             "noise_ceiling_db": res["start"]["noise_ceiling_db"]}]
    rows += [{"step": s["step"], "kind": s["kind"], "ser_db": s["ser_db"],
              "noise_ceiling_db": s["noise_ceiling_db"]} for s in res["steps"]]
    for r in rows:
        c, v = r["noise_ceiling_db"], r["ser_db"]
        r["gap_db"] = None if c is None or v is None or not math.isfinite(v) else c - v
    return rows
