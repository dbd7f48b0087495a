"""The ranking step of diagnose: which physical effect is missing, and the add step that
puts it in (:func:`diagnose_under`; the front end is :func:`morbench.diagnosis.diagnose.diagnose`).

1. ``baseline`` — :func:`compare` of the model as given.
2. ``linear_refit`` — the same structure refitted by output error, and one order higher.  An
   effect only counts if it beats these.
3. ``candidates`` — every catalogue effect fitted as an augmentation of the model (model
   parameters free too, effect parameters started from the evidence), ranked by BIC,
   ``N ln(RSS/N) + k ln N`` with k counting every estimated number (denominator, numerator,
   initial-state and effect parameters).
4. ``significant``: BIC at least 10 below the same-order linear refit ("very strong" evidence on
   Kass & Raftery's scale; for one extra parameter a likelihood-ratio statistic above
   10 + ln N, p < 1e-4 at N = 4000) *and* below the one-order-higher refit.  On clean data this
   flags nothing (tested on the clean demo and on noise-only perturbations).
"""

from __future__ import annotations

import json
import math
import warnings
from pathlib import Path
from typing import Any

import numpy as np
from scipy import signal

from morbench.core.errors import MorbenchError, MorbenchWarning
from morbench.core.hold import judge_hold
from morbench.core.paths import atomic_write_text
from morbench.core.score import ser_db

from .compare import (
    CompareResult,
    choose_hold,
    compare,
    excited_range,
    welch_nperseg,
)
from .data import Data
from .effects import CATALOGUE
from .model import Model
from .oefit import FitResult, fit
from .refit import band_sers, existing_starts, merge_starts
from .significance import effective_dbic, effective_samples

__all__ = ["SIGNIFICANT_DBIC", "Diagnosis", "add_warning", "beats_linear", "best_fit", "check_adds",
           "check_kinds",
           "decide_hold", "plausibility", "prefer_nested", "refit_command",
           "diagnose_under", "order_up_wins"]

SIGNIFICANT_DBIC = 10.0
SIGNIFICANCE_RULE = (
    "BIC at least 10 below the same-order linear output-error refit, and either below the "
    "one-order-higher refit or, with fewer parameters than it, fitting as well as it "
    "(N ln(RSS_effect/RSS_higher) < 10: a physical extra pole is preferred to an anonymous one); "
    "every BIC difference on the effective sample size N_eff = N / tau of the effect's residual "
    "(tau its integrated autocorrelation time, 1 for a white residual: "
    "morbench.diagnosis.significance)"
)


def _rss_k(f: FitResult | dict) -> tuple[float, int]:
    return (f.rss, f.n_params) if isinstance(f, FitResult) else (f["rss"], f["n_params"])


def beats_linear(res_rss: float, res_k: int, refit: FitResult | dict,
                 up: FitResult | dict | None, n_eff: float) -> bool:
    """:data:`SIGNIFICANCE_RULE` for one fit (``res_rss``, ``res_k``) against the two linear
    refits, on ``n_eff`` effective samples (:func:`~morbench.diagnosis.significance.
    effective_samples` of the fit's residual; ``N`` for white residuals)."""
    if effective_dbic(*_rss_k(refit), res_rss, res_k, n_eff) < SIGNIFICANT_DBIC:
        return False
    if up is None:
        return True
    up_rss, up_k = _rss_k(up)
    if effective_dbic(up_rss, up_k, res_rss, res_k, n_eff) > 0:
        return True
    return res_k < up_k and n_eff * math.log(max(res_rss, 1e-300) / max(up_rss, 1e-300)) \
        < SIGNIFICANT_DBIC


def order_up_wins(refit: FitResult | dict, up: FitResult | dict | None) -> bool:
    """The one-order-higher linear refit beats the same-order one by the significance margin,
    on the effective sample size of its residual."""
    if up is None:
        return False
    n_eff = effective_samples(up.residual) if isinstance(up, FitResult) else up["n_eff"]
    return effective_dbic(*_rss_k(refit), *_rss_k(up), n_eff) >= SIGNIFICANT_DBIC


def _fmt(v: float) -> str:
    return f"{v:.3g}"


