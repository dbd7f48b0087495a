"""``morbench.fit``: identify a continuous-time transfer function from sampled I/O data.

``fit`` dispatches to an identifier plugin (entry-point group ``morbench.identifiers``:
``ls``, ``wls``, ``awls``, ``oe``, ``srivc``, ... or a third-party one).  The modulating-function
machinery the ``ls``/``wls``/``awls`` plugins share is here (:func:`mft_fit`), so that the
plugins stay thin and import only the core.

Record-length convention (Shen §2.4 and §3.2; one for ``fit``, the identifiers and the studies):
``T = N dt``, ``w0 = 2 pi / T``, ``M = floor(wB / w0)``.  A bandwidth given as ``fb`` (Hz) or
``wb`` (rad/s) is turned into the index ``M`` by that rule; the modulating functions themselves
live on the sampled span ``[t_0, t_{N-1}]`` (Gregory quadrature,
:mod:`morbench.core.mft.modulation`).
On Shen's §2.4 record (256 samples at 25.6 Hz, Fb = 0.4 Hz) this gives M = 4, as the thesis.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import replace
from typing import Any

import control as ct
import numpy as np

from morbench.core.errors import MorbenchError
from morbench.core.hold import check_hold
from morbench.core.mft.estimate import MFTResult, mft_estimate
from morbench.core.mft.modulation import modulation_grid
from morbench.core.record import Record
from morbench.core.signals import energy_bandwidth
from morbench.core.threads import single_threaded_blas
from morbench.core.validate import check_order, check_record, unknown_option
from morbench.identification.registry import (
    IdentificationResult,
    check_declared,
    get_identifier,
    identify_under_hold,
    param_names,
)

__all__ = ["ENERGY_FRACTION", "SNR_THRESHOLD", "fit", "mft_fit", "snr_bandwidth", "start_model",
           "thesis_index"]

#: Share of the output's coherent power the energy band holds.  Measured on the demos with
#: known systems and on a 2nd-order system under white output noise: 0.99 stops below
#: structural_mode's 9 rad/s mode (denominator error 0.46), 0.995 catches it (0.002) and keeps
#: the band at the dynamics up to 20 % output noise; 0.998 lets 20 % noise widen it 2x.
ENERGY_FRACTION = 0.995


def thesis_index(n_samples: int, dt: float, wb: float) -> int:
    """``M = floor(wB / w0)`` with ``w0 = 2 pi / (N dt)`` (Shen §3.2: ``w0 = 2 pi Fs / N``)."""
    return int(math.floor(wb * n_samples * dt / (2 * math.pi) + 1e-9))


def fit(
    t: Any,
    u: Any = None,
    y: Any = None,
    order: int | None = None,
    method: str = "awls",
    *,
    num_degree: int | None = None,
    intersample: str | None = None,
    **options: Any,
) -> ct.TransferFunction:
    """Identify ``y^(n) + a_{n-1} y^(n-1) + ... + a_0 y = b_m u^(m) + ... + b_0 u`` from data.

    Parameters
    ----------
    t, u, y : array_like, or a :class:`morbench.Record` as ``t`` (then ``fit(record, order)``)
        Time (s; uniform by the rule of :mod:`morbench.core.record`), input and output.
    order : int
        Denominator degree n.
    method : str
        A registered identifier (``morbench identifiers`` lists them): ``"awls"`` (Shen's
        Algorithm 2, the default), ``"wls"`` (Algorithm 1), ``"ls"``, ``"oe"`` (output-error
        maximum likelihood with a free initial state), ``"srivc"`` (Young's simplified refined
        instrumental variable method), or a plugin's name.
    num_degree : int, optional
        Numerator degree m (default n - 1; n for a non-strictly-proper model).
    intersample : {"zoh", "foh", "auto"}, optional
        The input's hold, under which the model is estimated (:mod:`morbench.core.hold`); default
        the record's (a :class:`~morbench.Record`'s ``intersample``; for arrays, the
        identifier's own default).  ``"auto"``: by the one rule
        (:func:`morbench.identification.registry.identify_under_hold`).  An identifier that cannot
        estimate under the hold refuses it.
    **options
        The identifier's options; for the MFT methods those of :func:`mft_fit` (``fb``, ``wb``,
        ``M``, ``stable``, ``exact_weights``, and any keyword of
        :func:`morbench.core.mft.estimate.mft_estimate`).

    Returns
    -------
    control.TransferFunction
        With ``.info``, the :class:`~morbench.identification.registry.IdentificationResult`
        (parameters,
        covariance when the method gives one, iterations, convergence; its ``info`` entries read
        as attributes: ``model.info.M``, ``model.info.bandwidth_rule``, and
        ``model.info.intersample``, the hold the estimate is under, when one was given).
    """
    # (N, m) / (N, p) data: Algorithms 6-7
    from morbench.identification.mimo_fit import fit_mimo, is_multichannel

    if isinstance(t, Record) and u is not None and y is None or isinstance(y, str):
        # fit(record, order[, method]): the positions of u and y hold order and method
        u, y, order, method = None, None, u, (y if isinstance(y, str) else method)
    t, u, y, order, intersample, declared = _from_record(t, u, y, order, intersample)
    order = check_order(order)  # arguments and scales before any solver runs
    num_degree = None if num_degree is None else check_order(num_degree, "num_degree", 0)
    check_record(t, u, y)
    t = Record(u, y, t=t).t  # the one time rule (morbench.core.record): t uniform to its precision
    hold = None if intersample is None else check_hold(intersample)
    if is_multichannel(u, y):
        if hold == "zoh":
            raise MorbenchError(f"several channels are fitted by awls (Algorithms 6-7), which "
                                f"cannot estimate under intersample 'zoh' ({MFT_HOLD}); give "
                                "intersample='foh', or fit each output with oe or srivc")
        return fit_mimo(t, u, y, order, method, num_degree=num_degree, **options)
    ident = get_identifier(method)
    options = check_declared(ident, options)  # declared options: their type and range
    with single_threaded_blas(), unknown_option(ident):
        if hold is None:
            res = ident.identify(t, u, y, order, num_degree=num_degree, **options)
        else:
            res = identify_under_hold(ident, t, u, y, order, hold, declared=declared,
                                      num_degree=num_degree, **options)
    if "intersample" not in res.info and len(getattr(ident, "holds", ())) == 1:
        res.info["intersample"] = ident.holds[0]  # its only reading of the input
    model = res.model
    model.info = res
    return model


#: why the MFT identifiers estimate under FOH only (see morbench.identification.mftspec)
MFT_HOLD = ("the modulating-function integrals read the sampled input as smooth: nearest to "
            "foh")


def _from_record(t: Any, u: Any, y: Any, order: Any, intersample: str | None):
    """``(t, u, y, order, intersample, declared)`` from arrays or a :class:`Record`."""
    if not isinstance(t, Record):
        return t, u, y, order, intersample, None
    rec = t
    if u is not None or y is not None:
        raise MorbenchError("fit(record, order): give the record alone, not u and y beside it")
    if rec.nexperiments > 1:
        raise MorbenchError("fit takes one experiment; fit record.experiment(i), or merge "
                            "the experiments by another method")
    uu = rec.u[:, 0] if rec.ninputs == 1 else rec.u
    yy = rec.y[:, 0] if rec.noutputs == 1 else rec.y
    declared = None if rec.hold == "auto" else rec.hold
    return rec.t, uu, yy, order, rec.hold if intersample is None else intersample, declared


def mft_fit(
    t: Any,
    u: Any,
    y: Any,
    order: int,
    method: str = "awls",
    *,
    fb: float | None = None,
    wb: float | None = None,
    M: int | None = None,
    stable: bool = False,
    num_degree: int | None = None,
    exact_weights: bool = True,
    bandwidth: str = "energy",
    **options: Any,
) -> IdentificationResult:
    """LS/WLS/AWLS-MFT (Shen 1993, ch. 2) with the record-length convention of this module.

    Parameters
    ----------
    fb, wb, M : optional
        The modulating bandwidth, as Fb in Hz, wB in rad/s (``M = floor(wB / w0)``,
        ``w0 = 2 pi / (N dt)``), or the index M; give at most one.
    stable : bool
        Algorithm 3: mirror unstable poles each iteration.
    exact_weights : bool
        Lemma 4's exact real/imaginary weights (eq. 2.104-2.105; default); ``False`` for the
        thesis' approximate ``W_R = W_I`` (eq. 2.46), to reproduce its tables.
    bandwidth : {"energy", "covariance"}
        With no fb/wb/M: ``"energy"`` (default) the band below which 99.5 % of the output's
        coherent power lies, at least 4 (n + m + 1) lines; ``"covariance"`` the M minimizing the
        estimator's own predicted relative parameter variance over a scan
        (:func:`_covariance_index`; ``info["bandwidth_scan"]`` lists it).  On Shen §2.4 the
        predicted AWLS variance is flat within Monte Carlo noise from M = 6 to 120 (it is the
        CRLB), so the scan cannot rank the band and the energy rule stays the default; see
        docs/identification.md.  ``info["bandwidth_rule"]`` says which rule applied.
    **options
        Any other keyword of :func:`morbench.core.mft.estimate.mft_estimate`.
    """
    given = [k for k, v in (("fb", fb), ("wb", wb), ("M", M)) if v is not None]
    if len(given) > 1:
        raise MorbenchError(f"give at most one of fb, wb and M, got {', '.join(given)}")
    if fb is not None:
        if not (isinstance(fb, numbers.Real) and fb > 0 and math.isfinite(fb)):
            raise MorbenchError(f"fb must be a positive frequency in Hz, got {fb}")
        wb = 2 * math.pi * fb
    if wb is not None and not (isinstance(wb, numbers.Real) and wb > 0 and math.isfinite(wb)):
        raise MorbenchError(f"wb must be a positive frequency in rad/s, got {wb}")
    if bandwidth not in ("covariance", "energy"):
        raise MorbenchError(f"bandwidth must be 'covariance' or 'energy', got {bandwidth!r}")
    tt = np.asarray(t, dtype=float)
    if tt.ndim != 1 or tt.size < 2:
        raise MorbenchError("t must be a 1-D array with at least 2 samples")
    rule, scan = "given", []
    kw = dict(method=method, stable=stable, num_degree=num_degree,
              exact_weights=exact_weights, **options)
    if wb is not None:
        if options.get("w0") is None:
            M = thesis_index(tt.size, float(tt[1] - tt[0]), wb)
            wb = None
    if wb is None and M is None:
        M, rule = _energy_index(tt, u, y, order, num_degree, options)
        if bandwidth == "covariance" and M is not None and method != "ls":
            M, rule, scan = _covariance_index(tt, u, y, order, M, kw)
    res = mft_estimate(t, u, y, order, M=M, wb=wb, **kw)
    res = replace(res, bandwidth_rule=rule)
    return _result(res, order, scan)


def start_model(t: Any, u: Any, y: Any, order: int, num_degree: int) -> IdentificationResult:
    """A cheap, stable starting estimate for the iterative identifiers (oe, srivc): AWLS with
    Algorithm 3 on ``M = max(4 (n + m + 1), N / 16)`` lines (up to an eighth of the Nyquist
    frequency; no spectral estimate of the bandwidth, which costs more than the fit)."""
    tt = np.asarray(t, dtype=float)
    kmax = (tt.size - 2) // 2 - order
    M = max(0, min(max(4 * (order + num_degree + 1), tt.size // 16), kmax))
    return mft_fit(t, u, y, order, "awls", M=M, num_degree=num_degree, stable=True)


def _result(res: MFTResult, order: int, scan: list) -> IdentificationResult:
    nb = res.num.size - 1
    theta = np.concatenate([res.den[1:][::-1], res.num[::-1]])
    info = dict(method=res.method, M=res.M, w0=res.w0, wb=res.M * res.w0,
                bandwidth_rule=res.bandwidth_rule, cost=res.cost, dof=res.dof,
                chi2_pvalue=res.chi2_pvalue, mod_order=res.mod_order,
                stability_constraint=res.stability_constraint,
                num=res.num.tolist(), den=res.den.tolist())
    if scan:
        info["bandwidth_scan"] = scan
    cov = None
    if res.covariance is not None:  # MFTResult order [den[1:], num] (descending) -> ascending
        n = res.den.size - 1
        perm = np.r_[np.arange(n)[::-1], n + np.arange(nb + 1)[::-1]]
        cov = res.covariance[np.ix_(perm, perm)]
    return IdentificationResult(
        model=res.to_tf(), params=theta, param_names=param_names(order, nb),
        covariance=cov, converged=res.converged, iterations=res.iterations, info=info,
    )


def _energy_index(
    t: np.ndarray, u: Any, y: Any, order: int, num_degree: int | None, options: dict[str, Any]
) -> tuple[int | None, str]:
    """The coherent 99.5 % output-energy bandwidth as an index, within [4 (n + m + 1), the
    Nyquist limit].  ``(None, ...)`` when the data or options are not usable: the estimator
    then reports what is wrong."""
    m = order - 1 if num_degree is None else num_degree
    floor_m = 4 * (order + m + 1)
    uu = np.asarray(u, dtype=float).reshape(-1)
    yy = np.asarray(y, dtype=float).reshape(-1)
    w0_opt, p = options.get("w0"), options.get("mod_order") or order
    usable = (
        yy.size == t.size == uu.size and t.size >= 8
        and np.all(np.isfinite(t)) and np.all(np.isfinite(uu)) and np.all(np.isfinite(yy))
        and (w0_opt is None or (isinstance(w0_opt, numbers.Real) and w0_opt > 0))
        and isinstance(p, numbers.Integral) and p >= 1
    )
    if not usable:
        return floor_m, "4 (n + m + 1) lines"
    h = float(t[1] - t[0])
    grid = modulation_grid(t.size, h, w0=w0_opt, quadrature=options.get("quadrature", "gregory"))
    kmax = (grid.L - 1) // 2 - int(p)
    wb = energy_bandwidth(yy, h, ENERGY_FRACTION, u=uu)
    if not math.isfinite(wb):
        return min(floor_m, kmax), "4 (n + m + 1) lines"
    rule = "99.5 % coherent output-energy bandwidth"
    w_snr = snr_bandwidth(yy, h)
    if math.isfinite(w_snr) and w_snr < wb:
        wb, rule = w_snr, ("the output's band above its noise floor (the coherent band was "
                           "wider: noise)")
    M = int(math.ceil(wb / grid.w0 - 1e-9))
    if M > kmax or floor_m > kmax:
        return kmax, "Nyquist limit"
    if M < floor_m:
        return floor_m, "4 (n + m + 1) lines"
    return M, rule


#: A Welch bin counts as signal when its power exceeds this multiple of the noise floor.
SNR_THRESHOLD = 3.0


def snr_bandwidth(y: np.ndarray, dt: float) -> float:
    """The upper edge (rad/s) of the output's band above the noise floor; ``nan`` when no bin
    stands above it.

    Welch spectrum of ``y`` (Hann segments of N/8 samples, at least 64, linear trend removed:
    the segments of :func:`morbench.core.signals.energy_bandwidth`); the noise floor is the median
    power of the upper half of the band (the record is taken to be sampled well above its
    dynamics, so that half holds the output noise); the band is the first run of bins above
    :data:`SNR_THRESHOLD` times the floor, from the lowest such bin up to the first bin below
    it.  Only the first run: a noise bin alone far above the dynamics exceeds 3x the floor in
    about 1 % of 256-sample records (measured over 400 records of Shen §2.4: the largest
    noise-bin ratio above 3 Hz has a 99th percentile of 3.4), and counting it sent one AWLS run
    in 200 to M = 108 and a0 = 739.  It caps the coherent-energy band at high noise, where the
    coherence of a short record lets noise widen it (Shen §2.4 at NSR 76-103 %: the coherent
    band reached the Nyquist limit and a third of the AWLS runs diverged;
    docs/identification.md).
    """
    from scipy.signal import welch

    seg = int(min(y.size, max(64, y.size // 8)))
    f, P = welch(y, fs=1.0 / dt, window="hann", nperseg=seg, detrend="linear")
    f, P = f[1:], P[1:]
    upper = f >= 0.25 / dt
    if upper.sum() < 4:
        return math.nan
    floor = float(np.median(P[upper]))
    above = P > SNR_THRESHOLD * floor
    if not (floor > 0 and above.any()):
        return math.nan
    i0 = int(np.argmax(above))
    gap = np.flatnonzero(~above[i0:])
    i1 = i0 + (int(gap[0]) - 1 if gap.size else above.size - 1 - i0)
    return float(2.0 * np.pi * f[i1])


def _covariance_index(t: np.ndarray, u: Any, y: Any, order: int, M_energy: int,
                      kw: dict[str, Any]) -> tuple[int, str, list]:
    """M minimizing the estimator's own predicted relative variance ``sum_i var_i / theta_i^2``
    over a geometric scan from ``4 (n + m + 1)`` lines to the Nyquist limit, the energy index
    included.  Returns the index, the rule's text and the scan ``[(M, predicted), ...]``."""
    nb = order - 1 if kw.get("num_degree") is None else int(kw["num_degree"])
    lo = 4 * (order + nb + 1)
    h = float(t[1] - t[0])
    grid = modulation_grid(t.size, h, w0=kw.get("w0"), quadrature=kw.get("quadrature",
                                                                         "gregory"))
    hi = (grid.L - 1) // 2 - int(kw.get("mod_order") or order)
    cands = sorted({int(v) for v in np.geomspace(max(1, min(lo, hi)), max(hi, 1), 6)}
                   | {M_energy})
    scan = []
    for M in cands:
        try:
            r = mft_estimate(t, u, y, order, M=M, **kw)
        except MorbenchError:
            continue
        if r.covariance is None:
            continue
        th = r.theta
        rel = float(np.sum(np.diag(r.covariance) / np.maximum(th**2, 1e-300)))
        if math.isfinite(rel):
            scan.append([M, rel])
    if not scan:
        return M_energy, "99.5 % coherent output-energy bandwidth", []
    best = min(scan, key=lambda mr: mr[1])[0]
    return best, f"least predicted relative variance over M = {[m for m, _ in scan]}", scan
