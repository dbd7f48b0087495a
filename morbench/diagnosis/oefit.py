"""Output-error fit of a linear model with effects (variable projection).

The simulated output of a model with effects is linear in the numerator coefficients, the
free-response (initial-state) coefficients, a resonance's residues and an output bias.  Those are
solved by least squares inside every evaluation; only the denominator (in a parameterization
that keeps every fitted pole stable: each real pole ``-exp(t)``, each pair ``s^2 + exp(t1) s +
exp(t2)``) and the effects' nonlinear parameters (delay, lag pole, mode frequency and damping,
saturation level, deadzone width) are iterated by ``scipy.optimize.least_squares``.  The Duffing
model is not linear in its numerator and is fitted in full (all parameters iterated), started
from a series-parallel estimate.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
from scipy.optimize import least_squares

from morbench.core.errors import MorbenchError, MorbenchWarning
from morbench.core.outputerror import OutputErrorProblem, lsq
from morbench.core.outputerror import bic as _bic
from morbench.core.outputerror import den_from as _den_from
from morbench.core.outputerror import inside as _inside
from morbench.core.outputerror import r2 as _r2

from .effects import CATALOGUE, PLACES, Effect, mechanical, path_key
from .fit_result import FitResult
from .model import Model, path_kinks
from .simulate import check_hold, linear_response, mode_basis, realize

__all__ = ["FitResult", "fit"]


# --- effect nonlinear parameters: each effect class owns its coordinates and bounds ----------
def _to_t(kind: str, name: str, v: float) -> float:
    return CATALOGUE[kind].to_fitted(name, v)


def _from_t(kind: str, name: str, t: float) -> float:
    return CATALOGUE[kind].from_fitted(name, t)


def _bounds(kind: str, name: str, ctx: dict[str, float]) -> tuple[float, float]:
    return CATALOGUE[kind].bounds(name, ctx)


def _is_log(kind: str, name: str) -> bool:
    return name in CATALOGUE[kind].log_params


class _Problem(OutputErrorProblem):
    """One output-error problem: data, a structure (base orders + effect kinds) and its layout.

    The core engine's linear problem (:class:`morbench.core.outputerror.OutputErrorProblem`: the
    stable denominator, its bounds, the projected residual) with the effects' parameters after
    the denominator's and their columns in :meth:`design`."""

    def __init__(self, u: np.ndarray, y: np.ndarray, dt: float, base: Model,
                 kinds: list[str], n_num: int, extra_poles: list[float] | None = None,
                 hold: str = "zoh"):
        den = np.asarray(base.den, dtype=float)
        for p in extra_poles or []:
            den = np.polymul(den, [1.0, p])
        super().__init__(u, y, dt, den, n_num, hold)
        self.kinds = [k for k in kinds if k in CATALOGUE]
        self.nl = [(k, nm) for k in self.kinds for nm in CATALOGUE[k].nl]
        self.k_const = 1 if "offset" in self.kinds else 0
        #: an output map (Wiener): the inner problem becomes y = g(M coef) + shift
        self.out_kind = next((k for k in self.kinds if CATALOGUE[k].place == "output"), None)
        self.best: tuple[float, np.ndarray] | None = None
        self.held: dict[str, dict[str, float]] = {}  # the effects' fixed parameters

    def theta0(self, eff: dict[str, dict[str, float]]) -> np.ndarray:
        return np.r_[self.t_den0, [_to_t(k, nm, eff[k][nm]) for k, nm in self.nl]]

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        dlo, dhi = self.den_bounds()
        lo = dlo + [_bounds(k, nm, self.ctx)[0] for k, nm in self.nl]
        hi = dhi + [_bounds(k, nm, self.ctx)[1] for k, nm in self.nl]
        return np.array(lo), np.array(hi)

    def unpack(self, theta: np.ndarray) -> tuple[np.ndarray, dict[str, dict[str, float]]]:
        den = _den_from(theta, self.fkinds, self.fixed)
        eff: dict[str, dict[str, float]] = {k: dict(self.held.get(k, {})) for k in self.kinds}
        for (k, nm), t in zip(self.nl, theta[self.n_den_t:], strict=True):
            eff[k][nm] = _from_t(k, nm, float(t))
        return den, eff

    def design(self, theta: np.ndarray):
        den, eff = self.unpack(theta)
        # the static input path in signal-path order (deadzone before saturation)
        fx = sorted((CATALOGUE[k](**eff[k]) for k in self.kinds
                     if CATALOGUE[k].place == "input" and CATALOGUE[k].nl), key=path_key)
        bps: list[float] = []
        for i, e in enumerate(fx):
            for b in e.breakpoints():
                for prev in reversed(fx[:i]):
                    b = prev.preimage(b)
                bps.append(b)

        def fmap(z: np.ndarray) -> np.ndarray:
            for e in fx:
                z = e.input_map(z)
            return z

        tau = eff.get("delay", {}).get("tau", 0.0)
        lag = eff["lag"]["pole"] if "lag" in eff else None
        res = (eff["resonance"]["omega"], eff["resonance"]["zeta"]) if "resonance" in eff else None
        R = realize(den, lag, res)
        X, w, Phi = linear_response(R.A, R.B, self.u, self.dt, tau=tau, hold=self.hold,
                                    input_map=fmap if fx else None, breakpoints=bps,
                                    input_kinks=path_kinks(fx))
        Xb = X[:, R.base]
        cols = []
        n = self.n
        for j in range(self.n_num):
            if j < n:
                cols.append(Xb[:, j])
            else:
                vd = X[:, R.lag] if R.lag is not None else w
                cols.append(vd - Xb @ R.a_asc)
        if R.res is not None:
            cols += [X[:, R.res][:, 0], X[:, R.res][:, 1]]
        if self.k_const:
            cols.append(np.ones(self.N))
        F = mode_basis(Phi, self.N)
        M = np.column_stack(cols + [F[:, i] for i in range(F.shape[1])])
        return M, den, eff, F.shape[1]

    def solve(self, theta: np.ndarray):
        M, den, eff, nf = self.design(theta)
        if self.out_kind is not None:
            return self._solve_mapped(M, den, eff, nf)
        coef = lsq(M, self.y)
        r = self.y - np.einsum("ij,j->i", M, coef)
        return r, coef, M, den, eff, nf

    def _solve_mapped(self, M, den, eff, nf, gn_steps: int = 3):
        """``y = g(M c) + shift`` for an output map g: c from the inverse-mapped output, then
        Gauss-Newton on the output error (c and the shift); returns the Jacobian as ``M``."""
        g = CATALOGUE[self.out_kind](**{**eff[self.out_kind], "shift": 0.0})
        c = np.r_[lsq(M, g.output_inverse(self.y)), 0.0]
        J = np.column_stack([M, np.ones(self.N)])
        for _ in range(gn_steps + 1):
            z = np.einsum("ij,j->i", M, c[:-1])
            r = self.y - g.shape_map(z) - c[-1]
            J = np.column_stack([g.output_slope(z)[:, None] * M, np.ones(self.N)])
            if _ == gn_steps:
                break
            c = c + lsq(J, r)
        return r, c, J, den, eff, nf

    @property
    def n_linear(self) -> int:
        return self.n_num + (2 if "resonance" in self.kinds else 0) + self.k_const + \
            self.n + (1 if "lag" in self.kinds else 0) + (2 if "resonance" in self.kinds else 0) \
            + (1 if self.out_kind else 0)

    def result(self, theta: np.ndarray, jac: np.ndarray | None, nfev: int, label: str) -> FitResult:
        r, coef, M, den, eff, nf = self.solve(theta)
        b_asc = coef[: self.n_num]
        num = b_asc[::-1].copy()
        i = self.n_num
        effects: list[Effect] = []
        unc: dict[str, float] = {}
        rss = float(r @ r)
        k = theta.size + coef.size
        s2 = rss / max(1, self.N - k)
        cov_lin = None
        try:
            cov_lin = s2 * np.linalg.pinv(np.einsum("ij,ik->jk", M, M))
        except np.linalg.LinAlgError:
            pass
        cov_nl = None
        if jac is not None and jac.size:
            try:
                cov_nl = s2 * np.linalg.pinv(np.einsum("ij,ik->jk", jac, jac))
            except np.linalg.LinAlgError:
                cov_nl = None
        for kind in self.kinds:
            params = dict(eff[kind])
            if kind == "resonance":
                params["r0"], params["r1"] = float(coef[i]), float(coef[i + 1])
                i += 2
            if kind == self.out_kind:  # its shift: the last inner coefficient
                params["shift"] = float(coef[-1])
                if cov_lin is not None:
                    unc[f"{kind}.shift"] = float(math.sqrt(max(cov_lin[-1, -1], 0.0)))
            if kind == "offset":
                ci = self.n_num + (2 if "resonance" in self.kinds else 0)
                params["output"] = float(coef[ci])
                params["input"] = 0.0
                if cov_lin is not None:
                    unc["offset.output"] = float(math.sqrt(max(cov_lin[ci, ci], 0.0)))
            effects.append(CATALOGUE[kind](**params))
        if cov_nl is not None:
            for j, (kind, nm) in enumerate(self.nl):
                sd = math.sqrt(max(cov_nl[self.n_den_t + j, self.n_den_t + j], 0.0))
                v = eff[kind][nm]
                unc[f"{kind}.{nm}"] = float(abs(v) * sd if _is_log(kind, nm) else sd)
        num = np.trim_zeros(num, "f")
        if num.size == 0:
            num = np.array([0.0])
        model = Model(num=num, den=den, effects=effects, label=label)
        model._check()
        out = FitResult(model, self.y - r, r, rss, k, _bic(rss, self.N, k), unc, nfev,
                        hold=self.hold)
        if self.k_const and nf:
            ci = self.n_num + (2 if "resonance" in self.kinds else 0)
            out.x0_tradeoff["offset.output"] = _r2(M[:, ci], M[:, M.shape[1] - nf:])
        return out


