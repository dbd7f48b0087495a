"""The band-limited L2 optimum: a reference row, not a competitor.

The stable order-r proper model maximizing SER_f (eq. 3.2) over a band, i.e. minimizing
``sum_k |H0(jw_k) - Hr(jw_k)|^2`` on the scoring nodes ``morbench.score.frequency_grid(band)``
(100 log-spaced points).  Method:

* stable parametrization of the monic denominator (products of ``s^2 + a1 s + a0`` with
  ``a1, a0 > 0`` and one ``s + c`` for odd r, log-parametrized: the output-error engine's
  :mod:`morbench.core.outputerror.stable`);
* variable projection: for given poles the numerator (degree ``num_degree``, default r, i.e.
  with feedthrough) is the exact linear least-squares solution over the complex samples, so
  ``scipy.optimize.least_squares`` searches the r pole parameters only;
* pole frequencies bounded to roughly [1e-3 w1, 1e3 w2]; a start outside is first moved inside;
* multi-start: from the poles of every other reducer's model (``bt``, ``bt-matchdc``,
  ``ffpade``, ``timefit``, and every other registered reducer), of every published model of the
  case (when ``case`` is given), of any ``init_models`` passed, and of ``n_random`` seeded
  random stable pole sets.  Unstable start poles are reflected into the left half plane.

Because the numerator is optimal for the start's poles and the solver only accepts decreasing
steps, the result's SER_f is at least that of every stable start model whose numerator degree
is at most ``num_degree`` and whose poles lie inside the bounds (a start with a pole outside
them is moved inside first, so there the guarantee is checked, not proved: the tests do).
``model.info`` lists every start with its SER_f before and after, the number of starts, the
winner and the wall time.
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Mapping
from typing import Any

import control as ct
import numpy as np

from morbench.core.bands import Band, resolve_band
from morbench.core.errors import MorbenchError, MorbenchWarning
from morbench.core.outputerror import VarPro, params_from_poles, random_params, solve_varpro
from morbench.core.plants import as_dense
from morbench.core.plugins import Option, ReducerBase, available, reduce_with
from morbench.core.score import frequency_grid, frequency_response, ser_db, ser_f
from morbench.core.systems import check_order, check_plant, coefficients, poles

__all__ = ["Oracle"]

#: Reducers always used as starts (through the registry, as every other start).
DEFAULT_STARTS = ("bt", "bt-matchdc", "ffpade", "timefit")


class Oracle(ReducerBase):
    """Band-limited L2 optimum over stable order-r models (multi-start NLS); a reference row.

    Options: ``num_degree`` (default r), ``n_random`` (seeded random starts, default 12),
    ``seed`` (default 0), ``starts`` (reducer names; default bt, bt-matchdc, ffpade, timefit
    plus every other registered reducer), ``init_models`` (extra start systems, list),
    ``published`` (use the case's published models as starts, default True),
    ``n_points`` (default 100), ``max_nfev`` (per start, default 300).
    """

    name = "oracle"
    option_spec = {
        "num_degree": Option("int", lo=0, nullable=True, help="numerator degree (default r)"),
        "n_random": Option("int", lo=0, hi=1000, help="seeded random starts"),
        "seed": Option("int", lo=0),
        "starts": Option("any", help="reducer names to start from (default: every one)"),
        "init_models": Option("any", help="extra start models (Python API)"),
        "published": Option("bool", help="start from the case's published models too"),
        "n_points": Option("int", lo=2, hi=100_000, help="frequency samples in the band"),
        "max_nfev": Option("int", lo=1, hi=100_000),
    }
    description = (
        "reference, not a competitor: band-limited L2 optimum (stable, multi-start NLS on SER_f)"
    )
    needs = "plant"
    uses_band = True

    #: the case's published models are starts; every start gets its own case values
    case_settings = ("published_models", "start_settings")

    def reduce(
        self,
        plant: ct.LTI,
        order: int,
        band: Band | None = None,
        settings: Mapping[str, Any] | None = None,
    ) -> ct.TransferFunction:
        """The best of every start after variable-projection NLS on SER_f (or a start as given).

        Steps: check the options, build the band-limited problem, collect the start models,
        turn them (and the random starts) into pole parameters, run every start, then keep a
        stable start as given when it scores higher than every bounded optimum.
        """
        plant = as_dense(plant, self.name)  # a sparse plant is densified within the limit
        s = settings or {}
        start_settings = dict(s.get("start_settings") or {})
        n_random = s.get("n_random", 12)
        seed = s.get("seed", 0)
        n_points = s.get("n_points", 100)
        check_plant(plant, need_stable=True)
        order = check_order(plant, order)
        b = resolve_band(band, None, "oracle")
        m, init_models, starts = _check_options(
            order, s.get("num_degree"), n_random, s.get("init_models", ()), s.get("starts")
        )
        t_start = time.perf_counter()
        vp, target, ws, lo, hi = _problem(plant, order, m, b, int(n_points))
        start_models = _start_models(self.name, plant, order, b, starts, start_settings)
        if s.get("published", True):
            for pm_name, pm_system in s.get("published_models", ()):
                start_models.append((f"published:{pm_name}", pm_system, ""))
        for k, mod in enumerate(init_models):
            if not isinstance(mod, ct.LTI):
                raise MorbenchError(
                    f"init_models[{k}] is not a python-control system; pass systems"
                )
            start_models.append((f"init_models[{k}]", mod, ""))
        thetas = _start_params(start_models, plant, order, b, ws, n_random, seed)
        records, best = _run_starts(vp, target, thetas, lo, hi, int(s.get("max_nfev", 300)))
        model, ser_best, best_name, converged = _keep_as_given(
            vp.model(best[1].x), best[0], bool(best[1].status > 0), start_models, plant, order,
            m, b, int(n_points)
        )
        p = poles(model)
        model.info = {
            "method": "oracle (reference, not a competitor)",
            "band": (b.w1, b.w2),
            "num_degree": int(m),
            "n_starts": sum(1 for r in records if r["ok"]),
            "n_random": int(n_random),
            "seed": int(seed),
            "best_start": best_name,
            "converged": converged,
            "ser_f_db": ser_best,
            "stable": bool(np.all(p.real < 0)),
            "time_s": time.perf_counter() - t_start,
            "starts": records,
        }
        return model


_Start = tuple[str, ct.LTI | None, str]
_Theta = tuple[str, np.ndarray | None, float, str]


def _check_options(
    order: int, num_degree: Any, n_random: Any, init_models: Any, starts: Any
) -> tuple[int, list | tuple, list | tuple | None]:
    """Check the options the registry cannot: the numerator degree, the starts.

    Returns
    -------
    m : the numerator degree (default ``order``).
    init_models : the extra start systems as a list or tuple.
    starts : the reducer names to start from (None: every one).
    """
    m = order if num_degree is None else num_degree
    if isinstance(m, bool) or not isinstance(m, (int, np.integer)) or not 0 <= m <= order:
        raise MorbenchError(f"num_degree must be an integer between 0 and {order}, got {m!r}")
    if isinstance(n_random, bool) or not isinstance(n_random, (int, np.integer)):
        raise MorbenchError(f"n_random must be a non-negative integer, got {n_random!r}")
    if n_random < 0:
        raise MorbenchError(f"n_random must be a non-negative integer, got {n_random}")
    if isinstance(init_models, ct.LTI):
        init_models = [init_models]
    if not isinstance(init_models, list | tuple):
        raise MorbenchError(
            f"init_models must be a python-control system or a list of them, got "
            f"{init_models!r}"
        )
    if isinstance(starts, str):
        starts = [starts]
    if starts is not None and (not isinstance(starts, list | tuple)
                               or not all(isinstance(x, str) for x in starts)):
        raise MorbenchError(
            f"starts must be a reducer name or a list of names, e.g. [\"bt\", \"timefit\"], "
            f"got {starts!r}"
        )
    return m, init_models, starts


def _problem(
    plant: ct.LTI, order: int, m: int, b: Band, n_points: int
) -> tuple[VarPro, np.ndarray, float, np.ndarray, np.ndarray]:
    """The variable-projection problem on the band's scoring nodes, and the pole bounds.

    Returns
    -------
    vp : the :class:`morbench.core.outputerror.VarPro` of the normalized band response.
    target : the stacked real/imaginary plant response over its norm.
    ws : the geometric band centre (the parameters' frequency scale).
    lo, hi : bounds of the pole parameters, roughly ``[1e-3 w1, 1e3 w2]``.
    """
    w = frequency_grid(b, n_points)
    h0 = frequency_response(plant, w)
    ws = math.sqrt(b.w1 * b.w2)
    target = np.concatenate([h0.real, h0.imag]) / np.linalg.norm(h0)

    def basis_fn(den: np.ndarray) -> np.ndarray:
        s = 1j * w
        dj = np.polyval(den, s)
        cols = np.stack([s**j / dj for j in range(order)], axis=1)
        return np.vstack([cols.real, cols.imag]) / np.linalg.norm(h0)

    d_col = np.concatenate([np.ones_like(w), np.zeros_like(w)]) / np.linalg.norm(h0)
    vp = VarPro(target, basis_fn, order, int(m), ws, d_col, None)

    # pole-frequency bounds: roughly [1e-3 w1, 1e3 w2] (a pole far outside the band acts as
    # a constant or an integrator there; without bounds the optimum can drift to infinity)
    flo, fhi = math.log(1e-3 * b.w1 / ws), math.log(1e3 * b.w2 / ws)
    lo_q, hi_q = [flo - math.log(50.0), 2 * flo], [fhi, 2 * fhi]
    lo = np.array(lo_q * (order // 2) + [flo] * (order % 2))
    hi = np.array(hi_q * (order // 2) + [fhi] * (order % 2))
    return vp, target, ws, lo, hi


def _start_models(
    own_name: str,
    plant: ct.LTI,
    order: int,
    b: Band,
    starts: list | tuple | None,
    start_settings: dict,
) -> list[_Start]:
    """The reducers' models as starts: ``(name, model or None, why it failed)`` each.

    A failing start is recorded, not fatal; a start's MorbenchWarning is re-raised naming it.
    """
    names = list(DEFAULT_STARTS) if starts is None else list(starts)
    if starts is None:
        names += sorted(n for n in available() if n not in names and n != own_name)
    start_models: list[_Start] = []
    for nm in names:
        try:
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always", MorbenchWarning)
                mod = reduce_with(nm, plant, order, b, start_settings.get(nm))
            start_models.append((nm, mod, ""))
        except Exception as e:  # a failing start is recorded, not fatal
            start_models.append((nm, None, f"{type(e).__name__}: {e}"))
        for rec in caught:  # a start's warning is about the start, and says so
            if issubclass(rec.category, MorbenchWarning):
                warnings.warn(f"oracle: start model {nm!r}: {rec.message}", MorbenchWarning,
                              stacklevel=3)
            else:
                warnings.warn_explicit(rec.message, rec.category, rec.filename, rec.lineno)
    return start_models


def _start_params(
    start_models: list[_Start],
    plant: ct.LTI,
    order: int,
    b: Band,
    ws: float,
    n_random: int,
    seed: int,
) -> list[_Theta]:
    """Pole parameters of every start model (unstable poles reflected) and the random starts.

    Each entry is ``(name, parameters or None, the start model's SER_f, note)``.
    """
    thetas: list[_Theta] = []
    for nm, mod, err in start_models:
        if mod is None:
            thetas.append((nm, None, math.nan, err))
            continue
        p = poles(mod)
        if p.size != order:
            thetas.append((nm, None, math.nan, f"has {p.size} poles, not {order}"))
            continue
        note = "" if np.all(p.real < 0) else "unstable poles reflected"
        thetas.append((nm, params_from_poles(p, order, ws), ser_f(plant, mod, b), note))
    rng = np.random.default_rng(seed)
    for k in range(int(n_random)):
        thetas.append((f"random[{k}]", random_params(rng, order, b.w1, b.w2, ws), math.nan, ""))
    return thetas


def _run_starts(
    vp: VarPro,
    target: np.ndarray,
    thetas: list[_Theta],
    lo: np.ndarray,
    hi: np.ndarray,
    max_nfev: int,
) -> tuple[list[dict[str, Any]], tuple[str, Any]]:
    """Bounded NLS from every start; one record per start and the best ``(name, solution)``."""
    records = []
    best = None
    for nm, th, ser_start_model, note in thetas:
        rec: dict[str, Any] = {"start": nm, "start_model_ser_f_db": ser_start_model}
        if th is None:
            rec.update(ok=False, note=note)
            records.append(rec)
            continue
        t0 = time.perf_counter()
        r0 = vp.residual(np.clip(th, lo + 1.0, hi - 1.0))
        sol = solve_varpro(vp, np.clip(th, lo + 1.0, hi - 1.0), max_nfev, lo, hi)
        rec.update(
            ok=True,
            note=note,
            ser_f_initial_db=ser_db(target, r0),
            ser_f_final_db=ser_db(target, sol.fun),
            nfev=int(sol.nfev),
            status=int(sol.status),
            time_s=time.perf_counter() - t0,
        )
        records.append(rec)
        if best is None or sol.cost < best[1].cost:
            best = (nm, sol)
    if best is None:
        raise MorbenchError("the oracle had no usable start; pass init_models or n_random > 0")
    return records, best


def _keep_as_given(
    model: ct.TransferFunction,
    best_name: str,
    converged: bool,
    start_models: list[_Start],
    plant: ct.LTI,
    order: int,
    m: int,
    b: Band,
    n_points: int,
) -> tuple[ct.TransferFunction, float, str, bool]:
    """The bounded optimum, or a stable start in the class asked for that scores higher.

    The search keeps pole frequencies within bounds around the band; a stable start model with
    poles outside them (a band far from the plant's dynamics) can score higher than every
    bounded optimum: then that start, as given, is the answer.

    Returns
    -------
    model, ser_f_db, best_start, converged
    """
    ser_best = ser_f(plant, model, b, n_points=n_points)
    for nm, mod, _ in start_models:
        if mod is None or poles(mod).size != order or not np.all(poles(mod).real < 0):
            continue
        num_s, den_s = coefficients(mod)
        if np.trim_zeros(num_s, "f").size - 1 > m:  # outside the class asked for
            continue
        ser_mod = ser_f(plant, mod, b, n_points=n_points)
        if ser_mod > ser_best:
            model, ser_best, best_name = ct.tf(num_s, den_s), ser_mod, f"{nm} (as given)"
            converged = True  # nothing iterated for this model
    return model, ser_best, best_name, converged
