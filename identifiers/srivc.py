"""``srivc``: Young's simplified refined instrumental variable method for continuous-time
transfer functions.

The model ``A(s) x = B(s) u``, ``y = x + e`` (white output noise).  Given the estimate
``A_j, B_j`` of iteration ``j``, every signal is prefiltered by ``1 / A_j(s)`` — which both gives
the time derivatives the continuous-time regression needs and is the optimal prefilter when the
noise is white — and the instrument is the auxiliary model's noise-free output
``x_hat = B_j / A_j u`` filtered the same way:

    y_f^(n) = -sum_{i<n} a_i y_f^(i) + sum_{i<=m} b_i u_f^(i) + sum_{k<n} c_k g_k + noise,
    theta_{j+1} = (sum zeta phi^T)^-1 sum zeta y_f^(n),

with ``phi = [-y_f^(i); u_f^(i); g_k]`` and ``zeta = [-x_hat_f^(i); u_f^(i); g_k]`` (Young and
Jakeman 1980, §3, the SRIVC algorithm; Garnier and Young 2004, §IV.B; Young 2008).

The initial state.  Laplace-transforming ``A(s) x = B(s) u`` from a state that is not at rest
adds a polynomial ``C(s) = sum_{k<n} c_k s^k`` of the initial conditions of y and u (the
derivative theorem; Young's CAPTAIN note of 2012 on ``rivcbj`` starts from the same
transform)::

    A(s) Y(s) = B(s) U(s) + C(s),    y = B/A u + C/A delta + e.                       (A)

Prefiltered by ``1 / A_j``, ``C`` enters the regression as ``sum c_k g_k``, ``g_k`` the impulse
responses of ``s^k / A_j(s)``.  ``x0="estimate"`` (the default) estimates ``c`` in the
regression *and* carries it into the auxiliary model, ``x_hat = B_j/A_j u + C_j/A_j delta``, so
the instruments ``-s^i / A_j x_hat`` are ``d y / d a_i`` of the whole model (A), free response
included.  This is Young's treatment of the initial condition as one more input of a common-
denominator model (CAPTAIN: "estimate them by using the multiple input option"): the
fixed-point equations ``sum zeta (y - x_hat) = 0`` are then the first-order conditions of
output-error ML with a free initial state, the estimator ``oe`` computes (up to the hold taken
for ``x_hat`` when it is filtered; measured: ``oe``'s estimate to 0.006 of its std under ZOH,
an independent ``lsim`` ML's to 0.008 std under FOH).  Without ``C`` in ``x_hat``
(``x0="regression"``, the former method) the instruments miss ``-s^i C / A^2``: the
estimate is then the one of the same record from rest, and it loses the information the free
response carries about the poles (on Shen §2.4 with a random X0, 3-8 % of the Fisher
information; docs/identification.md, "SRIVC and the initial state").  ``x0="zero"`` is the plain
method for a record that starts at rest.  The default is "estimate" always, as for ``oe`` and
``tfest`` with ``InitialCondition="estimate"``: the n nuisance columns cost nothing measurable
when the record does start at rest (X0 = 0 on Shen §2.4: equal to ``oe`` to 0.2 %), and whether
it does is not known from the data.  (CONTSID's ``srivc`` drops a transient instead: its
starting index ``n0``/``T0``.)  At convergence the estimate satisfies the output-error ML
first-order conditions, so it is asymptotically efficient under white noise (Young 2008; Pan,
Gonzalez, Welsh and Rojas 2020 prove its consistency).

Covariance: Young's ``sigma^2 (sum zeta zeta^T)^-1`` (Young 2008, the RIVC covariance; the
Gauss-Newton covariance of (A) with ``zeta = d y / d (theta, c)``), its ``theta`` block: ``c``
is a nuisance.  Its ``a`` columns are the sensitivities of (A) computed exactly under the hold
(:func:`_sensitivities`), not the filtered sampled instruments.  ``sigma^2`` is the variance of
``y - x_hat`` with the fitted free response removed (formerly the transient was counted
as noise, and the 95 % intervals covered 0.99 on Shen §2.4 with a random X0).

The filters are simulated exactly for a piecewise-linear signal between samples (FOH,
``intersample="foh"``) or a held one (``"zoh"``): one matrix exponential per iteration and a
state recursion over all signals at once.  The first iterate starts from a stable ``awls``
estimate (through the core, :func:`morbench.fit.start_model`); the CONTSID
toolbox starts from an SVF-IV estimate instead.

References
----------
P. C. Young and A. J. Jakeman, "Refined instrumental variable methods of recursive time-series
analysis, Part III. Extensions", Int. J. Control 31(4), 741-764, 1980.
H. Garnier and P. C. Young, "Time-domain approaches to continuous-time model identification of
dynamical systems from sampled data", Proc. American Control Conference, 2004, 667-672.
P. C. Young, "Estimating models with significant initial conditions", CAPTAIN toolbox
technical note, 18 October 2012 (captaintoolbox.co.uk).
P. C. Young, "The refined instrumental variable method: unified estimation of discrete and
continuous-time transfer function models", J. Europeen des Systemes Automatises 42, 149-179, 2008.
S. Pan, R. A. Gonzalez, J. S. Welsh and C. R. Rojas, "Consistency analysis of the simplified
refined instrumental variable method for continuous-time systems", Automatica 113, 2020.
"""