def _held(kinds, start: dict[str, dict[str, float]]) -> dict[str, dict[str, float]]:
    """The effects' fixed parameters (class attribute ``fixed``) from a start."""
    out: dict[str, dict[str, float]] = {}
    for k in kinds:
        names = CATALOGUE[k].fixed
        if names:
            missing = [nm for nm in names if nm not in start.get(k, {})]
            if missing:
                raise MorbenchError(f"internal: no value for the fixed {k}.{missing[0]}")
            out[k] = {nm: float(start[k][nm]) for nm in names}
    return out


def fit(
    u: np.ndarray,
    y: np.ndarray,
    dt: float,
    base: Model,
    kinds: list[str] | tuple[str, ...] = (),
    *,
    starts: list[dict[str, dict[str, float]]] | None = None,
    n_num: int | None = None,
    extra_poles: list[float] | None = None,
    max_nfev: int = 120,
    label: str = "fit",
    alt_bases: list[Model] | None = None,
    hold: str = "zoh",
) -> FitResult:
    """Output-error fit of ``base`` (denominator and numerator free) with effects ``kinds``.

    Parameters
    ----------
    u, y : 1-D arrays
        Measured input and output (same length).
    dt : float
        Sample interval (s).
    base : Model
        Starting linear model (its numerator degree is kept unless ``n_num`` is given).
    kinds : effect kinds to add (catalogue names).
    starts : list of dicts ``{kind: {param: value}}``
        Starting values for the effects' nonlinear parameters; the best (lowest cost with the
        base denominator) is iterated.
    extra_poles : real poles (rad/s, > 0) appended to the denominator (order-raising refit).
    alt_bases : other starting linear models of the same structure; the start with the lowest
        cost over all bases and effect starts is iterated.
    hold : the input's inter-sample behaviour, ``"zoh"`` (default) or ``"foh"``; every
        simulation of the fit is exact under it (:mod:`morbench.diagnosis.simulate`).
    """
    kinds = list(kinds)
    hold = check_hold(hold)
    own = [CATALOGUE[k] for k in kinds if k in CATALOGUE and CATALOGUE[k].fitter() is not None]
    if own:  # an effect with its own fitter (the square-root cascade: morbench.diagnosis.tankfit)
        return own[0].fitter()(u, y, dt, base, kinds, starts=starts, max_nfev=max_nfev,
                               label=label, hold=hold)
    if any(CATALOGUE[k].place == "restoring" for k in kinds if k in CATALOGUE):
        return _fit_nonlinear(u, y, dt, base, kinds, starts or [{}], max_nfev, label, hold)
    if n_num is None:
        n_num = base.num.size + len(extra_poles or [])
    starts = starts or [{}]
    best = None
    for b in [base] + list(alt_bases or []):
        prob = _Problem(u, y, dt, b, kinds, n_num, extra_poles, hold)
        lo, hi = prob.bounds()
        for st in starts:
            full = {k: dict(st.get(k, {})) for k in prob.kinds}
            for k, nm in prob.nl:
                if nm not in full[k]:
                    raise MorbenchError(f"internal: no starting value for {k}.{nm}")
            prob.held = _held(prob.kinds, full)
            t0 = _inside(prob.theta0(full), lo, hi)
            r = prob.residual(t0)
            c = float(r @ r)
            if best is None or c < best[0]:
                best = (c, prob, t0, lo, hi, prob.held)
    _, prob, best_t, lo, hi, prob.held = best
    if best_t.size == 0:
        return prob.result(best_t, None, 1, label)
    sol = least_squares(prob.residual, best_t, bounds=(lo, hi), x_scale="jac", max_nfev=max_nfev,
                        method="trf", xtol=1e-10, ftol=1e-10)
    out = prob.result(sol.x, sol.jac, int(sol.nfev), label)
    out.converged = bool(sol.status > 0)
    return out