class _Evidence:
    """What the linear refit's residual says about each effect (sentences and starting values)."""

    def __init__(self, u, y, dt, given: Model, refit: FitResult, compare_given: CompareResult,
                 hold: str = "zoh"):
        self.u, self.y, self.dt = u, y, dt
        self.hold = hold
        self.N = y.size
        self.refit = refit
        self.e = refit.residual
        self.umax = float(np.max(np.abs(u)))
        self.w_lo, self.w_hi = excited_range(u, dt)
        nper = welch_nperseg(self.N)
        f, Pyu = signal.csd(u, y, fs=1 / dt, nperseg=nper)  # E[conj(U) Y]
        _, Puu = signal.welch(u, fs=1 / dt, nperseg=nper)
        _, Pyy = signal.welch(y, fs=1 / dt, nperseg=nper)
        w = 2 * math.pi * f
        coh = np.abs(Pyu) ** 2 / np.maximum(Puu * Pyy, 1e-300)
        ok = (w >= self.w_lo) & (w <= self.w_hi) & (coh > 0.5) & (w > 0)
        self.w = w[ok]
        self.ratio = np.array([])
        if ok.sum() >= 3:
            Gh = Pyu[ok] / Puu[ok]
            G = np.asarray(given.linear_system()(1j * self.w)).reshape(-1)
            self.ratio = Gh / G
        self.spec = compare_given.spectra
        self.e_given = compare_given.residual[:, 0]
        lin = refit.model.with_effects([])
        self.lin = lin
        self.model = given
        #: the effect classes whose signatures a screened effect is weighed against
        self.rivals: list[Any] = []
        self._q: np.ndarray | None = None
        self._sig: dict[str, float | None] = {}

    def filt(self, s: np.ndarray) -> np.ndarray:
        return self.lin.simulate(s, self.dt, self.hold)[0][:, 0]

    def corr(self, z: np.ndarray) -> tuple[float, float]:
        z = z - z.mean()
        e = self.e - self.e.mean()
        nz = float(np.linalg.norm(z))
        if nz == 0:
            return 0.0, 0.0
        r = float(z @ e) / (nz * float(np.linalg.norm(e)))
        return r, float(z @ e) / nz**2

    @property
    def welch_n(self) -> int:
        return welch_nperseg(self.N)

    def static_scan(self, f, grid, label):
        """The grid value of a static input map whose departure from u, filtered by the linear
        model, correlates best with the residual (text and value)."""
        best = None
        for g in grid:
            z = self.filt(f(g) - self.u)
            r, _ = self.corr(z)
            if best is None or abs(r) > abs(best[1]):
                best = (g, r)
        r3, _ = self.corr(self.filt(self.u**3))
        text = (f"residual correlates with the filtered {label} (r = {best[1]:.2f} at "
                f"{_fmt(best[0])}) and with u^3 (r = {r3:.2f})")
        return text, best[0]


    # --- the screens of the default ranking ----------------------------------------------
    def linear_directions(self) -> np.ndarray:
        """Orthonormal columns of what a linear misfit leaves in the residual: a constant (an
        offset), the refit's output (a gain) and its first two derivatives (a delay, a lag)."""
        if self._q is None:
            yh = self.y - self.e
            d1 = np.gradient(yh, self.dt)
            B = np.column_stack([np.ones(self.N), yh, d1, np.gradient(d1, self.dt)])
            self._q = np.linalg.qr(B / np.maximum(np.linalg.norm(B, axis=0), 1e-300))[0]
        return self._q

    def r2(self, cols: np.ndarray, partial: bool = True) -> float:
        """R^2 of the residual regressed on ``cols`` (N x p); ``partial``: both cleared of
        :meth:`linear_directions` first (what only a nonlinearity explains)."""
        Z = np.asarray(cols, dtype=float).reshape(self.N, -1)
        e = self.e - self.e.mean()
        if partial:
            Q = self.linear_directions()
            Z = Z - Q @ (Q.T @ Z)
            e = self.e - Q @ (Q.T @ self.e)
        ee = float(e @ e)
        if ee == 0 or not np.all(np.isfinite(Z)) or not np.any(Z):
            return 0.0
        Z = Z / np.maximum(np.linalg.norm(Z, axis=0), 1e-300)
        r = e - Z @ np.linalg.lstsq(Z, e, rcond=None)[0]
        return float(min(1.0, max(0.0, 1.0 - float(r @ r) / ee)))

    @property
    def r2_floor(self) -> float:
        """The least R^2 a signature must reach to count (:data:`SCREEN_R2`, or
        :data:`SCREEN_R2_SAMPLES` / N on a short record: p columns on pure noise reach ~p/N)."""
        return max(SCREEN_R2, SCREEN_R2_SAMPLES / self.N)

    def signature_r2(self, cls: Any) -> float | None:
        """The partial R^2 of an effect class's :meth:`~morbench.diagnosis.effects.Effect.
        signature` (cached per kind), or None when it has none."""
        if cls.kind not in self._sig:
            z = cls.signature(self)
            self._sig[cls.kind] = None if z is None else self.r2(z)
        return self._sig[cls.kind]

    def points_to(self, cls: Any) -> str | None:
        """The usual screen: None when ``cls``'s signature explains at least :meth:`r2_floor`
        of the residual beyond the linear directions and at least :data:`SCREEN_SHARE` of what
        the best rival's signature explains; else why not."""
        mine = self.signature_r2(cls)
        if mine is None:
            return None
        floor = self.r2_floor
        if mine < floor:
            return (f"not tried: its signature explains {100 * mine:.2f} % of the residual beyond "
                    f"the linear directions (the screen asks {100 * floor:.2f} %)")
        rivals = [(self.signature_r2(c), c.kind) for c in self.rivals if c is not cls]
        best, kind = max(((v, k) for v, k in rivals if v is not None), default=(0.0, ""))
        if mine < SCREEN_SHARE * best:
            return (f"not tried: the residual points elsewhere (the signature of {kind} explains "
                    f"{100 * best:.1f} % of it beyond the linear directions, this one's "
                    f"{100 * mine:.1f} %)")
        return None

    def lag_like(self, what: str) -> str | None:
        """The screen of a lag around a nonlinearity: None when the residual correlates with
        the refit output's derivatives (R^2 at least :meth:`r2_floor`); else why not."""
        yh = self.y - self.e
        d1 = np.gradient(yh, self.dt)
        r2 = self.r2(np.column_stack([d1, np.gradient(d1, self.dt)]), partial=False)
        if r2 < self.r2_floor:
            return (f"not tried: the residual does not follow the output's derivatives as a "
                    f"missing {what} would (R^2 = {r2:.4f}, the screen asks "
                    f"{self.r2_floor:.4f})")
        return None


