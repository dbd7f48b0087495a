"""Noise floor and nonlinear distortion: what separates measurement noise from what no linear
model can explain.

``compare`` reports three levels (overall and per band), each as a ceiling in dB (output power
over the level's power, the SER a model could reach if only that level remained):

* the **best-linear ceiling** (BLA): the residual of the best linear correction
  (:func:`morbench.diagnosis.compare.noise_floor`, a long FIR of u -> y or of the model's
  residual) — what any linear model can reach;
* the **noise ceiling**: the measurement noise alone, estimated by :func:`noise_residuals`;
* the **nonlinear distortion**: the part of the BLA residual above the noise (BLA floor power
  minus noise power).

How the noise is estimated (the ``method`` reported):

``periodic``
    The input repeats with period ``Np`` (detected, or claimed with ``periods=P``).  A periodic
    input gives a periodic steady-state output for any time-invariant system, linear or not, so
    what changes from period to period is noise: the sample variance over periods (Pintelon and
    Schoukens, *System Identification: A Frequency Domain Approach*, 2nd ed. 2012, sec. 2.5 and
    ch. 3: the noise variance from P periods, ``sigma^2(k) = sum_p |Y_p(k) - mean Y(k)|^2 /
    (P - 1)``; the nonlinear distortion is then what the best linear approximation leaves above
    it).  The first period is dropped as a transient when there are three or more.
``nonlinear``
    Otherwise the BLA residual is refitted with a polynomial NFIR (nonlinear finite impulse
    response) model: a multi-input FIR whose inputs are ``u`` (``L`` taps, as the BLA), and
    ``u^2, u^3`` (Hammerstein terms) and ``y(k-1)^2, y(k-1)^3`` (feedback nonlinearities such as
    a cubic stiffness, ``y = G (u - k3 x^3)``), each with ``NL_TAPS`` taps.  The polynomial
    terms are kept only when they lower the two-fold cross-validated residual (fit on one half,
    predict the other, both ways); the noise is then their residual, scaled by ``N / (N - p)``
    for the ``p`` fitted coefficients (counted as the kept rows' share of the hat matrix's trace,
:func:`kept_dof`).  A nonlinearity that this basis cannot follow (much
    stronger, or a longer memory than ``NL_TAPS`` samples) stays counted as noise: the
    distortion is then a lower bound.
``linear``
    Below :data:`NL_MIN_SAMPLES` samples (and no periods) the noise is the BLA floor itself:
    no distortion can be told from noise.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy import linalg, signal

from morbench.core.errors import MorbenchError

__all__ = ["NL_MIN_SAMPLES", "NL_TAPS", "NOISE_METHODS", "PERIOD_TOL", "check_periods",
           "detect_period", "noise_residuals", "nonlinear_residual", "periodic_residual",
           "realizations_levels"]

NL_TAPS = 8  # lags of each polynomial regressor (its own memory beyond the fixed filters)
NL_MIN_SAMPLES = 512  # fewer samples: no nonlinear-residual noise estimate
PERIOD_TOL = 1e-3  # input mismatch between periods, relative to its variance (-30 dB)
MIN_PERIOD = 8  # samples
NOISE_METHODS = ("auto", "periodic", "nonlinear", "linear")


def _center(x: np.ndarray) -> np.ndarray:
    x = x - x.mean()
    s = float(np.std(x))
    return x / s if s > 0 else x


def _mismatch(u: np.ndarray, n: int) -> float:
    """Mean squared change of ``u`` over a shift of ``n`` samples, relative to its variance."""
    var = float(np.mean(np.var(u, axis=0)))
    if var <= 0:
        return math.inf
    d = u[n:] - u[:-n]
    return float(np.mean(d**2)) / var


def detect_period(u: np.ndarray, tol: float = PERIOD_TOL) -> int | None:
    """The shortest period (samples) with which the input repeats, or None.

    A lag ``n`` (``MIN_PERIOD <= n <= N/2``) is a period when the input changes over ``n``
    samples by less than ``tol`` of its variance (mean square) and the input varies within one
    period (a constant input is not periodic).  All lags are scored at once from the FFT
    autocorrelation.
    """
    u = np.asarray(u, dtype=float).reshape(u.shape[0], -1)
    N = u.shape[0]
    if N < 2 * MIN_PERIOD:
        return None
    uc = u - u.mean(axis=0)
    var = float(np.sum(np.var(uc, axis=0)))
    if var <= 0:
        return None
    nf = 1 << int(math.ceil(math.log2(2 * N)))
    F = np.fft.rfft(uc, nf, axis=0)
    c = np.fft.irfft(np.abs(F) ** 2, nf, axis=0).sum(axis=1)[: N // 2 + 1]
    sq = np.cumsum(np.sum(uc**2, axis=1))
    lags = np.arange(MIN_PERIOD, N // 2 + 1)
    tail = sq[-1] - sq[lags - 1]  # sum_{k >= n} u_k^2
    head = sq[N - lags - 1]  # sum_{k < N - n} u_k^2
    d = (tail + head - 2 * c[lags]) / ((N - lags) * var)
    hit = np.nonzero(d < tol)[0]
    for i in hit:
        n = int(lags[i])
        if float(np.sum(np.var(uc[:n], axis=0))) > 0.25 * var:
            return n
    return None


def check_periods(u: np.ndarray, periods: int) -> int:
    """Samples per period for the claim "the record holds ``periods`` periods"; refuses a claim
    the input does not bear out (one clear :class:`MorbenchError`)."""
    u = np.asarray(u, dtype=float).reshape(u.shape[0], -1)
    N = u.shape[0]
    try:
        P = int(str(periods).strip()) if isinstance(periods, str) else int(periods)
    except (TypeError, ValueError):
        raise MorbenchError(f"--periods must be a whole number of periods, got '{periods}'"
                            ) from None
    if (not isinstance(periods, str) and P != periods) or P < 2:
        raise MorbenchError(f"--periods {periods}: give the number of input periods in the "
                            "record, at least 2 (the noise is their period-to-period variance)")
    if N % P:
        raise MorbenchError(f"--periods {P}: the record's {N} samples are not {P} equal periods "
                            f"({N} is not a multiple of {P}); give the number of whole periods "
                            "or cut the record to them")
    n = N // P
    if n < MIN_PERIOD:
        raise MorbenchError(f"--periods {P}: periods of {n} samples are too short (need >= "
                            f"{MIN_PERIOD}); data too short for the periodic noise estimate")
    mis = _mismatch(u, n)
    if not mis < PERIOD_TOL:
        raise MorbenchError(
            f"--periods {P}: the input is not {P}-periodic (it changes by "
            f"{10 * math.log10(mis) if mis > 0 else -math.inf:.1f} dB of its variance from one "
            f"{n}-sample period to the next; periodic means below "
            f"{10 * math.log10(PERIOD_TOL):.0f} dB); drop --periods to estimate the noise "
            "without periods")
    return n


def periodic_residual(y: np.ndarray, n: int) -> tuple[np.ndarray, int, bool]:
    """Period-to-period deviations of one output, scaled so that their mean square is the
    unbiased noise variance; (residual, periods used, first period dropped)."""
    P = y.size // n
    drop = P >= 3
    Y = y[: P * n].reshape(P, n)[1 if drop else 0:]
    Pu = Y.shape[0]
    dev = (Y - Y.mean(axis=0)) * math.sqrt(Pu / (Pu - 1))
    return dev.ravel(), Pu, drop


def normal_equations(z: np.ndarray, X: list[np.ndarray], taps: list[int]
                      ) -> tuple[np.ndarray, np.ndarray, float]:
    """R, r and z'z of the multi-input FIR z[k] = sum_i sum_a h_i[a] X_i[k - a], k < N (the
    signals are zero before the record): Toeplitz blocks from FFT correlations, minus the rows
    k >= N that the correlations also sum."""
    N = z.size
    nf = 1 << int(math.ceil(math.log2(2 * N)))
    Lmax = max(taps)
    off = np.concatenate([[0], np.cumsum(taps)])
    R = np.zeros((off[-1], off[-1]))
    r = np.zeros(off[-1])
    F = [np.fft.rfft(x, nf) for x in X]
    Fz = np.fft.rfft(z, nf)
    # tail rows k = N .. N + Lmax - 2: T_i[m, a] = X_i[N + m - a] (zero beyond the record)
    idx = N + np.arange(Lmax - 1)[:, None] - np.arange(Lmax)[None, :]
    tails = [np.where(idx < N, x[np.minimum(idx, N - 1)], 0.0) for x in X]
    for i in range(len(X)):
        c = np.fft.irfft(Fz * np.conj(F[i]), nf)
        r[off[i]:off[i + 1]] = c[: taps[i]]
        for j in range(i, len(X)):
            c = np.fft.irfft(F[i] * np.conj(F[j]), nf)  # sum_k X_i[k + tau] X_j[k]
            lag = np.arange(taps[j])[None, :] - np.arange(taps[i])[:, None]
            blk = c[lag % nf]  # sum_k X_i[k - a] X_j[k - b], all k
            blk = blk - tails[i][:, : taps[i]].T @ tails[j][:, : taps[j]]
            R[off[i]:off[i + 1], off[j]:off[j + 1]] = blk
            if j != i:
                R[off[j]:off[j + 1], off[i]:off[i + 1]] = blk.T
    return R, r, float(z @ z)


def ridge_solve(R: np.ndarray, r: np.ndarray) -> np.ndarray:
    ridge = 1e-6 * float(np.trace(R)) / max(1, R.shape[0])
    return linalg.solve(R + ridge * np.eye(R.shape[0]), r, assume_a="pos")


def head_rows(X: list[np.ndarray], taps: list[int], rows: int) -> np.ndarray:
    """The first ``rows`` rows of the multi-input FIR regression matrix of
    :func:`normal_equations` (``X_i[k - a]``, zero before the record)."""
    cols = []
    for x, t in zip(X, taps, strict=True):
        k = np.arange(rows)[:, None] - np.arange(t)[None, :]
        cols.append(np.where(k >= 0, x[np.maximum(k, 0)], 0.0))
    return np.hstack(cols)


def kept_dof(R: np.ndarray, head: np.ndarray) -> float:
    """Degrees of freedom a least-squares fit with Gram matrix ``R`` (ridge as :func:`ridge_solve`)
    takes from the rows it keeps, all rows but ``head`` (the first ones, dropped as the
    unknown initial state): ``tr(H_kept) = tr(S^-1 R) - tr(S^-1 head' head)``, ``S = R +
    ridge I``, the kept part of the hat matrix's trace.

    The residual of pure noise over the kept rows then has expectation ``sigma^2 (n_kept -
    tr(H_kept))``.  Counting every coefficient instead (``n_kept - p``) over-corrects when the
    regressors span fewer directions than they have columns: a multisine of 40 lines drives an
    ``L``-tap FIR through about 80 directions only, so the old ``N/(N - L)`` scaling read the
    noise 0.5 dB high on the 3000-sample records of ``iterate_cases`` (``L`` = 375).
    """
    P = R.shape[0]
    ridge = 1e-6 * float(np.trace(R)) / max(1, P)
    c = linalg.cho_factor(R + ridge * np.eye(P))
    Sinv = linalg.cho_solve(c, np.eye(P))
    return max(0.0, float(np.sum(Sinv * R)) - float(np.sum(Sinv * (head.T @ head))))


def _rss(R: np.ndarray, r: np.ndarray, zz: float, h: np.ndarray) -> float:
    return max(zz - 2 * float(h @ r) + float(h @ R @ h), 0.0)


def bla_impulse(y: np.ndarray, u: np.ndarray, taps: int) -> np.ndarray | None:
    """The ``taps``-tap FIR best linear approximation of a SISO u -> y (Wiener-Hopf
    equations, Toeplitz solve); None for several inputs."""
    if u.ndim > 1 and u.shape[1] != 1:
        return None
    u = u.reshape(-1) - u.mean()
    R, r, _ = normal_equations(y - y.mean(), [u], [int(taps)])
    return linalg.solve_toeplitz(R[:, 0] + 1e-12 * R[0, 0], r)


def nonlinear_residual(z: np.ndarray, y: np.ndarray, u: np.ndarray, taps: int,
                       filters: list[tuple[np.ndarray, np.ndarray]] | None = None,
                       nl_taps: int = NL_TAPS) -> dict[str, Any]:
    """Cross-validated polynomial NFIR refit of the BLA target ``z`` (``y`` or the model's
    residual); see the module docstring.

    Each polynomial signal ``s`` (``u^2, u^3, y(k-1)^2, y(k-1)^3``) enters through ``nl_taps``
    lags of itself and of ``s`` passed through each of ``filters`` (``(b, a)`` of
    ``scipy.signal.lfilter``: the BLA's FIR and the compared model's linear part), so that a
    nonlinearity inside long linear dynamics (a cubic stiffness, ``y = G (u - k3 x^3)``) needs
    few coefficients: a parallel Wiener-Hammerstein basis with fixed linear blocks.

    Returns ``{"residual", "kept", "cv_linear", "cv_nonlinear", "params"}``: the residual (the
    first ``taps`` samples dropped, scaled by ``sqrt(N / (N - p))``) when the polynomial terms
    lowered the cross-validated residual (``kept``), else None.
    """
    N = z.size
    u = np.asarray(u, dtype=float).reshape(N, -1)
    lin = [u[:, i] - u[:, i].mean() for i in range(u.shape[1])]
    y1 = np.concatenate([[y[0]], y[:-1]])  # y(k-1): the current noise sample stays out
    poly = []
    for sig, now in [*((u[:, i], u[:, i]) for i in range(u.shape[1])), (y1, y)]:
        feedback = now is y
        for k in (2, 3):
            poly.append(_center(_center(sig) ** k))
            cur = _center(_center(now) ** k)
            for b, a in filters or []:
                b = np.array(b, dtype=float)
                if feedback:  # strictly causal: y(k)'s own noise stays out of its regressor
                    b[0] = 0.0
                poly.append(_center(signal.lfilter(b, a, cur)))
    L = int(taps)
    Ln = int(max(2, min(nl_taps, L, N // (8 * len(poly)))))
    X = lin + poly
    tp = [L] * len(lin) + [Ln] * len(poly)
    zc = z - z.mean()
    h2 = N // 2
    parts = [normal_equations(zc[:h2], [x[:h2] for x in X], tp),
             normal_equations(zc[h2:], [x[h2:] for x in X], tp)]
    nlin = L * len(lin)
    cv = {}
    for name, k in (("linear", nlin), ("nonlinear", sum(tp))):
        err = 0.0
        for a, b in ((0, 1), (1, 0)):
            Ra, ra, _ = parts[a]
            Rb, rb, zzb = parts[b]
            h = ridge_solve(Ra[:k, :k], ra[:k])
            err += _rss(Rb[:k, :k], rb[:k], zzb, h)
        cv[name] = err / N
    out: dict[str, Any] = {"residual": None, "kept": cv["nonlinear"] < cv["linear"],
                           "cv_linear": cv["linear"], "cv_nonlinear": cv["nonlinear"],
                           "params": sum(tp), "nl_taps": Ln}
    if not out["kept"]:
        return out
    R = parts[0][0] + parts[1][0]
    r = parts[0][1] + parts[1][1]
    h = ridge_solve(R, r)
    off = np.concatenate([[0], np.cumsum(tp)])
    fit = np.zeros(N)
    for i, x in enumerate(X):
        fit += signal.oaconvolve(x, h[off[i]:off[i + 1]])[:N]
    res = zc - fit
    drop = L if N - L >= 64 else 0
    dof = kept_dof(R, head_rows(X, tp, drop)) if drop else float(sum(tp))
    out["residual"] = res[drop:] * math.sqrt((N - drop) / max(1.0, N - drop - dof))
    return out


def noise_residuals(y: np.ndarray, u: np.ndarray, floor: dict[str, Any],
                    method: str = "auto", periods: int | None = None,
                    filters: list[tuple[np.ndarray, np.ndarray]] | None = None
                    ) -> dict[str, Any]:
    """The noise residual of each output (its mean square is the noise power) and the method.

    Parameters
    ----------
    y : (N, p) output; u : (N, m) input.
    floor : :func:`morbench.diagnosis.compare.noise_floor` (the BLA floor, its targets, taps).
    method : ``auto`` (periodic when the input repeats, else nonlinear, else linear),
        ``periodic``, ``nonlinear`` or ``linear`` (the noise is the BLA floor).
    periods : the number of input periods in the record (a claim, checked: refused when the
        input is not that periodic); implies ``periodic``.
    filters : extra fixed linear blocks ``(b, a)`` for the polynomial terms (the compared
        model's linear part, discretized); the BLA FIR is always one.

    Returns
    -------
    dict
        ``residuals`` (list, or None when no estimate), ``method`` (``periodic``,
        ``nonlinear``, ``linear`` or None), ``description`` (how, in words), ``period``
        (samples) and ``periods_used`` for ``periodic``; ``note`` why none.
    """
    N = y.shape[0]
    m, n = _method_and_period(method, periods, u)
    if n is not None:
        return _periodic(y, n)
    if floor.get("residuals") is None:
        if m == "nonlinear":
            raise MorbenchError(f"--noise-method nonlinear: data too short ({N} samples; the "
                                f"nonlinear noise estimate needs >= {NL_MIN_SAMPLES})")
        return {"residuals": None, "method": None, "description": None,
                "note": floor.get("note")}
    if m == "linear" or (m == "auto" and N < NL_MIN_SAMPLES):
        return {"residuals": floor["residuals"], "method": "linear",
                "description": "the best-linear floor itself (no nonlinear estimate"
                + (f" below {NL_MIN_SAMPLES} samples)" if m == "auto" else ", as asked)"),
                "note": None}
    if N < NL_MIN_SAMPLES:
        raise MorbenchError(f"--noise-method nonlinear: data too short ({N} samples; the "
                            f"nonlinear noise estimate needs >= {NL_MIN_SAMPLES})")
    return _nonlinear(y, u, floor, filters)


def _method_and_period(method: str, periods: int | None, u: np.ndarray) -> tuple[str, int | None]:
    """The noise method asked (checked) and the input's period (claimed, checked, or found)
    where the periodic estimate applies."""
    m = str(method or "auto").strip().lower()
    if m not in NOISE_METHODS:
        raise MorbenchError(f"--noise-method '{method}': choose one of "
                            f"{', '.join(NOISE_METHODS)}")
    n = None
    if periods is not None:
        if m not in ("auto", "periodic"):
            raise MorbenchError(f"--periods with --noise-method {m}: the periods give the "
                                "periodic noise estimate; drop one of the two")
        n = check_periods(u, periods)
        m = "periodic"
    elif m in ("auto", "periodic"):
        n = detect_period(u)
        if n is None and m == "periodic":
            raise MorbenchError("--noise-method periodic: the input does not repeat (no period "
                                f"of >= {MIN_PERIOD} samples, twice or more in the record, with "
                                f"a mismatch below {10 * math.log10(PERIOD_TOL):.0f} dB); give "
                                "periodic data or choose nonlinear")
    return m, n


def _periodic(y: np.ndarray, n: int) -> dict[str, Any]:
    """The periodic noise estimate: period-to-period variance, output by output."""
    p = y.shape[1]
    res, used, drop = [], 0, False
    for j in range(p):
        r, used, drop = periodic_residual(y[:, j], n)
        res.append(r)
    return {"residuals": res, "method": "periodic", "period": n, "periods_used": used,
            "description": (f"period-to-period variance over {used} periods of {n} samples"
                            f"{' (first period dropped as transient)' if drop else ''}"),
            "note": None}


def _nonlinear(y: np.ndarray, u: np.ndarray, floor: dict[str, Any],
               filters: list[tuple[np.ndarray, np.ndarray]] | None) -> dict[str, Any]:
    """The nonlinear noise estimate: the polynomial NFIR residual of each output, two-fold
    cross-validated (the best-linear floor where its terms do not help)."""
    p = y.shape[1]
    res, kept, info = [], [], None
    for j in range(p):
        filt = [] if filters is None else list(filters)
        h = bla_impulse(y[:, j], u, floor["taps"])
        if h is not None:
            filt.append((h, np.array([1.0])))
        best = None
        for z in floor["targets"][j]:  # the BLA's target first, then the other base
            info = nonlinear_residual(z, y[:, j], u, floor["taps"], filt)
            if info["kept"] and (best is None or np.mean(info["residual"] ** 2)
                                 < np.mean(best["residual"] ** 2)):
                best = info
        kept.append(best is not None)
        res.append(floor["residuals"][j] if best is None else best["residual"])
    how = ("polynomial NFIR residual (u; u^2, u^3, y(k-1)^2, y(k-1)^3 each direct and through "
           f"the BLA{' and the model' if filters else ''}, {info['nl_taps']} lags), "
           "two-fold cross-validated: "
           + ("terms kept" if all(kept) else "terms kept for some outputs" if any(kept)
              else "terms did not help, so the noise is the best-linear floor"))
    return {"residuals": res, "method": "nonlinear", "description": how, "kept": kept,
            "note": None}


def levels(py: float, p_bla: float | None, p_noise: float | None) -> dict[str, Any]:
    """The three levels from powers: output ``py``, BLA floor ``p_bla``, noise ``p_noise``.

    The noise is capped at the BLA floor (a linear correction cannot explain noise); the
    distortion power is their difference.  ``limited_by`` is ``nonlinear distortion`` when it
    exceeds the noise (the floor more than 3 dB above the noise).
    """
    def db(a: float, b: float) -> float | None:
        if not (a > 0):
            return None
        return math.inf if b <= 0 else 10 * (math.log10(a) - math.log10(b))

    if p_bla is None:
        return {"noise_ceiling_db": None, "bla_ceiling_db": None,
                "nonlinear_distortion_db": None, "distortion_over_noise_db": None,
                "limited_by": None}
    pn = p_bla if p_noise is None else min(p_noise, p_bla)
    pd = max(p_bla - pn, 0.0)
    over = db(p_bla, pn) or 0.0
    return {"noise_ceiling_db": db(py, pn), "bla_ceiling_db": db(py, p_bla),
            "nonlinear_distortion_db": db(py, pd) if pd > 0 else math.inf,
            "distortion_over_noise_db": over,
            "limited_by": "nonlinear distortion" if pd > pn else "noise"}


def realizations_levels(records: list[tuple[np.ndarray, np.ndarray]], periods: int
                        ) -> dict[str, Any]:
    """The three levels from several records of one multisine (random-phase realizations),
    each holding ``periods`` periods: Pintelon and Schoukens' robust BLA (*System
    Identification: A Frequency Domain Approach*, 2nd ed., sec. 3.4; Schoukens, Vaes and
    Pintelon, IEEE CSM 2016).

    Per realization ``m`` and DFT line ``k`` of one period: the period means
    ``U_m(k), Y_m(k)`` and the period-to-period noise variance ``s2_m(k)``; on excited lines
    ``G_m = Y_m / U_m`` and ``G_BLA = mean_m G_m``.  Powers (one period, time-domain
    equivalent, all lines): noise ``sum s2``; nonlinear distortion ``sum_excited |Y_m - G_BLA
    U_m|^2 M / (M - 1) + sum_unexcited |Y_m|^2``, less the noise left in the period means
    (``sum s2 / P``); output ``sum |Y_m|^2`` less the same.  Returns :func:`levels` plus
    ``method`` (``realizations``), ``g_bla`` (excited lines), ``g_bla_std`` (its total
    standard deviation: noise and distortion, from the realization spread),
    ``g_bla_noise_std`` (noise alone) and ``lines``.

    Raises
    ------
    MorbenchError
        Fewer than 2 records or 2 periods, records of unequal length, or an input that is not
        ``periods``-periodic in some record.
    """
    M = len(records)
    if M < 2:
        raise MorbenchError("give at least 2 records (multisine realizations): their spread is "
                            "the nonlinear distortion")
    n = None
    Us, Ys, S2 = [], [], []
    for i, (u, y) in enumerate(records):
        u = np.asarray(u, dtype=float).reshape(-1)
        y = np.asarray(y, dtype=float).reshape(-1)
        if u.size != y.size:
            raise MorbenchError(f"record {i + 1}: u has {u.size} samples, y {y.size}")
        ni = check_periods(u[:, None], periods)
        if n is not None and ni != n:
            raise MorbenchError(f"record {i + 1}: periods of {ni} samples, record 1 of {n}; "
                                "give realizations of one multisine (same period)")
        n = ni
        Pu = y.size // n
        drop = 1 if Pu >= 3 else 0
        Uf = np.fft.rfft(u.reshape(Pu, n)[drop:], axis=1)
        Yf = np.fft.rfft(y.reshape(Pu, n)[drop:], axis=1)
        Us.append(Uf.mean(axis=0))
        Ys.append(Yf.mean(axis=0))
        S2.append(np.sum(np.abs(Yf - Yf.mean(axis=0)) ** 2, axis=0) / (Yf.shape[0] - 1))
    P = Yf.shape[0]
    U, Y, s2 = np.array(Us), np.array(Ys), np.array(S2)
    w = np.full(U.shape[1], 2.0)  # one-sided spectrum weights (DC and Nyquist once)
    w[0] = 0.0  # the mean is not compared
    if n % 2 == 0:
        w[-1] = 1.0
    amp = np.abs(U).max(axis=0)
    exc = amp > 1e-6 * amp.max()
    exc[0] = False
    G = Y[:, exc] / U[:, exc]
    g = G.mean(axis=0)
    g_std = np.sqrt(np.sum(np.abs(G - g) ** 2, axis=0) / (M * (M - 1)))
    g_nstd = np.sqrt(np.sum(s2[:, exc] / (P * np.abs(U[:, exc]) ** 2), axis=0)) / M
    noise = float(np.sum(w * s2))
    ys = Y[:, exc] - g * U[:, exc]
    dist = float(np.sum(w[exc] * np.abs(ys) ** 2) * M / (M - 1)
                 + np.sum(w[~exc] * np.abs(Y[:, ~exc]) ** 2)) - noise / P
    py = float(np.sum(w * np.abs(Y) ** 2)) - noise / P
    out = levels(py, noise + max(dist, 0.0), noise)
    out.update({"method": "realizations", "records": M, "periods_used": P, "period": n,
                "lines": np.nonzero(exc)[0], "g_bla": g, "g_bla_std": g_std,
                "g_bla_noise_std": g_nstd,
                "description": (f"robust BLA: {M} realizations x {P} periods of {n} samples; "
                                "noise from the period-to-period variance, distortion from "
                                "the realization-to-realization spread")})
    return out


#: What the text output says the several-records method is.
REALIZATIONS_DESCRIPTION = ("robust BLA over several records of one multisine: noise from the "
                            "period-to-period variance, distortion from the realization spread")


def apply_realizations(summary: dict[str, Any], records: list[tuple[np.ndarray, np.ndarray]],
                       periods: int) -> dict[str, Any]:
    """``summary`` (a ``compare`` summary of the first record) with its overall three levels
    taken from :func:`realizations_levels` over ``records`` (the first record included).

    The per-band levels stay those of the first record; ``summary["realizations"]`` holds the
    robust-BLA numbers and the record count.  Returns a new dict; ``summary`` is not modified.
    """
    r = realizations_levels(records, periods)
    keys = ("noise_ceiling_db", "bla_ceiling_db", "nonlinear_distortion_db",
            "distortion_over_noise_db", "limited_by")
    out = dict(summary)
    out.update({k: r[k] for k in keys})
    out["noise_ceiling_method"] = "realizations"
    out["noise_ceiling_description"] = REALIZATIONS_DESCRIPTION
    out["realizations"] = {"records": len(records), "periods": periods,
                           "period": int(r["period"]), "periods_used": int(r["periods_used"]),
                           **{k: r[k] for k in keys}}
    if r["limited_by"] == "nonlinear distortion":
        verdict = (f"Nonlinear distortion, not noise, limits any linear model: over "
                   f"{len(records)} realizations the best linear approximation reaches "
                   f"{r['bla_ceiling_db']:.1f} dB while the noise allows "
                   f"{r['noise_ceiling_db']:.1f} dB (robust BLA).")
    else:
        verdict = (f"Noise, not nonlinear distortion, limits the model: over {len(records)} "
                   f"realizations the distortion is {r['distortion_over_noise_db']:.1f} dB "
                   f"over the noise (robust BLA); the noise allows "
                   f"{r['noise_ceiling_db']:.1f} dB.")
    out["levels_verdict"] = verdict
    return out