class _Nonlinear:
    """The full output-error problem of a restoring-force model: every parameter iterated.

    theta = [log a1, log a0, b0, restoring coefficients (k2, k3 as present), x0 (position,
    velocity), output offset (if present), the other effects' nonlinear parameters (delay,
    static input maps)].  A restoring force makes the output nonlinear in b0 and x0, so variable
    projection does not apply.
    """

    def __init__(self, u, y, dt, base: Model, kinds, hold):
        self.u, self.y, self.dt, self.hold = u, y, dt, hold
        self.kinds = [k for k in kinds if k in CATALOGUE]
        self.rest = sorted((k for k in self.kinds if CATALOGUE[k].place == "restoring"),
                           key=lambda k: path_key(CATALOGUE[k]))
        self.with_off = "offset" in self.kinds
        # the other effects' nonlinear parameters; a parallel mode's residues are iterated too
        # (behind a sensor lag they are not linear in the simulated states), and an output
        # map's shift (behind the map it is not an offset of the simulated states)
        self.other = [(k, nm) for k in self.kinds if CATALOGUE[k].place != "restoring"
                      for nm in CATALOGUE[k].nl
                      + (("r1", "r0") if CATALOGUE[k].place == "parallel" else ())
                      + (("shift",) if CATALOGUE[k].place == "output" else ())]
        unsupported = [k for k in self.kinds if CATALOGUE[k].place not in PLACES]
        if unsupported:
            raise MorbenchError(f"a restoring-force model has no place for {unsupported}: its "
                                f"places are {', '.join(PLACES)}")
        self.ctx = {"umax": float(np.max(np.abs(u))), "ymax": float(np.max(np.abs(y))),
                    "dt": dt, "T": y.size * dt}
        self.names = (["a1", "a0", "b0"] + [f"{k}.{CATALOGUE[k].nl[0]}" for k in self.rest]
                      + ["x0.position", "x0.velocity"] + (["offset.output"] if self.with_off
                                                          else [])
                      + [f"{k}.{nm}" for k, nm in self.other])
        self.i_other = len(self.names) - len(self.other)
        self.held: dict[str, dict[str, float]] = {}

    def theta0(self, base: Model, st: dict) -> np.ndarray:
        a1, a0 = float(base.den[1]), float(base.den[2])
        b0 = float(base.num[-1])
        rest = [float(st.get(k, {}).get(CATALOGUE[k].nl[0], 0.0)) for k in self.rest]
        x0 = st.get("x0", (float(self.y[0]), float((self.y[1] - self.y[0]) / self.dt)))
        off = [float(st.get("offset", {}).get("output", 0.0))] if self.with_off else []
        oth = [_to_t(k, nm, float(st[k][nm])) for k, nm in self.other]
        return np.r_[math.log(a1), math.log(a0), b0, rest, x0[0], x0[1], off, oth]

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        lo = np.full(len(self.names), -np.inf)
        hi = np.full(len(self.names), np.inf)
        for j, k in enumerate(self.rest):  # a restoring effect's own bounds (friction >= 0)
            lo[3 + j], hi[3 + j] = _bounds(k, CATALOGUE[k].nl[0], self.ctx)
        for j, (k, nm) in enumerate(self.other):
            if nm in CATALOGUE[k].nl:  # (a mode's residues are unbounded)
                lo[self.i_other + j], hi[self.i_other + j] = _bounds(k, nm, self.ctx)
        return lo, hi

    def start_residues(self, th: np.ndarray) -> np.ndarray:
        """``th`` with a parallel mode's residues set by least squares on the output error of
        the model without them (a start at zero residues would leave the mode's frequency and
        damping without a gradient)."""
        idx = [self.i_other + j for j, (k, nm) in enumerate(self.other)
               if CATALOGUE[k].place == "parallel" and nm in ("r1", "r0")]
        if len(idx) != 2:
            return th
        th = th.copy()
        th[idx] = 0.0
        try:
            m = self.model(th, "start")
            X, R = m.nonlinear_states(self.u, self.dt, self.x0(th), self.hold,
                                      self.ctx["ymax"])
            r = self.residual(th)
            Z = X[:, R.res]  # the mode's states (r, r'), before a sensor lag
            if np.all(np.isfinite(Z)) and np.all(np.isfinite(r)):
                c = np.linalg.lstsq(Z, r, rcond=None)[0]
                th[idx[0]], th[idx[1]] = float(c[1]), float(c[0])  # (r1 on r', r0 on r)
        except (MorbenchError, OverflowError, ValueError, np.linalg.LinAlgError) as e:
            warnings.warn(f"the mode's residues start at zero: the start model could not be "
                          f"simulated ({type(e).__name__}: {e}); its frequency and damping "
                          "may not move", MorbenchWarning, stacklevel=2)
        return th

    def model(self, th: np.ndarray, label: str) -> Model:
        effects: list[Effect] = []
        for j, k in enumerate(self.rest):
            effects.append(CATALOGUE[k](**{CATALOGUE[k].nl[0]: float(th[3 + j])}))
        i = 5 + len(self.rest)
        if self.with_off:
            effects.append(CATALOGUE["offset"](output=float(th[i])))
        eff: dict[str, dict[str, float]] = {k: dict(v) for k, v in self.held.items()}
        for j, (k, nm) in enumerate(self.other):
            eff.setdefault(k, {})[nm] = _from_t(k, nm, float(th[self.i_other + j]))
        effects += [CATALOGUE[k](**p) for k, p in eff.items()]
        m = Model(num=np.array([float(th[2])]),
                  den=np.array([1.0, math.exp(th[0]), math.exp(th[1])]), effects=effects,
                  label=label)
        m._check()
        return m

    def x0(self, th: np.ndarray) -> tuple[float, float]:
        i = 3 + len(self.rest)
        return float(th[i]), float(th[i + 1])

    def residual(self, th: np.ndarray) -> np.ndarray:
        try:
            m = self.model(th, "fit")
            yh = m.simulate_nonlinear(self.u, self.dt, self.x0(th), hold=self.hold,
                                      ymax=self.ctx["ymax"])
        except (MorbenchError, OverflowError, ValueError, np.linalg.LinAlgError):
            return np.full(self.y.size, 1e6)
        r = self.y - yh
        if not np.all(np.isfinite(r)):
            return np.full(self.y.size, 1e6)
        return r