Evidence = _Evidence  # the public name effects see (their ``evidence(ev)``)

#: screens of the default ranking (:meth:`Evidence.points_to`): the least partial R^2 of an
#: effect's signature, the same in samples over N, and its least share of the best rival's
SCREEN_R2 = 0.002
SCREEN_R2_SAMPLES = 20.0
SCREEN_SHARE = 0.5


def _applicable(kind: str, model: Model) -> str | None:
    """The effect class's applicability rule on ``model`` (None: it applies), and whether the
    model's effects accept it beside them (:meth:`~morbench.diagnosis.effects.Effect.accepts`)."""
    why = CATALOGUE[kind].applies(model)
    for e in model.effects if why is None else ():
        refused = type(e).accepts(kind)
        if refused is not None:
            return f"{refused} ({e.kind})"
    return why


def _fit_summary(res: FitResult, y, dt, bands, ref_ser: float | None) -> dict[str, Any]:
    ser = ser_db(y, res.residual)
    return {
        "model": res.model.describe(),
        "spec": res.model.to_spec(),
        "ser_db": ser,
        "gain_db": None if ref_ser is None else ser - ref_ser,
        "bic": res.bic,
        "n_params": res.n_params,
        "rss": res.rss,
        "n_eff": effective_samples(res.residual),
        "bands": band_sers(y, res.residual, dt, bands),
    }


#: an offset whose column the initial-state columns reproduce this well trades off against x0
X0_TRADEOFF_R2 = 0.999


def plausibility(kind: str, res: FitResult, y: np.ndarray) -> str | None:
    """Why a fitted effect is not believable although it lowers the BIC, or None.

    An output offset is refused when it trades off against the initial state (its column in the
    fit is reproduced by the free-response columns with R^2 >= :data:`X0_TRADEOFF_R2`: a slow
    or integrating mode's free response can be a constant) or when it is implausible against the
    data (larger than the measured output's whole range).
    """
    if kind != "offset":
        return None
    off = res.model.effect("offset").params["output"]
    r2 = res.x0_tradeoff.get("offset.output", 0.0)
    span = float(np.ptp(y))
    bits = []
    if r2 >= X0_TRADEOFF_R2:
        bits.append(f"the offset trades off against the initial state (R^2 = {r2:.5f} of its "
                    "column on the free response)")
    if abs(off) > span:
        bits.append(f"an output offset of {_fmt(off)} is implausible on data whose range is "
                    f"{_fmt(span)} ({abs(off) / max(span, 1e-300):.3g} times it)")
    return "; ".join(bits) or None


class _Probe:
    """What an applicability rule reads of a model (order, numerator, effects' kinds and
    places) for a set of effect classes not yet fitted."""

    def __init__(self, model: Model, kinds: list[str]):
        self.num, self.den, self.order = model.num, model.den, model.order
        self.effects = [CATALOGUE[k] for k in kinds]
        self.kinds = list(kinds)

    def describe(self) -> str:
        return f"order {self.order} (numerator degree {self.num.size - 1})"


def check_adds(given: Model, adds: list[tuple[str, dict[str, float]]]) -> None:
    """Refuse, before any fit, an ``--add`` kind the model has already or that does not apply to
    the model with the other effects (each effect's applicability rule)."""
    for k, _ in adds:
        if k in given.kinds:
            raise MorbenchError(f"the model already has effect '{k}'; add another kind")
    kinds = given.kinds + [k for k, _ in adds]
    probe = _Probe(given, kinds)
    for k, _ in adds:
        why = CATALOGUE[k].applies(probe)
        if why is not None:
            raise MorbenchError(f"--add {k}: {why}; the model is {given.describe()}")