from __future__ import annotations

import math
import warnings
from typing import Any

import control as ct
import numpy as np
import scipy.linalg as sla
from scipy import signal

from morbench.core.errors import MorbenchError, MorbenchWarning
from morbench.core.hold import check_hold
from morbench.core.plugins import Option
from morbench.identification.fit import start_model
from morbench.identification.mftspec import INTERSAMPLE
from morbench.identification.registry import IdentificationResult, IdentifierBase, param_names


def _companion(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``1 / A(s)``, ``a = [a_0..a_{n-1}]``: states ``[w^(n-1), ..., w]``, ``w = u / A``."""
    n = a.size
    Ac = np.zeros((n, n))
    Ac[0, :] = -a[::-1]
    Ac[1:, :-1] = np.eye(n - 1)
    B = np.zeros((n, 1))
    B[0, 0] = 1.0
    return Ac, B


def _markov(Phi: np.ndarray, G: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Numerators (n, n + 1) and denominator, in ``z^-1``, of the sequences ``Phi^k G``
    (k = 0, 1, ...) per state: ``lfilter(num[i], den, delta)`` is ``(Phi^k G)_i``.

    ``adj(qI - Phi) = sum_k q^(n-1-k) N_k`` with ``N_0 = I``, ``N_k = Phi N_{k-1} + c_k I``
    (Leverrier; ``c`` the characteristic polynomial) gives the numerators in one pass."""
    n = Phi.shape[0]
    c = np.poly(Phi)
    num = np.zeros((n, n + 1))
    Nk = np.eye(n)
    for k in range(n):
        num[:, k] = Nk @ G
        Nk = Phi @ Nk + c[k + 1] * np.eye(n)
    return num, c


def _filter(a: np.ndarray, h: float, X: np.ndarray, hold: str) -> np.ndarray:
    """``[s^(n) / A, s^(n-1) / A, ..., 1 / A]`` applied to the columns of ``X`` (N, k), from
    rest, exact for a FOH (or ZOH) signal.  Returns (n + 1, N, k): derivative order n..0.

    The sampled recursion ``z_{k+1} = Phi z_k + G0 x_k + G1 (x_{k+1} - x_k)``, ``z_0 = 0``, is
    run by ``scipy.signal.lfilter`` (its transfer function per state), the ``G1 x_0`` a
    transfer function would put at ``k = 0`` taken out again."""
    Ac, B = _companion(a)
    n = a.size
    M = np.zeros((n + 2, n + 2))
    M[:n, :n], M[:n, n:n + 1] = Ac, B
    M[n, n + 1] = 1.0 / h
    E = sla.expm(M * h)
    Phi, G0, G1 = E[:n, :n], E[:n, n], E[:n, n + 1]
    if hold != "foh":
        G1 = np.zeros(n)
    n0, den = _markov(Phi, G0 - G1)
    n1, _ = _markov(Phi, G1)
    N = X.shape[0]
    delta = np.zeros(N)
    delta[0] = 1.0
    Z = np.empty((n, N, X.shape[1]))
    Xd = np.vstack([np.zeros((1, X.shape[1])), X[:-1]])  # x_{k-1}: z_k sums up to x_{k-1}
    for i in range(n):
        # z_k = sum_j (Phi^j (G0 - G1))_i x_{k-1-j} + sum_j (Phi^j G1)_i x_{k-j} - (Phi^k G1)_i x_0
        Z[i] = signal.lfilter(n0[i], den, Xd, axis=0) + signal.lfilter(n1[i], den, X, axis=0) \
            - np.outer(signal.lfilter(n1[i], den, delta), X[0])
    top = X - np.einsum("i,ijk->jk", a[::-1], Z)  # w^(n) = x - sum a_i w^(i)
    return np.concatenate([top[None], Z], axis=0)


def _impulses(a: np.ndarray, h: float, N: int) -> np.ndarray:
    """(N, n) impulse responses of ``s^k / A(s)``, k = n-1..0: the filter's free responses."""
    Ac, B = _companion(a)
    num, den = _markov(sla.expm(Ac * h), B[:, 0])
    delta = np.zeros(N)
    delta[0] = 1.0
    return np.column_stack([signal.lfilter(num[i], den, delta) for i in range(a.size)])


def _free_coefficients(a: np.ndarray, b: np.ndarray, h: float, u: np.ndarray, y: np.ndarray,
                       hold: str) -> np.ndarray:
    """Least-squares ``c`` of the free response ``sum_k c_k g_k`` (:func:`_impulses`) in
    ``y - B / A u``: the starting initial-condition polynomial of the auxiliary model."""
    G = _impulses(a, h, u.size)
    return np.linalg.lstsq(G, y - _simulate(a, b, h, u, hold), rcond=None)[0]


def _sensitivities(a: np.ndarray, b: np.ndarray, c: np.ndarray | None, h: float,
                   u: np.ndarray, hold: str) -> np.ndarray:
    """(N, n) ``d y / d a_i`` of ``y = B/A u + C/A delta`` (``c`` the coefficients of ``C``,
    ascending, or None), exact under the input's hold: ``-s^i B / A^2 u - s^i C / A^2 delta``,
    the input filtered by ``s^k / A^2`` (:func:`_filter`) and the impulse responses of
    ``s^k / A^2`` (:func:`_impulses`).  Filtering the sampled ``x_hat`` by ``s^i / A``, as the
    instruments do, takes ``x_hat`` as held (or piecewise linear) between samples: an O(dt)
    (O(dt^2)) error that made the ZOH covariance 6-21 % off on a third-order plant."""
    n = a.size
    a2 = np.convolve(np.r_[a, 1.0], np.r_[a, 1.0])[:-1]  # A^2, ascending, monic dropped
    F = _filter(a2, h, u[:, None], hold)[:, :, 0]  # row 2n - k: s^k / A^2 u
    G2 = _impulses(a2, h, u.size) if c is not None else None  # column 2n-1-k: s^k / A^2 delta
    cols = []
    for i in range(n):
        d = -sum(b[j] * F[2 * n - (i + j)] for j in range(b.size))
        if c is not None:
            d = d - sum(c[k] * G2[:, 2 * n - 1 - (i + k)] for k in range(c.size))
        cols.append(d)
    return np.column_stack(cols)


def _simulate(a: np.ndarray, b: np.ndarray, h: float, u: np.ndarray, hold: str) -> np.ndarray:
    """``B(s) / A(s) u`` from rest (``b = [b_0..b_m]``, ``m <= n``)."""
    F = _filter(a, h, u[:, None], hold)[:, :, 0]  # rows: s^n/A u ... 1/A u
    n = a.size
    return sum(b[i] * F[n - i] for i in range(b.size))


def _iv_solve(a: np.ndarray, b: np.ndarray, c: np.ndarray | None, h: float, u: np.ndarray,
              y: np.ndarray, nb: int, hold: str, aux_ic: bool, with_ic: bool) -> np.ndarray:
    """One SRIVC step: prefilter by ``1 / A_j``, solve ``sum zeta phi^T x = sum zeta y_f^(n)``.

    Returns ``x = [a; b; c]`` (``c`` only when the regression carries the initial condition).
    """
    n = a.size
    G = _impulses(a, h, y.size) if with_ic else None
    xh = _simulate(a, b, h, u, hold)
    if aux_ic:
        xh = xh + G @ c  # (A): the free response of the estimated C(s)
    F = _filter(a, h, np.column_stack([y, u, xh]), hold)  # (n+1, N, 3)
    yf, uf, xf = F[:, :, 0], F[:, :, 1], F[:, :, 2]
    # derivative order i sits at row n - i
    cols_phi = [-yf[n - i] for i in range(n)] + [uf[n - i] for i in range(nb + 1)]
    cols_zeta = [-xf[n - i] for i in range(n)] + [uf[n - i] for i in range(nb + 1)]
    if with_ic:
        cols_phi += list(G.T)
        cols_zeta += list(G.T)
    Phi_, Zeta = np.column_stack(cols_phi), np.column_stack(cols_zeta)
    s = np.linalg.norm(Zeta, axis=0)
    s[s == 0] = 1.0
    lhs = (Zeta / s).T @ (Phi_ / s)
    try:
        return np.linalg.solve(lhs, (Zeta / s).T @ yf[0]) / s
    except np.linalg.LinAlgError:
        raise MorbenchError("the instrumental-variable equations are singular; the "
                            "input does not excite this order") from None


def _iterate(theta: np.ndarray, c: np.ndarray | None, h: float, u: np.ndarray, y: np.ndarray,
             n: int, nb: int, hold: str, x0: str, max_iter: int, tol: float
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool, int, list]:
    """The SRIVC iterations from ``theta`` until the relative step is at most ``tol``.

    An unstable iterate stops them at the last stable estimate (with a MorbenchWarning).

    Returns
    -------
    theta, a, b : the last accepted estimate and its denominator and numerator parts.
    converged, iterations, history : the stopping rule met, the number of steps, every step.
    """
    a, b = theta[:n], theta[n:]
    aux_ic = x0 == "estimate"  # the auxiliary model carries the initial condition
    with_ic = x0 != "zero"  # the regression carries the initial-condition terms
    converged, it, history = False, 0, []
    for step_no in range(1, max_iter + 1):
        it = step_no
        x = _iv_solve(a, b, c, h, u, y, nb, hold, aux_ic, with_ic)
        new = x[: n + nb + 1]
        step = float(np.linalg.norm(new - theta) / max(1.0, np.linalg.norm(new)))
        history.append(new.tolist())
        a_new = new[:n]
        if not np.all(np.real(np.roots(np.r_[1.0, a_new[::-1]])) < 0):
            # the next prefilter would be unstable: keep the last stable estimate
            warnings.warn("srivc: an iterate was unstable; stopped at the last stable one",
                          MorbenchWarning, stacklevel=3)
            break
        theta, a, b = new, a_new, new[n:]
        if aux_ic:
            c = x[n + nb + 1:]
        if step <= tol:
            converged = True
            break
    return theta, a, b, converged, it, history


def _fit_covariance(theta: np.ndarray, a: np.ndarray, b: np.ndarray, h: float, u: np.ndarray,
                    y: np.ndarray, n: int, nb: int, hold: str, x0: str
                    ) -> tuple[np.ndarray, float, np.ndarray, str]:
    """The residual of the fitted model and the IV covariance ``sigma^2 (Z^T Z)^-1``.

    Returns
    -------
    cov : the covariance of ``theta`` (NaN, with a ``MorbenchWarning`` naming why, when
        ``Z^T Z`` does not resolve it: :func:`information_covariance`).
    sigma2 : the output-noise variance.
    e : the residual, the fitted free response included.
    why : "" when the covariance is resolved, else the reason it is NaN.
    """
    aux_ic, with_ic, N = x0 == "estimate", x0 != "zero", y.size
    xh = _simulate(a, b, h, u, hold)
    G = _impulses(a, h, N) if with_ic else None
    c = None
    if aux_ic:
        # the residual of the fitted model, its free response included (the C(s) that
        # best explains y - B/A u): sigma^2 of the output noise, not of noise + transient
        c = np.linalg.lstsq(G, y - xh, rcond=None)[0]
        xh = xh + G @ c
    e = y - xh
    k = theta.size + (n if with_ic else 0)
    sigma2 = float(e @ e) / max(1, N - k)
    F = _filter(a, h, np.column_stack([u, xh]), hold)
    uf, xf = F[:, :, 0], F[:, :, 1]
    if x0 == "regression":  # the former method: its instruments
        cols = [-xf[n - i] for i in range(n)]
    else:  # d y / d a of the fitted model, exact under the hold
        cols = list(_sensitivities(a, b, c[::-1] if aux_ic else None, h, u,
                                   hold).T)  # c: s^(n-1) first
    cols += [uf[n - i] for i in range(nb + 1)]
    if with_ic:
        cols += list(G.T)
    cov, why = information_covariance(np.column_stack(cols), sigma2, theta.size)
    return cov, sigma2, e, why


#: Largest condition number of the column-scaled information matrix ``Z^T Z`` whose inverse
#: is taken as a covariance: at 1e12 the inverse keeps about four digits (``cond * eps``).
MAX_INFORMATION_CONDITION = 1e12


def information_covariance(Z: np.ndarray, sigma2: float, p: int) -> tuple[np.ndarray, str]:
    """The leading ``p x p`` block of ``sigma2 (Z^T Z)^-1`` (Young 2008, the RIVC covariance),
    or a NaN block with the reason when the information matrix does not resolve it.

    Returns
    -------
    cov : (p, p) array, all NaN when not resolved.
    why : "" when resolved; else why not: non-finite regressors, or ``Z^T Z`` singular to
        working precision (column-scaled condition number above
        :data:`MAX_INFORMATION_CONDITION`: a parameter the record does not identify, e.g. an
        over-parameterized model whose pole and zero cancel, or an input that does not excite
        the order).
    """
    nan = np.full((p, p), np.nan)
    if not (np.all(np.isfinite(Z)) and math.isfinite(sigma2)):
        return nan, "the sensitivities of the fitted model are not finite"
    M = Z.T @ Z
    d = np.sqrt(np.diag(M))
    if not np.all(d > 0):
        return nan, "a sensitivity column is zero: a parameter has no effect on the output"
    cond = float(np.linalg.cond(M / np.outer(d, d)))
    if not cond <= MAX_INFORMATION_CONDITION:
        return nan, (f"the information matrix is singular to working precision (condition "
                     f"number {cond:.1e} > {MAX_INFORMATION_CONDITION:.0e}): the record does "
                     "not identify every parameter; lower the order or the numerator degree, "
                     "or use an input that excites the order")
    try:
        inv = np.linalg.inv(M)
    except np.linalg.LinAlgError as err:
        return nan, f"the information matrix could not be inverted ({err})"
    return sigma2 * inv[:p, :p], ""


class SRIVC(IdentifierBase):
    name = "srivc"
    description = "Young's simplified refined instrumental variable method (CONTSID, tfest IV)"
    option_spec = {
        "intersample": INTERSAMPLE,
        "x0": Option("str", choices=("estimate", "zero", "regression"),
                     help="estimate the initial condition (default), assume rest, or "
                          "'regression': its terms in the IV regression only (the method "
                          "the former method; kept to reproduce docs/identification.md)"),
        "max_iter": Option("int", lo=1, hi=1000, help="iteration limit (default 30)"),
        "tol": Option("float", lo=0.0, lo_strict=True, help="relative step to stop (1e-8)"),
    }

    def identify(self, t: np.ndarray, u: np.ndarray, y: np.ndarray, order: int, *,
                 num_degree: int | None = None, intersample: str = "foh", x0: str = "estimate",
                 max_iter: int = 30, tol: float = 1e-8, **options: Any) -> IdentificationResult:
        n = int(order)
        nb = n - 1 if num_degree is None else int(num_degree)
        intersample = check_hold(intersample, auto=False)
        if x0 not in ("estimate", "zero", "regression"):
            raise MorbenchError(f"x0 must be 'estimate', 'zero' or 'regression', got {x0!r}")
        start = start_model(t, u, y, n, nb)
        t = np.asarray(t, dtype=float)
        u = np.asarray(u, dtype=float).reshape(-1)
        y = np.asarray(y, dtype=float).reshape(-1)
        h = float(t[1] - t[0])
        N = t.size
        theta = np.asarray(start.params, dtype=float)
        a, b = theta[:n], theta[n:]
        # the auxiliary model carries the initial condition only for x0="estimate"
        c = _free_coefficients(a, b, h, u, y, intersample) if x0 == "estimate" else None
        theta, a, b, converged, it, history = _iterate(
            theta, c, h, u, y, n, nb, intersample, x0, max_iter, tol
        )
        cov, sigma2, e, why = _fit_covariance(theta, a, b, h, u, y, n, nb, intersample, x0)
        notes = []
        if why:
            notes.append(f"srivc: no parameter covariance ({why}); it is left NaN, so the "
                         "run reports no standard errors and no coverage")
        if not converged:
            notes.append(f"srivc did not converge in {it} iterations")
        for note in notes:
            warnings.warn(note, MorbenchWarning, stacklevel=2)
        model = ct.tf(b[::-1], np.r_[1.0, a[::-1]])
        return IdentificationResult(
            model=model, params=theta.copy(), param_names=param_names(n, nb), covariance=cov,
            converged=converged, iterations=it, warnings=notes,
            info=dict(sigma2=sigma2, x0=x0, covariance=why or "resolved",
                      intersample=intersample, history=history,
                      start="awls (M = max(4 (n + m + 1), N / 16), stable)",
                      rmse=math.sqrt(float(e @ e) / N)),
        )