def _fit_nonlinear(u, y, dt, base: Model, kinds, starts, max_nfev, label,
                   hold: str = "zoh") -> FitResult:
    """Output-error fit of a restoring-force model (:class:`_Nonlinear`), started from the best
    of ``starts`` (``{kind: {param: value}, "x0": (position, velocity)}``)."""
    why = mechanical(base)
    if why is not None:
        names = " + ".join(k for k in kinds if CATALOGUE[k].place == "restoring")
        raise MorbenchError(f"{names} {why}; the model is {base.describe()}")
    a1, a0 = float(base.den[1]), float(base.den[2])
    if a1 <= 0 or a0 <= 0:
        raise MorbenchError("a restoring force needs a stable second-order model (a1, a0 > 0)")
    prob = _Nonlinear(u, y, dt, base, kinds, hold)
    lo, hi = prob.bounds()
    N = y.size
    best = None
    for st in starts:
        full = {k: dict(st.get(k, {})) for k in prob.kinds}
        for k, nm in prob.other:
            if nm not in full[k] and nm not in CATALOGUE[k].nl and nm in CATALOGUE[k].defaults:
                full[k][nm] = CATALOGUE[k].defaults[nm]  # a mode's residues: set below
            if nm not in full[k]:
                raise MorbenchError(f"internal: no starting value for {k}.{nm}")
        prob.held = _held(prob.kinds, full)
        th = _inside(prob.theta0(base, {**st, **full}), lo, hi)
        if "resonance" in prob.kinds and not st.get("resonance", {}).get("r0"):
            th = prob.start_residues(th)
        r = prob.residual(th)
        c = float(r @ r)
        if best is None or c < best[0]:
            best = (c, th, prob.held)
    prob.held = best[2]
    sol = least_squares(prob.residual, best[1], bounds=(lo, hi), x_scale="jac",
                        max_nfev=max_nfev, method="trf")
    th = sol.x
    r = prob.residual(th)
    rss = float(r @ r)
    k = th.size
    s2 = rss / max(1, N - k)
    unc: dict[str, float] = {}
    try:
        cov = s2 * np.linalg.pinv(sol.jac.T @ sol.jac)
        for j, nm in enumerate(prob.names):
            if "." in nm and not nm.startswith("x0."):
                sd = math.sqrt(max(cov[j, j], 0.0))
                kind, pn = nm.split(".", 1)
                v = float(th[j])
                unc[nm] = float(abs(_from_t(kind, pn, v)) * sd if _is_log(kind, pn) else sd)
    except np.linalg.LinAlgError:
        pass
    model = prob.model(th, label)
    x0 = prob.x0(th)
    out = FitResult(model, y - r, r, rss, k, _bic(rss, N, k), unc, int(sol.nfev),
                    note=f"x0 = [{x0[0]:.4g}, {x0[1]:.4g}] (position, velocity)", hold=hold)
    out.x0 = x0
    if prob.with_off:
        io = 5 + len(prob.rest)
        out.x0_tradeoff["offset.output"] = _r2(sol.jac[:, io], sol.jac[:, io - 2:io])
    return out