def check_kinds(kinds: list[str] | None) -> list[str]:
    """The effects to try: the default catalogue, or the named kinds (each must exist)."""
    kinds = ([k for k, c in CATALOGUE.items() if c.default] if kinds is None
             else list(kinds))
    for k in kinds:
        if k not in CATALOGUE:
            raise MorbenchError(f"unknown effect kind '{k}'; choose from {sorted(CATALOGUE)}")
    return kinds


class Diagnosis(dict):
    """The diagnose result: a dict (JSON form) with the fitted models kept on ``.fits``."""

    fits: dict[str, FitResult]
    compares: dict[str, CompareResult]


#: The SER (dB, free initial state) above which the model as given judges the hold by itself.
GIVEN_MODEL_JUDGES_DB = 10.0


def decide_hold(data: Data, given: Model, max_nfev: int = 120) -> tuple[str, dict[str, Any]]:
    """``auto`` for diagnose: the hold and its JSON block.

    The one rule (:data:`morbench.core.hold.RULE`): the model as given is judged under both holds
    first, and where that tells them apart its choice stands (a hold that needs an extra effect,
    a delay, to match the other is the less likely one: exact ZOH data of a smooth input no
    longer refit under FOH with a half-sample delay).  Only where the holds fit the given model
    alike is it refitted under both with its delay free: a delay absorbs the half sample by
    which the holds differ at low frequency, so a model that lacks one does not prefer ZOH on
    FOH data for the wrong reason; the two refits are weighed by the same rule.  The model as
    given judges only where it explains the data (its SER at least
    :data:`GIVEN_MODEL_JUDGES_DB` under one hold): the residual of a model that misses most of
    the output is its missing dynamics, whose likelihood ratio says nothing of the hold (the
    DaISy robot arm's rigid start, 0.2 dB, would pick ZOH and then the arm's second mode); the
    same holds for the delays of the two refits, which break a tie only where they explain it.
    Models that take no delay (cubic stiffness) are judged as given.
    """
    u, y = data.siso()
    dt = data.dt
    declared = None if data.intersample == "auto" else data.intersample
    _, _, block = choose_hold(given, data.u, data.y, dt, "auto", declared=declared)
    if given.nonlinear_state:
        return block["chosen"], block
    w_lo, w_hi = excited_range(u, dt)
    st0 = existing_starts(given)
    taus = ([st0["delay"]["tau"]] if "delay" in st0 else []) + \
        [0.5 * dt, 2 * dt, 0.3 / w_hi, 1.0 / w_hi, 3.0 / w_hi]
    kinds = given.kinds + ([] if "delay" in given.kinds else ["delay"])
    fits = {h: fit(u, y, dt, given, kinds, starts=[merge_starts(st0, {"delay": {"tau": t}})
                                                   for t in taus],
                   max_nfev=max_nfev, label="hold test", hold=h) for h in ("zoh", "foh")}
    tau = {h: float(f.model.effect("delay").params["tau"]) for h, f in fits.items()}
    refit = {h: {"ser_db": ser_db(y, f.residual), "tau": tau[h]} for h, f in fits.items()}
    first = block["chosen"]
    explains = max(block["ser_db"].values()) >= GIVEN_MODEL_JUDGES_DB
    if explains and not block.get("alike") and abs(tau[first]) < 0.25 * dt:
        # the model as given tells the holds apart and needs no delay under its hold: the
        # other hold would need one (an extra effect) to match it, the less likely (the rule)
        block.update(basis="the model as given under both holds; refitted with a free delay, "
                           f"it needs none under {first} (tau = {tau[first]:.3g} s)",
                     delay_refit=refit)
        return first, block
    # the refits' delays break a tie only where the refits explain the data (as above)
    told = max(r["ser_db"] for r in refit.values()) >= GIVEN_MODEL_JUDGES_DB
    c = judge_hold({h: f.rss for h, f in fits.items()}, y.size, data.u, declared,
                   delays=tau if told else None, dt=dt)
    pick, why = c.hold, c.reason
    block.update(
        chosen=pick, reason=why, alike=c.alike,
        basis="the model as given refitted with its delay free under both holds (a delay "
              "absorbs the half sample by which the holds differ)",
        delay_refit=refit)
    return pick, block


def best_fit(out: Diagnosis) -> FitResult:
    """The fit with the lowest BIC among the linear refits and the candidates."""
    fits = [f for k, f in out.fits.items() if k != "after"]
    return min(fits, key=lambda f: f.bic)


