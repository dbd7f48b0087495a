"""LS / WLS / AWLS modulating-function estimators (Shen 1993, ch. 2).

Model (eq. 2.1/2.37, descending coefficients, ``den[0] = 1``)::

    y^(n) + den[1] y^(n-1) + ... + den[n] y = num[0] u^(nb) + ... + num[nb] u

Modulating with the order-``p`` Fourier functions (eq. 2.4) gives, for
``m = 0..M``, the complex regression ``Y = Gamma theta + eps`` (eq. 2.8-2.15)
whose real and imaginary parts are stacked (eq. 2.95-2.97) and solved by
weighted least squares (eq. 2.98):

* ``method="ls"``: ``W_C = I``.
* ``method="wls"``: Algorithm 1, weights of Lemma 2 (eq. 2.32/2.36).
* ``method="awls"``: Algorithm 2, weights of Lemma 3 (eq. 2.46) re-evaluated
  at the latest estimate until ``||theta_i - theta_{i-1}|| <= mu``.
* ``stable=True``: Algorithm 3, unstable poles are mirrored into the left
  half plane after each estimate and the numerator re-estimated.
* ``exact_weights=True``: Lemma 4's separate ``W_R``/``W_I`` (eq. 2.82/2.83,
  equivalently 2.104/2.105) instead of the thesis' default ``W_R = W_I``.

Numerics: regressor columns of derivative order ``i`` are divided by
``ws**i`` (``ws`` = mid-band modulating frequency) -- i.e. the parameters are
estimated in the time scale ``ws t`` and unscaled afterwards -- and the
whitened columns are equilibrated and solved by QR least squares, so high
orders with ``M`` in the hundreds stay well conditioned.  Weights are banded
(:mod:`morbench.core.mft.weights`); whitening uses the banded Cholesky factor.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy import stats

from morbench.core.errors import MorbenchError
from morbench.core.mft.banded import modulation_matrix
from morbench.core.mft.modulation import (
    ModulationGrid,
    binomial_coefficients,
    fourier_integrals,
    modulation_grid,
)
from morbench.core.mft.weights import (
    BandedSPD,
    SpectralFactor,
    measurement_noise_spectrum,
    whiteners,
)
from morbench.core.record import sample_interval

__all__ = ["MFTResult", "mft_estimate", "mirror_unstable"]

_METHODS = ("ls", "wls", "awls")
_NOISES = ("output", "input", "both")


@dataclass(frozen=True)
class MFTResult:
    """Result of :func:`mft_estimate`.

    Attributes
    ----------
    num, den : descending coefficients, ``den[0] == 1``.
    method : ``"ls"``, ``"wls"`` or ``"awls"``.
    M : highest modulating index used.
    w0 : resolving frequency (rad/s).
    iterations : number of AWLS re-weightings (0 for LS/WLS).
    history : list of ``(theta, cost)`` per iteration, ``theta =
        concatenate([den[1:], num])`` (the first entry is the LS/WLS start).
    cost : final value of the joint cost ``J`` (eq. 2.91); for LS it is the
        unweighted residual sum of squares.
    dof : ``2 (M + 1) - n_params`` real equations minus parameters (Lemma 1).
    chi2_pvalue : ``P(chi2(dof) >= cost)`` (Lemma 1, eq. 2.19); only when the
        noise variance was given and the method is weighted, else ``nan``.
    converged : stopping rule met (always ``True`` for LS/WLS).
    mod_order : order ``p`` of the modulating functions.
    stability_constraint : whether Algorithm 3 (the stability constraint) was applied;
        not whether the model is stable.
    bandwidth_rule : how :func:`morbench.fit` chose M when none was given ("" otherwise).
    """

    num: np.ndarray
    den: np.ndarray
    method: str
    M: int
    w0: float
    iterations: int
    history: list = field(repr=False)
    cost: float
    dof: int
    chi2_pvalue: float
    converged: bool
    mod_order: int = 0
    stability_constraint: bool = False
    bandwidth_rule: str = ""
    #: predicted ``cov(theta)`` (theta = concatenate([den[1:], num])): ``(J / dof) (A^T A)^-1``
    #: of the final weighted regression ``A`` (whitened by the last weights), unscaled; None
    #: for LS (unweighted: the equation errors are correlated) and when dof <= 0.
    covariance: np.ndarray | None = field(default=None, repr=False)

    @property
    def theta(self) -> np.ndarray:
        """``concatenate([den[1:], num])``."""
        return np.concatenate([self.den[1:], self.num])

    def to_tf(self) -> Any:
        """The estimate as a :class:`control.TransferFunction`."""
        import control

        return control.tf(self.num, self.den)


# --------------------------------------------------------------------------- validation


def _as_int(name: str, v: Any, lo: int, fix: str) -> int:
    if isinstance(v, bool) or not isinstance(v, numbers.Integral):
        raise MorbenchError(f"{name} must be an integer, got {v!r}; {fix}.")
    v = int(v)
    if v < lo:
        raise MorbenchError(f"{name} must be >= {lo}, got {v}; {fix}.")
    return v


def _as_signal(name: str, x: Any) -> np.ndarray:
    try:
        a = np.asarray(x, dtype=float)
    except (TypeError, ValueError) as exc:
        raise MorbenchError(
            f"{name} must be a 1-D array of numbers; convert it with numpy.asarray."
        ) from exc
    if a.ndim != 1:
        raise MorbenchError(
            f"{name} must be 1-D, got shape {a.shape}; pass one signal as a flat array."
        )
    if not np.all(np.isfinite(a)):
        raise MorbenchError(f"{name} contains NaN or inf; remove or interpolate the bad samples.")
    return a


def _check_time(t: np.ndarray) -> float:
    if t.size < 4:
        raise MorbenchError(f"need at least 4 samples, got {t.size}; supply a longer record.")
    d = np.diff(t)
    if np.any(d <= 0):
        raise MorbenchError("t must be strictly increasing; sort the samples and drop duplicates.")
    return sample_interval(t)  # the one time rule (morbench.core.record)


# --------------------------------------------------------------------------- helpers


def mirror_unstable(den: np.ndarray, margin: float = 1e-8) -> np.ndarray:
    """Mirror the right-half-plane roots of ``den`` into the left half plane (Algorithm 3, step 6).

    A root ``r`` with ``Re r >= 0`` becomes ``-Re r + j Im r``; roots exactly on
    the imaginary axis are moved to ``Re = -margin * max(|r|, 1)``.  The
    leading coefficient is kept.
    """
    den = np.asarray(den, dtype=float)
    r = np.roots(den)
    if r.size == 0 or np.all(r.real < 0):
        return den.copy()
    re = np.where(r.real >= 0, -np.abs(r.real), r.real)
    re = np.where(re == 0, -margin * np.maximum(np.abs(r), 1.0), re)
    out = den[0] * np.real(np.poly(re + 1j * r.imag))
    return out


def _is_hurwitz(den: np.ndarray) -> bool:
    r = np.roots(den)
    return bool(r.size == 0 or np.all(r.real < 0))


@dataclass
class _Problem:
    n: int
    nb: int
    p: int
    M: int
    grid: ModulationGrid
    ws: float
    G: np.ndarray  # (2(M+1), n + nb + 1) real stacked regressor (scaled)
    Yc: np.ndarray  # (2(M+1),) real stacked regressand (scaled)
    GF: np.ndarray  # (M+p+1, npar) complex Fourier-domain regressor (G = C @ GF)
    YF: np.ndarray  # (M+p+1,) complex Fourier-domain regressand
    noise: str
    ratio: float
    exact: bool
    scale: float  # sigma_c^2 / T (1/T if the variance is unknown)
    whitening: str = "auto"

    @property
    def npar(self) -> int:
        return self.n + self.nb + 1

    def unscale(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        n, nb, ws = self.n, self.nb, self.ws
        d = x[:n] * ws ** np.arange(1, n + 1)
        b = x[n:] * ws ** (n + np.arange(nb + 1) - nb)
        return np.concatenate([[1.0], d]), b

    def scale_params(self, den: np.ndarray, num: np.ndarray) -> np.ndarray:
        n, nb, ws = self.n, self.nb, self.ws
        d = np.asarray(den[1:]) / ws ** np.arange(1, n + 1)
        b = np.asarray(num) / ws ** (n + np.arange(nb + 1) - nb)
        return np.concatenate([d, b])

    def weights(self, x: np.ndarray | None) -> tuple[Any, Any]:
        """Lemma 2 weights for ``x is None``, else Lemma 3 at the scaled parameters ``x``."""
        K = self.M + self.p + 1
        if x is None:
            D = np.ones(K)
        else:
            dt = np.concatenate([[1.0], x[: self.n]])
            bt = x[self.n :]
            w = self.grid.w0 / self.ws * np.arange(K)
            D = measurement_noise_spectrum(dt, bt, w, noise=self.noise, variance_ratio=self.ratio)
        return whiteners(D, self.p, self.M, self.scale, exact=self.exact, method=self.whitening)


def _whitened(prob: _Problem, W: tuple[Any, Any] | None) -> tuple[np.ndarray, np.ndarray]:
    if W is None:
        return prob.G, prob.Yc
    m1 = prob.M + 1
    WR, WI = W
    if isinstance(WR, SpectralFactor):
        A = np.vstack([WR.whiten_spectral(prob.GF.real), WI.whiten_spectral(prob.GF.imag)])
        b = np.concatenate([WR.whiten_spectral(prob.YF.real), WI.whiten_spectral(prob.YF.imag)])
        return A, b
    A = np.vstack([WR.whiten(prob.G[:m1]), WI.whiten(prob.G[m1:])])
    b = np.concatenate([WR.whiten(prob.Yc[:m1]), WI.whiten(prob.Yc[m1:])])
    return A, b


def _lstsq(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    s = np.linalg.norm(A, axis=0)
    if np.any(s == 0):
        raise MorbenchError(
            "a regressor column is identically zero (e.g. zero input); "
            "use an exciting input or a lower order."
        )
    As = A / s
    x, _, rank, sv = np.linalg.lstsq(As, b, rcond=None)
    if rank < A.shape[1] or sv[-1] < 1e-13 * sv[0]:
        raise MorbenchError(
            "the modulated regression is rank deficient; "
            "the input is not exciting enough for this order "
            "or M is too small -- increase M/wb or lower the order."
        )
    return x / s


def _solve(
    prob: _Problem, W: tuple[BandedSPD, BandedSPD] | None, fixed_den: np.ndarray | None = None
) -> tuple[np.ndarray, float]:
    """Weighted LS (eq. 2.98) in scaled coordinates; optionally with the denominator fixed."""
    A, b = _whitened(prob, W)
    if fixed_den is None:
        x = _lstsq(A, b)
    else:
        n = prob.n
        rhs = b - A[:, :n] @ fixed_den
        xb = _lstsq(A[:, n:], rhs)
        x = np.concatenate([fixed_den, xb])
    r = b - A @ x
    return x, float(r @ r)


def _stabilize(
    prob: _Problem, x: np.ndarray, W: tuple[BandedSPD, BandedSPD] | None
) -> tuple[np.ndarray, float, bool]:
    dt = np.concatenate([[1.0], x[: prob.n]])
    if _is_hurwitz(dt):
        A, b = _whitened(prob, W)
        r = b - A @ x
        return x, float(r @ r), False
    dm = mirror_unstable(dt)
    x2, J = _solve(prob, W, fixed_den=dm[1:])
    return x2, J, True


def _check_options(
    method: Any,
    noise: Any,
    order: Any,
    num_degree: Any,
    mod_order: Any,
    max_iter: Any,
    tol: Any,
    variance_ratio: Any,
    noise_var: Any,
) -> tuple[int, int, int, int]:
    """Validate the scalar options of :func:`mft_estimate`.

    Returns
    -------
    n, nb, p, max_iter : the order, numerator degree, modulating order and iteration limit.
    """
    if not isinstance(method, str) or method not in _METHODS:
        raise MorbenchError(f"unknown method {method!r}; use one of {', '.join(_METHODS)}.")
    if not isinstance(noise, str) or noise not in _NOISES:
        raise MorbenchError(f"unknown noise model {noise!r}; use one of {', '.join(_NOISES)}.")
    n = _as_int("order", order, 1, "pass the model order as a positive integer")
    nb = n - 1 if num_degree is None else _as_int("num_degree", num_degree, 0, "pass 0..order")
    if nb > n:
        raise MorbenchError(f"num_degree {nb} exceeds order {n}; use num_degree <= order.")
    p = n if mod_order is None else _as_int("mod_order", mod_order, n, "use mod_order >= order")
    max_iter = _as_int("max_iter", max_iter, 1, "pass a positive iteration limit")
    if not (isinstance(tol, numbers.Real) and np.isfinite(tol) and tol > 0):
        raise MorbenchError(f"tol must be a positive finite number, got {tol!r}; e.g. tol=1e-8.")
    if not (
        isinstance(variance_ratio, numbers.Real)
        and np.isfinite(variance_ratio)
        and variance_ratio >= 0
    ):
        raise MorbenchError(f"variance_ratio must be a finite number >= 0, got {variance_ratio!r}.")
    if noise_var is not None and not (
        isinstance(noise_var, numbers.Real) and np.isfinite(noise_var) and noise_var > 0
    ):
        raise MorbenchError(
            f"noise_var must be a positive finite variance, got {noise_var!r}; or leave it None."
        )
    return n, nb, p, max_iter


def _check_signals(t: Any, u: Any, y: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """Validate the record: equally long finite signals on a uniform time grid.

    Returns
    -------
    t, u, y : the signals as float arrays.
    h : the sampling interval.
    """
    t = _as_signal("t", t)
    u = _as_signal("u", u)
    y = _as_signal("y", y)
    if not (t.size == u.size == y.size):
        raise MorbenchError(
            f"t, u, y lengths differ ({t.size}, {u.size}, {y.size}); pass equally long arrays."
        )
    return t, u, y, _check_time(t)


def _modulating_index(M: Any, wb: Any, grid: ModulationGrid, n: int, nb: int, p: int) -> int:
    """The highest modulating index ``M`` (given, or ``floor(wb / w0)``, §3.2), checked.

    There must be at least as many real equations ``2 (M + 1)`` as parameters, and the
    modulating frequencies up to index ``M + p`` must stay below the Nyquist index.
    """
    if M is not None and wb is not None:
        raise MorbenchError("give either M or wb, not both; M = floor(wb / w0).")
    if M is None:
        if wb is None:
            raise MorbenchError(
                "the modulating bandwidth is unspecified; pass M (index) or wb (rad/s)."
            )
        if not (isinstance(wb, numbers.Real) and np.isfinite(wb) and wb > 0):
            raise MorbenchError(f"wb must be a positive frequency in rad/s, got {wb!r}.")
        M = int(math.floor(wb / grid.w0 + 1e-9))
    M = _as_int("M", M, 0, "pass a non-negative modulating index")
    npar = n + nb + 1
    if 2 * (M + 1) < npar:
        raise MorbenchError(
            f"M = {M} gives {2 * (M + 1)} real equations for {npar} parameters; "
            f"use M >= {math.ceil(npar / 2) - 1} "
            "(or a larger wb)."
        )
    kmax = (grid.L - 1) // 2
    if M + p > kmax:
        raise MorbenchError(
            f"modulating frequencies up to index M + mod_order = {M + p} "
            f"exceed the Nyquist index {kmax}; "
            "reduce M/wb or supply more samples."
        )
    return M


def _build_problem(
    u: np.ndarray,
    y: np.ndarray,
    grid: ModulationGrid,
    n: int,
    nb: int,
    p: int,
    M: int,
    sig_c: float,
    noise: str,
    variance_ratio: float,
    exact_weights: bool,
    whitening: str,
) -> _Problem:
    """The modulated regression ``Y = Gamma theta + eps`` (eq. 2.8-2.15), stacked (eq. 2.95-2.97).

    Fourier integrals of ``y`` and ``u`` come from one FFT each (eq. 2.41); the modulated
    derivatives are ``Q[i, m] = (1/T) sum_k c_{k-m} (j k w0)^i F(k)``, here with the column
    scaling ``(j k w0 / ws)^i``.  ``sig_c`` is the continuous noise intensity (1 if unknown).
    """
    ws = grid.w0 * max(1.0, (M + p) / 2.0)
    K = M + p + 1
    Fy = fourier_integrals(y, grid, K - 1)
    Fu = fourier_integrals(u, grid, K - 1)
    jw = 1j * grid.w0 * np.arange(K) / ws
    colsF = [-(jw ** (n - k)) * Fy for k in range(1, n + 1)] + [
        jw ** (nb - k) * Fu for k in range(nb + 1)
    ]
    GF = np.stack(colsF, axis=1) / grid.T
    YF = jw**n * Fy / grid.T
    c = binomial_coefficients(p)
    Cm = modulation_matrix(c, M + 1)  # sparse: O(M p), never (M+1) x K dense
    Gc = Cm @ GF  # banded product; (M+1) x npar
    Yq = Cm @ YF
    G = np.vstack([Gc.real, Gc.imag])
    Yc = np.concatenate([Yq.real, Yq.imag])
    return _Problem(
        n,
        nb,
        p,
        M,
        grid,
        ws,
        G,
        Yc,
        GF,
        YF,
        noise,
        float(variance_ratio),
        bool(exact_weights),
        sig_c / grid.T,
        whitening,
    )


def _theta(prob: _Problem, x: np.ndarray) -> np.ndarray:
    """``concatenate([den[1:], num])`` unscaled from the scaled parameters ``x``."""
    d, b = prob.unscale(x)
    return np.concatenate([d[1:], b])


def _iterate(
    prob: _Problem, method: str, stable: bool, max_iter: int, tol: float
) -> tuple[np.ndarray, float, Any, list[tuple[np.ndarray, float]], int, bool]:
    """LS / WLS (Algorithm 1) start, then the AWLS re-weighting (Algorithm 2), with Algorithm 3.

    Returns
    -------
    x, J : the final scaled parameters and cost.
    W : the last weights (None for LS).
    history : ``(theta, cost)`` per estimate, the start first.
    iterations : number of AWLS re-weightings.
    converged : whether the stopping rule was met (True for LS/WLS).
    """
    history: list[tuple[np.ndarray, float]] = []
    if method == "ls":
        W = None
    else:
        W = prob.weights(None)
    x, J = _solve(prob, W)
    if stable and method != "awls":
        x, J, _ = _stabilize(prob, x, W)
    history.append((_theta(prob, x), J))
    iterations = 0
    converged = True
    if method == "awls":
        converged = False
        for _ in range(max_iter):
            W = prob.weights(x)
            x_new, J = _solve(prob, W)
            if stable:
                x_new, J, _ = _stabilize(prob, x_new, W)
            iterations += 1
            history.append((_theta(prob, x_new), J))
            step = float(np.linalg.norm(x_new - x))
            x = x_new
            if step <= tol * max(1.0, float(np.linalg.norm(x))):
                converged = True
                break
        if stable and not _is_hurwitz(
            np.concatenate([[1.0], x[: prob.n]])
        ):  # pragma: no cover - guarded above
            x, J, _ = _stabilize(prob, x, W)
    return x, J, W, history, iterations, converged


def _covariance(prob: _Problem, W: Any, J: float, dof: int) -> np.ndarray | None:
    """Predicted ``cov(theta) = (J / dof) (A^T A)^-1`` of the final whitened regression, unscaled.

    None when ``dof <= 0`` or ``A^T A`` is singular; the caller skips it for LS.
    """
    if dof <= 0:
        return None
    n, nb, ws = prob.n, prob.nb, prob.ws
    A, _ = _whitened(prob, W)
    try:
        cx = (J / dof) * np.linalg.inv(A.T @ A)
        sc = np.concatenate([ws ** np.arange(1, n + 1), ws ** (n + np.arange(nb + 1) - nb)])
        return cx * np.outer(sc, sc)
    except np.linalg.LinAlgError:
        return None


def _result(
    prob: _Problem,
    method: str,
    x: np.ndarray,
    J: float,
    W: Any,
    history: list[tuple[np.ndarray, float]],
    iterations: int,
    converged: bool,
    noise_var: float | None,
    stable: bool,
) -> MFTResult:
    """The :class:`MFTResult` of the final scaled estimate ``x``: unscaled polynomials, cost,
    degrees of freedom, the chi-square p-value (Lemma 1) and the predicted covariance."""
    n, M = prob.n, prob.M
    den, num = prob.unscale(x)
    dof = 2 * (M + 1) - prob.npar
    cov = None if method == "ls" else _covariance(prob, W, J, dof)
    if method == "ls":
        cost = J * prob.ws ** (2 * n)
        pval = float("nan")
    else:
        cost = J
        pval = float(stats.chi2.sf(J, dof)) if (noise_var is not None and dof > 0) else float("nan")
    return MFTResult(
        num=num,
        den=den,
        method=method,
        M=M,
        w0=prob.grid.w0,
        iterations=iterations,
        history=history,
        cost=float(cost),
        dof=dof,
        chi2_pvalue=pval,
        converged=converged,
        mod_order=prob.p,
        stability_constraint=bool(stable),
        covariance=cov,
    )


# --------------------------------------------------------------------------- entry point


def mft_estimate(
    t: Any,
    u: Any,
    y: Any,
    order: int,
    *,
    method: str = "awls",
    M: int | None = None,
    wb: float | None = None,
    w0: float | None = None,
    num_degree: int | None = None,
    mod_order: int | None = None,
    stable: bool = False,
    noise: str = "output",
    variance_ratio: float = 1.0,
    exact_weights: bool = False,
    max_iter: int = 50,
    tol: float = 1e-8,
    noise_var: float | None = None,
    quadrature: str = "gregory",
    whitening: str = "auto",
) -> MFTResult:
    """Estimate a continuous-time transfer function by LS/WLS/AWLS-MFT.

    Parameters
    ----------
    t, u, y : uniformly sampled time, input and output (equal lengths).
    order : denominator degree ``n >= 1``.
    method : ``"ls"``, ``"wls"`` (Algorithm 1) or ``"awls"`` (Algorithm 2).
    M : highest modulating index; the equations use ``m = 0..M``
        (``2 (M + 1)`` real equations).  Give ``M`` or ``wb``, not both.
    wb : modulating bandwidth in rad/s; ``M = floor(wb / w0)`` (§3.2).
    w0 : resolving frequency; default ``2 pi / T``, ``T`` the record length
        (``t[-1] - t[0]``; ``N h`` with ``quadrature="periodic"``).  A larger
        ``w0`` uses only the first ``2 pi / w0`` seconds.
    num_degree : numerator degree ``0..order`` (default ``order - 1``;
        ``order`` gives a non-strictly-proper model).
    mod_order : modulating order ``p >= order`` (default ``order``).
    stable : apply Algorithm 3 (mirror unstable poles each iteration; for
        LS/WLS once, at the end).
    noise : measurement-noise model for the AWLS weights (Lemma 3):
        ``"output"``, ``"input"`` or ``"both"``.
    variance_ratio : ``sigma_v^2 / sigma_n^2`` (input / output noise) for
        ``noise="both"``.
    exact_weights : use Lemma 4's exact real/imaginary weights (2.104-2.105).
    max_iter : maximum AWLS iterations.
    tol : ``mu`` of the stopping rule, relative: stop when
        ``||theta_i - theta_{i-1}|| <= tol * max(1, ||theta_i||)`` (in the
        column-scaled coordinates).
    noise_var : per-sample variance of the (output, or for ``noise="input"``
        input) noise if known; makes ``cost`` chi-square (Lemma 1) and fills
        ``chi2_pvalue``.  The continuous intensity is ``noise_var * h``.
    quadrature : ``"gregory"``, ``"trapezoid"`` or ``"periodic"``
        (:mod:`morbench.core.mft.modulation`).
    whitening : ``"banded"`` (banded Cholesky of ``W``), ``"spectral"``
        (QR of ``D^{1/2} C^T``, for very ill-conditioned ``W``) or ``"auto"``
        (banded unless ``cond(W) > ~1e10``); see
        :func:`morbench.core.mft.weights.whiteners`.

    Returns
    -------
    MFTResult
    """
    n, nb, p, max_iter = _check_options(
        method, noise, order, num_degree, mod_order, max_iter, tol, variance_ratio, noise_var
    )
    t, u, y, h = _check_signals(t, u, y)
    grid = modulation_grid(t.size, h, w0=w0, quadrature=quadrature)
    M = _modulating_index(M, wb, grid, n, nb, p)
    sig_c = 1.0 if noise_var is None else float(noise_var) * h
    prob = _build_problem(
        u, y, grid, n, nb, p, M, sig_c, noise, variance_ratio, exact_weights, whitening
    )
    x, J, W, history, iterations, converged = _iterate(prob, method, stable, max_iter, tol)
    return _result(prob, method, x, J, W, history, iterations, converged, noise_var, stable)