def diagnose_under(hold: str | None, data, given, u, y, dt, blist, kinds, adds, windows, save,
                    plot, max_nfev, screen: bool = False) -> Diagnosis:
    """One diagnosis with the hold fixed (None: chosen on the model as given).  ``screen``: the
    default catalogue, each effect fitted only where its screen passes (:meth:`~morbench.
    diagnosis.effects.Effect.screen`)."""
    out = Diagnosis()
    out.fits, out.compares = {}, {}
    base_cmp = compare(data, given, bands=blist, windows=windows,
                       plot=None if plot is None else Path(plot) / "baseline",
                       intersample=hold or "auto")
    hold = base_cmp.hold
    out.compares["baseline"] = base_cmp
    out["data"] = {"source": data.source, "n_samples": data.n, "dt": dt}
    out["baseline"] = base_cmp.summary
    ex_kinds = given.kinds
    ex_starts = existing_starts(given)
    refit, up = _linear_refits(u, y, dt, given, ex_starts, max_nfev, hold)
    out.fits["linear_refit"] = refit
    ref_ser = ser_db(y, refit.residual)
    out["linear_refit"] = {
        "same_order": _fit_summary(refit, y, dt, blist, None),
        "order_plus_one": None if up is None else _fit_summary(up, y, dt, blist, ref_ser),
        "x0_method": "free initial state (least squares on the free response) in every fit",
    }
    if up is not None:
        out.fits["order_plus_one"] = up
    ev = _Evidence(u, y, dt, given, refit, base_cmp, hold)
    ev.rivals = [CATALOGUE[k] for k in kinds if k not in ex_kinds and _applicable(k, given) is None]
    cands = []
    for kind in kinds:
        if kind in ex_kinds:
            continue
        cand, res = _candidate(kind, ev, given, refit, up, ex_starts, u, y, dt, blist,
                               max_nfev, hold, ref_ser, screen)
        cands.append(cand)
        if res is not None:
            out.fits[kind] = res
    ok = prefer_nested(sorted((c for c in cands if c["applicable"]), key=lambda c: c["bic"]),
                       out.fits)
    out["criterion"] = "BIC = N ln(RSS/N) + k ln N (output error, k = all estimated numbers)"
    out["significance_rule"] = SIGNIFICANCE_RULE
    out["candidates"] = ok + [c for c in cands if not c["applicable"]]
    advice = None
    if order_up_wins(refit, up) and not any(c["significant"] for c in ok):
        advice = refit_command(data, up.model.order)
    out["advice"] = advice
    out["verdict"] = _verdict(ok, refit, up, ref_ser, base_cmp, y, advice)
    if adds:
        _do_add(out, data, given, refit, ev, adds, blist, windows, save, plot, max_nfev, hold)
    return out


def _linear_refits(u, y, dt, given: Model, ex_starts, max_nfev: int,
                   hold: str) -> tuple[FitResult, FitResult | None]:
    """The linear refit of ``given``'s structure and (without a nonlinear state) the best of
    three one-order-higher refits, an extra real pole at the top, the middle and three times
    the top of the excited range."""
    ex_kinds = given.kinds
    refit = fit(u, y, dt, given, ex_kinds, starts=[ex_starts], max_nfev=max_nfev,
                label="linear refit", hold=hold)
    w_lo, w_hi = excited_range(u, dt)
    up = None
    if not given.nonlinear_state:
        for p in (w_hi, math.sqrt(w_lo * w_hi), 3 * w_hi):
            r = fit(u, y, dt, given, ex_kinds, starts=[ex_starts], extra_poles=[p],
                    max_nfev=max_nfev, label="linear refit, one order higher", hold=hold)
            if up is None or r.bic < up.bic:
                up = r
    return refit, up


def _candidate(kind: str, ev, given: Model, refit: FitResult, up: FitResult | None, ex_starts,
               u, y, dt, blist, max_nfev: int, hold: str, ref_ser: float,
               screen: bool) -> tuple[dict[str, Any], FitResult | None]:
    """The candidate row of ``kind`` and its fit (None where it is not applicable, screened
    out or its fit failed): fitted with ``given``'s effects from the evidence's starts."""
    why = _applicable(kind, given)
    if why is not None:
        return {"kind": kind, "applicable": False, "reason": why}, None
    why = CATALOGUE[kind].screen(ev, given) if screen else None
    if why is not None:  # the default ranking: tried only where its evidence points to it
        return {"kind": kind, "applicable": False, "screened": True, "reason": why}, None
    text, starts = CATALOGUE[kind].evidence(ev)
    starts = [merge_starts(ex_starts, s) for s in starts]
    if CATALOGUE[kind].place == "restoring":
        starts = [{**s, "x0": (float(y[0]), float((y[1] - y[0]) / dt))} for s in starts]
    try:
        res = fit(u, y, dt, refit.model.with_effects(given.effects), given.kinds + [kind],
                  starts=starts, max_nfev=max_nfev, label=f"+{kind}", alt_bases=[given],
                  hold=hold)
    except (np.linalg.LinAlgError, ValueError, FloatingPointError) as e:
        # one candidate's failed fit is a failed row with its reason, not a failed diagnosis
        why = f"its fit failed ({type(e).__name__}: {e}); not ranked"
        warnings.warn(f"diagnose: +{kind}: {why}", MorbenchWarning, stacklevel=3)
        return {"kind": kind, "applicable": False, "failed": True, "reason": why}, None
    return _ranked_row(kind, res, text, refit, up, y, dt, blist, ref_ser), res


def _ranked_row(kind: str, res: FitResult, text: str, refit: FitResult, up: FitResult | None,
                y, dt, blist, ref_ser: float) -> dict[str, Any]:
    """The row of a fitted candidate: its parameters, SER, BIC against the linear refits and
    whether it is significant (``text``: its evidence, completed here)."""
    eff = res.model.effect(kind)
    params = eff.reported(res.model)
    if kind == "offset":  # the residual of the given model hides a bias its free
        # initial state absorbed; the fitted bias and its standard error do not
        sd = res.uncertainty.get("offset.output")
        if (text.startswith("no constant offset") and sd and math.isfinite(sd)
                and sd > 0 and abs(params["output"]) > 3 * sd):
            text = (f"constant output offset of {_fmt(params['output'])} "
                    f"+/- {_fmt(sd)} once fitted with a free initial state "
                    f"(t = {params['output'] / sd:.0f}); the given model's residual "
                    f"hides it ({text})")
    summ = _fit_summary(res, y, dt, blist, ref_ser)
    n_eff = summ["n_eff"]
    note = eff.fitted_note()
    if note:
        text = f"{text}; {note}"
    implausible = plausibility(kind, res, y)
    if implausible:
        text = f"{text}; not significant: {implausible}"
    return {
        "kind": kind,
        "applicable": True,
        "params": params,
        "uncertainty": {k.split(".", 1)[1]: v for k, v in res.uncertainty.items()
                        if k.startswith(kind + ".")},
        "ser_db": summ["ser_db"],
        "gain_db": summ["gain_db"],
        "bands": summ["bands"],
        "bic": res.bic,
        "delta_bic": refit.bic - res.bic,
        "n_eff": n_eff,
        "delta_bic_eff": effective_dbic(refit.rss, refit.n_params, res.rss, res.n_params,
                                        n_eff),
        "significant": implausible is None and beats_linear(res.rss, res.n_params, refit,
                                                            up, n_eff),
        "evidence": text,
        "spec": summ["spec"],
    }


def prefer_nested(ranked: list[dict[str, Any]], fits: dict[str, FitResult]
                  ) -> list[dict[str, Any]]:
    """Occam's rule for nested effects: a candidate that contains a simpler one as a special
    case (its class's :attr:`~morbench.diagnosis.effects.Effect.nests`) is ranked above it only
    when it beats it by the significance margin, on the rule's own terms: the BIC difference on
    the richer fit's effective sample size (:func:`~morbench.diagnosis.significance.
    effective_dbic`) at least :data:`SIGNIFICANT_DBIC`.

    Otherwise the richer candidate moves to just below the simpler one, its evidence says why,
    and, when the simpler one is itself significant, it is marked not significant
    (``not_significant`` holds the reason): the simpler effect explains the same.  A fitted
    effect that is its special case within its standard errors says so in its evidence
    (:meth:`~morbench.diagnosis.effects.Effect.special_case_note`).  ``ranked`` (sorted by BIC)
    is modified in place and returned reordered.
    """
    out = list(ranked)
    by_kind = {c["kind"]: c for c in out}
    for c in ranked:
        kind = c["kind"]
        if kind not in fits:
            continue
        rich = fits[kind]
        note = rich.model.effect(kind).special_case_note(c.get("uncertainty", {}))
        if note:
            c["evidence"] = f"{c['evidence']}; {note}"
        for simple_kind in CATALOGUE[kind].nests:
            s = by_kind.get(simple_kind)
            if s is None or simple_kind not in fits:
                continue
            simple = fits[simple_kind]
            gain = effective_dbic(simple.rss, simple.n_params, rich.rss, rich.n_params,
                                  c["n_eff"])
            if gain >= SIGNIFICANT_DBIC:
                continue
            why = (f"not preferred to {simple_kind}, which it contains as a special case: BIC "
                   f"only {gain:.1f} below {simple_kind}'s on {c['n_eff']:.0f} effective samples "
                   f"(a richer nested effect needs {SIGNIFICANT_DBIC:g})")
            c["evidence"] = f"{c['evidence']}; {why}"
            c["nested_in"] = simple_kind
            if s["significant"] and c["significant"]:
                c["significant"] = False
                c["not_significant"] = why
            if out.index(c) < out.index(s):
                out.remove(c)
                out.insert(out.index(s) + 1, c)
    return out


def add_warning(res: dict[str, Any]) -> str | None:
    """One line saying that the ``--add`` effects are not supported by the data, or None.

    The measure is the one the candidates use (:data:`SIGNIFICANCE_RULE`): the model after
    ``add`` must have a BIC at least :data:`SIGNIFICANT_DBIC` below the same-order linear refit
    and below the one-order-higher refit; ``res["after"]["significant"]`` holds the outcome.
    The SER gain quoted is that over the linear refit (not over the model as given, whose
    parameters the refit alone may improve a lot).
    """
    if "after" not in res or res["after"].get("significant", True):
        return None
    what = " + ".join(res["added"])
    lin = res["linear_refit"]["same_order"]
    gain = res["after"]["ser_db"] - lin["ser_db"]
    a = res["after"]
    dbic = (effective_dbic(lin["rss"], lin["n_params"], a["rss"], a["n_params"], a["n_eff"])
            if "rss" in lin and "rss" in a else lin["bic"] - a["bic"])
    if gain < 0:
        change = f"made SER worse by {-gain:.2f} dB"
    elif dbic >= SIGNIFICANT_DBIC:
        change = f"improved SER by {gain:.2f} dB"
    else:
        change = f"improved SER by only {gain:.2f} dB"
    if dbic >= SIGNIFICANT_DBIC:
        return (f"adding {what} {change} over the linear refit, but a "
                "linear model one order higher fits better (lower BIC); the data do not "
                "support it")
    return (f"adding {what} {change} over the linear refit (BIC "
            f"{-dbic:+.1f}; significance needs -{SIGNIFICANT_DBIC:g} or lower); the data do not "
            "support it")


def _params_text(c: dict[str, Any]) -> str:
    bits = []
    for k, v in c["params"].items():
        if v is None or k in ("r0", "r1", "input"):
            continue
        sd = c["uncertainty"].get(k)
        bits.append(f"{k} = {_fmt(v)}" + (f" +/- {_fmt(sd)}" if sd else ""))
    return ", ".join(bits)


def refit_command(data: Data, order: int) -> str:
    """The ``morbench fit`` command that refits ``data`` with ``order`` and works: the plain
    AWLS fit is tried, and when it is unstable (or fails) ``--stable`` (Shen's Algorithm 3,
    unstable poles mirrored) is added and checked to give a stable model."""
    import control as ct

    from morbench.identification.fit import fit as mft

    src = data.source if data.source and Path(data.source).is_file() else "DATA.csv"
    cmd = f"morbench fit {src} --order {order}"
    try:
        with open(src, encoding="utf-8") as f:
            header = next((ln for ln in f if ln.strip() and not ln.startswith("#")), "")
        if "t" not in [h.strip() for h in header.split(",")]:
            cmd += f" --dt {data.dt:g}"
    except OSError:
        pass
    if data.intersample in ("zoh", "foh") and src == "DATA.csv":
        cmd += f" --intersample {data.intersample}"
    t, (u, y) = data.t, data.siso()

    def stable(**kw) -> bool:
        try:
            m = mft(t, u, y, order, "awls", **kw)
            return bool(np.all(np.real(ct.poles(m)) < 0))
        except Exception:  # any failure of the plain fit means: not this command
            return False

    if stable():
        return cmd
    if stable(stable=True):
        return cmd + " --stable"
    return cmd + " --method oe"


def _verdict(ok, refit, up, ref_ser, base_cmp, y=None, advice=None) -> str:
    sig = [c for c in ok if c["significant"]]
    base_ser = base_cmp.summary["ser_db"]
    wh = base_cmp.summary["whiteness"]
    if not sig and order_up_wins(refit, up):
        # the one-order-higher linear refit wins by the significance rule: that is the finding
        up_ser = ser_db(y, up.residual) if y is not None else math.nan
        n_up = effective_samples(up.residual)
        d_up = effective_dbic(refit.rss, refit.n_params, up.rss, up.n_params, n_up)
        txt = (f"missing linear dynamics: a model one order higher fits significantly better "
               f"(BIC {d_up:.0f} lower than the same-order refit on {n_up:.0f} effective "
               f"samples of {up.residual.size}; SER "
               f"{up_ser:.1f} dB against {ref_ser:.1f} dB refitted and {base_ser:.1f} dB as "
               f"given). No catalogued effect beats it (the rule: {SIGNIFICANCE_RULE})")
        better = [c for c in ok if c["delta_bic_eff"] >= SIGNIFICANT_DBIC]
        if better:
            c = better[0]
            txt += (f"; the best effect, {c['kind']}, reaches {c['ser_db']:.1f} dB but its BIC "
                    f"is {c['bic'] - up.bic:.0f} above the higher-order refit")
        txt += (f". Refit with order {up.model.order}: "
                f"{advice or f'morbench fit DATA --order {up.model.order}'}")
        return txt + "."
    if not sig:
        txt = ("no missing effect detected: the residual is consistent with noise "
               f"(no catalogued effect meets the significance rule, {SIGNIFICANCE_RULE}; "
               f"SER {base_ser:.1f} dB as given, {ref_ser:.1f} dB refitted")
        if not wh["white"]:
            txt += "; the residual of the model as given is not white, so refit it"
        return txt + ")."
    b = sig[0]
    txt = (f"Best explanation: {b['kind']} ({_params_text(b)}). Evidence: {b['evidence']}. "
           f"Adding it raises the SER from {ref_ser:.1f} dB (linear refit; {base_ser:.1f} dB as "
           f"given) to {b['ser_db']:.1f} dB, BIC {b['delta_bic_eff']:.0f} lower than the "
           f"linear refit on {b['n_eff']:.0f} effective samples of {refit.residual.size} (plain "
           f"BIC {b['delta_bic']:.0f})")
    if up is not None and b["bic"] >= up.bic:
        txt += (f"; a linear model one order higher fits about as well (BIC "
                f"{b['bic'] - up.bic:.0f} lower, N ln(RSS ratio) below {SIGNIFICANT_DBIC:g}) with "
                "more parameters, so the physical effect is preferred")
    if len(sig) > 1:
        txt += "; also significant but weaker: " + ", ".join(
            f"{c['kind']} ({c['ser_db']:.1f} dB)" for c in sig[1:3])
    return txt + "."


def _do_add(out, data, given, refit, ev, adds, blist, windows, save, plot, max_nfev,
            hold: str = "zoh") -> None:
    u, y = data.siso()
    dt = data.dt
    kinds = given.kinds + [k for k, _ in adds]
    # starting values: the best start of each effect's own candidate fit, then the user's values
    starts = existing_starts(given)
    for k, given_params in adds:
        f = out.fits.get(k)
        if f is not None and f.model.effect(k) is not None:
            starts[k] = dict(f.model.effect(k).params)
        else:
            starts[k] = dict(CATALOGUE[k].evidence(ev)[1][0].get(k, {}))
        starts[k].update(given_params)
    st_list = [starts]
    if any(CATALOGUE[k].place == "restoring" for k in kinds):
        st_list = [{**starts, "x0": (float(y[0]), float((y[1] - y[0]) / dt))}]
    bases = [refit.model.with_effects(given.effects), given]
    for k, _ in adds:
        if k in out.fits:
            bases.insert(0, out.fits[k].model.with_effects(given.effects))
    (k1, p1), = adds if len(adds) == 1 else ((None, None),)
    cand = out.fits.get(k1) if k1 is not None and not p1 and not given.kinds else None
    if cand is not None and cand.converged:  # the same fit as the candidate's: reuse it
        res = cand
    else:
        res = fit(u, y, dt, bases[0], kinds, starts=st_list, max_nfev=max_nfev * 2,
                  label="after", alt_bases=bases[1:], hold=hold)
    after = compare(data, res.model, bands=blist, windows=windows,
                    plot=None if plot is None else Path(plot) / "after", intersample=hold)
    out.fits["after"] = res
    out.compares["after"] = after
    out["added"] = [k for k, _ in adds]
    out["after"] = after.summary
    out["after"]["bic"] = res.bic
    out["after"]["n_eff"] = effective_samples(res.residual)
    out["after"]["rss"], out["after"]["n_params"] = res.rss, res.n_params
    out["after"]["significant"] = beats_linear(res.rss, res.n_params, refit,
                                               out.fits.get("order_plus_one"),
                                               out["after"]["n_eff"])
    before = out["baseline"]["bands"]
    ref = out["linear_refit"]["same_order"]["bands"]
    table = []
    for b0, br, b1 in zip(before, ref, after.summary["bands"], strict=True):
        s0, s1 = b0["ser_db"], b1["ser_db"]
        table.append({
            "band": b0["band"], "before_db": s0, "linear_refit_db": br["ser_db"], "after_db": s1,
            "change_db": None if s0 is None or s1 is None else s1 - s0,
            "failing_before": b0["failing"], "failing_after": b1["failing"],
        })
    table.append({"band": "overall", "before_db": out["baseline"]["ser_db"],
                  "linear_refit_db": out["linear_refit"]["same_order"]["ser_db"],
                  "after_db": after.summary["ser_db"],
                  "change_db": after.summary["ser_db"] - out["baseline"]["ser_db"]})
    out["before_after"] = table
    spec = res.model.to_spec()
    out["model"] = spec
    out["uncertainty"] = res.uncertainty
    if save is not None:
        p = Path(save)
        if p.parent and not p.parent.exists():
            raise MorbenchError(f"--save: folder '{p.parent}' does not exist; create it first")
        out["saved"] = str(atomic_write_text(p, json.dumps(spec, indent=2) + "\n",
                                             option="--save"))
