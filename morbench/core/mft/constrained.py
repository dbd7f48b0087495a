"""Pole-constrained SIMO and MIMO AWLS/MFT (Shen 1993, ch. 5, Algorithms 6 and 7).

Every output ``k = 1..p`` of an ``m``-input system shares one monic denominator (the aircraft's
modes, eq. 5.5 / 5.17)::

    A(p) y_k(t) = B_k1(p) u_1(t) + ... + B_km(p) u_m(t),       k = 1..p

Modulating each row with the order-``p_mod`` Fourier functions (eq. 2.4) gives one complex
regression per output, ``Y_k = Gamma_k theta_k + eps_k`` with ``Gamma_k = [Gamma_ak, Gamma_bk]``
(eq. 5.7): the ``Gamma_ak`` columns come from ``y_k`` and are the same for the common
``theta_a``, the ``Gamma_bk`` columns from the inputs.  Under white output noise of equal
intensity the modulated-noise covariance of Lemma 3 (eq. 2.46) depends on ``A`` only, so
``W_1 = ... = W_p = W(theta_a)`` and one factor serves all outputs.  The joint cost (5.6 /
5.18) is

    J = sum_k nu_k (Y_k + Gamma_ak theta_a - Gamma_bk theta_bk)^T W^{-1} (...),   nu_1 = 1,

and Algorithms 6 and 7 solve its normal equations (5.9-5.11 / 5.20-5.24) by relaxation:

1. ``theta_a`` from the SISO (MISO for several inputs) model of the summed outputs,
   ``A(p) sum_k y_k = sum_j (sum_k B_kj(p)) u_j``, by WLS then AWLS;
2. ``W = W(theta_a)`` (Lemma 3, real/imaginary parts as in §2.3, eq. 2.95-2.105);
3. ``theta_bk`` from (5.10)-(5.11) / (5.21)-(5.24) given ``(theta_a, W)``;
4. a new ``theta_a`` from (5.9) / (5.20) given ``(theta_bk, W)``;
5. back to 2 until ``||theta_a`` change`` <= tol`` relative;
6. the per-output S/E ratios are reported (``ser_db``) so the user can re-pick ``nu``.

Step 3-4 is one sweep of block coordinate descent on ``J`` at fixed ``W``;
``inner_sweeps`` > 1 repeats it before ``W`` is re-evaluated (the thesis does one).

The numerics are those of :mod:`morbench.core.mft.estimate` (one FFT per signal, column scaling by
the mid-band frequency, banded whitening from :mod:`morbench.core.mft.weights`, QR least squares).
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from morbench.core.errors import MorbenchError
from morbench.core.mft.banded import modulation_matrix
from morbench.core.mft.modulation import binomial_coefficients, fourier_integrals, modulation_grid
from morbench.core.mft.weights import SpectralFactor, measurement_noise_spectrum, whiteners
from morbench.core.record import sample_interval

__all__ = ["ConstrainedResult", "constrained_awls", "ser_db"]


@dataclass(frozen=True)
class ConstrainedResult:
    """Result of :func:`constrained_awls`.

    Attributes
    ----------
    den : (n + 1,) descending coefficients of the common denominator, ``den[0] == 1``.
    num : (p, m, nb + 1) descending numerator coefficients, ``num[k, j]`` of ``y_k / u_j``.
    nu : (p,) channel weights of the joint cost (``nu[0] == 1``; eq. 5.6 / 5.18).
    M, w0, mod_order : modulation settings used.
    iterations : number of re-weightings (steps 2-5).
    converged : the stopping rule of step 5 was met.
    history : per iteration, ``(den[1:], cost)``; the first entry is the step-1 start.
    start_den : the step-1 denominator (summed-output model).
    cost : final joint cost ``J`` (scaled coordinates).
    covariance : estimated covariance of ``[den[1:], num (output-major, descending)]``
        (:func:`_covariance`; its coverage is checked by Monte Carlo in the tests).
    ser_db : (p,) S/E per output (eq. 5.1) of the model's zero-state response against the data
        (filled by :func:`ser_db` when called by the identifier; empty otherwise).
    """

    den: np.ndarray
    num: np.ndarray
    nu: np.ndarray
    M: int
    w0: float
    mod_order: int
    iterations: int
    converged: bool
    history: list = field(repr=False)
    start_den: np.ndarray = field(repr=False, default_factory=lambda: np.zeros(0))
    cost: float = float("nan")
    covariance: np.ndarray | None = field(repr=False, default=None)

    @property
    def den_std(self) -> np.ndarray:
        """Standard errors of ``den[1:]`` (from ``covariance``)."""
        n = self.den.size - 1
        return np.sqrt(np.clip(np.diag(self.covariance)[:n], 0, None))

    @property
    def num_std(self) -> np.ndarray:
        """Standard errors of ``num``, same shape."""
        n = self.den.size - 1
        return np.sqrt(np.clip(np.diag(self.covariance)[n:], 0, None)).reshape(self.num.shape)

    @property
    def theta(self) -> np.ndarray:
        """``theta = [a_0..a_{n-1}, b0_y1u1, b1_y1u1, ..., (output-major)]`` (ascending powers,
        the :mod:`morbench.identifiers` convention)."""
        a = self.den[1:][::-1]
        b = [self.num[k, j][::-1] for k in range(self.num.shape[0]) for j in
             range(self.num.shape[1])]
        return np.concatenate([a, *b])

    def theta_covariance(self) -> np.ndarray | None:
        """``covariance`` permuted to the order of :attr:`theta`."""
        if self.covariance is None:
            return None
        n = self.den.size - 1
        p, m, nb1 = self.num.shape
        idx = [n - q - 1 for q in range(n)] + [
            n + (k * m + j) * nb1 + (nb1 - 1 - i) for k in range(p) for j in range(m)
            for i in range(nb1)]
        return self.covariance[np.ix_(idx, idx)]

    def response(self, t: np.ndarray, U: np.ndarray) -> np.ndarray:
        """Zero-state response (N, p) to ``U`` (N, m), first-order hold (``scipy.signal.lsim``).

        Realized directly (one controllable canonical block of the common denominator per
        input, ``m n`` states) instead of through ``control.ss``, which is slower in a Monte
        Carlo loop; same response (tested against :func:`ser_db`'s python-control route).
        """
        from scipy import signal

        p, m, nb1 = self.num.shape
        n = self.den.size - 1
        U = np.asarray(U, dtype=float).reshape(len(t), m)
        Ac = np.zeros((n, n))
        Ac[0] = -self.den[1:]
        Ac[1:, :-1] = np.eye(n - 1)
        A = np.kron(np.eye(m), Ac)
        B = np.zeros((m * n, m))
        C = np.zeros((p, m * n))
        D = np.zeros((p, m))
        for j in range(m):
            B[j * n, j] = 1.0
            for k in range(p):
                b = np.concatenate([np.zeros(n + 1 - nb1), self.num[k, j]])
                C[k, j * n : (j + 1) * n] = b[1:] - b[0] * self.den[1:]
                D[k, j] = b[0]
        tt = np.asarray(t, dtype=float) - float(t[0])
        return np.asarray(signal.lsim((A, B, C, D), U, tt)[1]).reshape(len(t), p)

    def ser_db(self, t: np.ndarray, U: np.ndarray, Y: np.ndarray) -> np.ndarray:
        """Per-output S/E (eq. 5.1) of :meth:`response` against ``Y`` (N, p)."""
        Y = np.asarray(Y, dtype=float).reshape(len(t), -1)
        with np.errstate(all="ignore"):
            err = np.linalg.norm(Y - self.response(t, U), axis=0)
            return 20 * np.log10(np.linalg.norm(Y, axis=0) / err)

    def to_tf(self) -> Any:
        """A ``p x m`` :class:`control.TransferFunction` with the common denominator."""
        import control

        p, m = self.num.shape[:2]
        return control.tf([[list(self.num[k, j]) for j in range(m)] for k in range(p)],
                          [[list(self.den) for _ in range(m)] for _ in range(p)])


def _as_matrix(name: str, x: Any, n_rows: int | None) -> np.ndarray:
    try:
        a = np.asarray(x, dtype=float)
    except (TypeError, ValueError) as exc:
        raise MorbenchError(f"{name} must be an array of numbers; convert it with numpy.asarray.") \
            from exc
    if a.ndim == 1:
        a = a[:, None]
    if a.ndim != 2:
        raise MorbenchError(f"{name} must have shape (N,) or (N, channels), got {a.shape}; "
                            "put one channel per column.")
    if n_rows is not None and a.shape[0] != n_rows:
        raise MorbenchError(f"{name} has {a.shape[0]} samples but t has {n_rows}; "
                            "give every channel the same length as t.")
    if not np.all(np.isfinite(a)):
        raise MorbenchError(f"{name} contains NaN or inf; remove or interpolate the bad samples.")
    return a


def _check_nu(nu: Any, p: int) -> np.ndarray:
    v = np.atleast_1d(np.asarray(nu, dtype=float))
    if v.ndim != 1 or v.size not in (1, p - 1, p) or (p == 1 and v.size != 1):
        raise MorbenchError(f"nu must be one number or {p - 1} numbers (one per output after the "
                            f"first), got {np.asarray(nu).tolist()}.")
    if not np.all(np.isfinite(v)) or np.any(v < 0):
        raise MorbenchError(f"nu must be >= 0 (Algorithm 6 step 1), got {v.tolist()}; "
                            "use e.g. nu=1 for equal channel weights.")
    if v.size == p and p > 1:
        if v[0] <= 0:
            raise MorbenchError("nu[0] (the first output's weight) must be > 0.")
        return v / v[0]
    if v.size == 1:
        return np.concatenate([[1.0], np.full(p - 1, v[0])])
    return np.concatenate([[1.0], v])


@dataclass
class _Regression:
    """Fourier-domain regressors of one output (eq. 5.7, before the binomial combination)."""

    Fa: np.ndarray  # (K, n) complex, columns of theta_a (scaled)
    Fb: np.ndarray  # (K, m (nb + 1)) complex, columns of theta_bk (scaled)
    Fy: np.ndarray  # (K,) complex regressand


def _whiten(W: tuple[Any, Any], C: np.ndarray, X: np.ndarray) -> np.ndarray:
    """Stacked real/imaginary whitened ``C X`` (eq. 2.95-2.98) for Fourier-domain ``X``."""
    WR, WI = W
    if isinstance(WR, SpectralFactor):
        return np.concatenate([WR.whiten_spectral(X.real), WI.whiten_spectral(X.imag)])
    Z = C @ X
    return np.concatenate([WR.whiten(Z.real), WI.whiten(Z.imag)])


def _lstsq(A: np.ndarray, b: np.ndarray, what: str) -> np.ndarray:
    s = np.linalg.norm(A, axis=0)
    if np.any(s == 0):
        raise MorbenchError(f"a regressor column of {what} is identically zero (e.g. a zero "
                            "input); use exciting inputs or lower orders.")
    x, _, rank, sv = np.linalg.lstsq(A / s, b, rcond=None)
    if rank < A.shape[1] or sv[-1] < 1e-13 * sv[0]:
        raise MorbenchError(f"the modulated regression for {what} is rank deficient; the inputs "
                            "do not excite this order or M is too small -- raise M or lower the "
                            "order.")
    return x / s


def _joint_solve(blocks: list[tuple[np.ndarray, np.ndarray, np.ndarray]], sq: np.ndarray,
                 n: int, nbk: int) -> tuple[np.ndarray, list[np.ndarray]]:
    """Minimize (5.8) / (5.19) over ``(theta_a, theta_b1..p)`` at fixed ``W``: one block
    least-squares problem, the shared ``theta_a`` columns beside block-diagonal numerators."""
    p = len(blocks)
    rows = []
    for k, (Aa, Ab, _) in enumerate(blocks):
        Z = np.zeros((Aa.shape[0], n + p * nbk))
        Z[:, :n] = sq[k] * Aa
        Z[:, n + k * nbk : n + (k + 1) * nbk] = sq[k] * Ab
        rows.append(Z)
    # residual of output k: b_k - Aa theta_a - Ab theta_bk (Aa carries the minus of 5.8)
    x = _lstsq(np.vstack(rows), np.concatenate([s * b for s, (_, _, b) in
                                                zip(sq, blocks, strict=True)]),
               "the joint constrained regression")
    return x[:n], [x[n + k * nbk : n + (k + 1) * nbk] for k in range(p)]


_Blocks = list[tuple[np.ndarray, np.ndarray, np.ndarray]]


@dataclass
class _Modulated:
    """The modulated regressions of all outputs (eq. 5.7) and the weights that whiten them."""

    n: int
    nb: int
    pm: int
    M: int
    K: int
    w0: float
    T: float
    ws: float
    jw: np.ndarray  # (K,) scaled j k w0 / ws
    Fb_cols: np.ndarray  # (K, m (nb + 1)) the input columns, shared by every output
    C: Any  # sparse banded modulation matrix (eq. 2.7)
    exact: bool
    whitening: str
    regs: list[_Regression] = field(default_factory=list)

    @property
    def m(self) -> int:
        """Number of inputs."""
        return self.Fb_cols.shape[1] // (self.nb + 1)

    @property
    def p(self) -> int:
        """Number of outputs."""
        return len(self.regs)

    def regression(self, Fy: np.ndarray) -> _Regression:
        """Fourier-domain regressors of the output with Fourier integrals ``Fy``."""
        n, jw = self.n, self.jw
        Fa = np.stack([-(jw ** (n - i)) * Fy for i in range(1, n + 1)], axis=1)
        return _Regression(Fa, self.Fb_cols, jw**n * Fy)

    def weights(self, xa: np.ndarray | None) -> tuple[Any, Any]:
        """Lemma 2 weights for ``xa is None`` (WLS start), else Lemma 3 at ``theta_a``."""
        K = self.K
        if xa is None:  # Lemma 2 (WLS start)
            D = np.ones(K)
        else:
            D = measurement_noise_spectrum(np.concatenate([[1.0], xa]), np.zeros(1),
                                           self.w0 / self.ws * np.arange(K), noise="output")
        return whiteners(D, self.pm, self.M, 1.0 / self.T, exact=self.exact,
                         method=self.whitening)

    def whitened(self, W: tuple[Any, Any]) -> _Blocks:
        """Per output, the whitened ``(A_a, A_b, b)`` of (5.8) / (5.19)."""
        C = self.C
        return [(_whiten(W, C, r.Fa), _whiten(W, C, r.Fb), _whiten(W, C, r.Fy))
                for r in self.regs]


def _check_options(order: Any, num_degree: Any, mod_order: Any, inner: Any, start: Any,
                   max_iter: Any, inner_sweeps: Any, tol: Any) -> tuple[int, int, int]:
    """Validate the scalar options of :func:`constrained_awls`.

    Returns
    -------
    n, nb, pm : the order, the numerator degree and the modulating order.
    """
    if not isinstance(order, numbers.Integral) or isinstance(order, bool) or order < 1:
        raise MorbenchError(f"order must be a positive integer, got {order!r}.")
    n = int(order)
    nb = n - 1 if num_degree is None else num_degree
    if not isinstance(nb, numbers.Integral) or not 0 <= nb <= n:
        raise MorbenchError(f"num_degree must be an integer in 0..{n}, got {num_degree!r}.")
    pm = n if mod_order is None else mod_order
    if not isinstance(pm, numbers.Integral) or pm < n:
        raise MorbenchError(f"mod_order must be an integer >= order {n}, got {mod_order!r}.")
    if inner not in ("joint", "alternate"):
        raise MorbenchError(f"inner must be 'joint' or 'alternate', got {inner!r}.")
    if start not in ("awls", "wls"):
        raise MorbenchError(f"start must be 'awls' or 'wls', got {start!r}.")
    for name, v in (("max_iter", max_iter), ("inner_sweeps", inner_sweeps)):
        if not isinstance(v, numbers.Integral) or v < 1:
            raise MorbenchError(f"{name} must be a positive integer, got {v!r}.")
    if not (isinstance(tol, numbers.Real) and math.isfinite(tol) and tol > 0):
        raise MorbenchError(f"tol must be a positive number, got {tol!r}.")
    return n, nb, pm


def _modulating_index(M: Any, wb: Any, w0: float, L: int, n: int, nbk: int, pm: int,
                      p: int) -> int:
    """The highest modulating index (given, or ``floor(wb / w0)``), checked.

    There must be enough modulated equations for the parameters, and the modulating
    frequencies up to index ``M + pm`` must stay below the Nyquist index of the ``L``-point grid.
    """
    if (M is None) == (wb is None):
        raise MorbenchError("give exactly one of M (index) and wb (rad/s) for the modulating "
                            "bandwidth.")
    if M is None:
        if not (isinstance(wb, numbers.Real) and math.isfinite(wb) and wb > 0):
            raise MorbenchError(f"wb must be a positive frequency in rad/s, got {wb!r}.")
        M = int(math.floor(wb / w0 + 1e-9))
    if not isinstance(M, numbers.Integral) or M < 0:
        raise MorbenchError(f"M must be a non-negative integer, got {M!r}.")
    M = int(M)
    if 2 * (M + 1) < nbk or 2 * (M + 1) * p < n + p * nbk:
        raise MorbenchError(f"M = {M} gives too few modulated equations for {n} + {p} x {nbk} "
                            "parameters; raise M (or wb).")
    kmax = (L - 1) // 2
    if M + pm > kmax:
        raise MorbenchError(f"modulating index M + mod_order = {M + pm} exceeds the Nyquist index "
                            f"{kmax}; reduce M or supply more samples.")
    return M


def _modulate(t: Any, U: Any, Y: Any, nu: Any, M: Any, wb: Any, n: int, nb: int, pm: int,
              quadrature: str, exact_weights: bool, whitening: str
              ) -> tuple[_Modulated, np.ndarray, np.ndarray]:
    """Check the record and the bandwidth, then modulate every output (eq. 5.7).

    Returns
    -------
    mod : the modulated regressions of all outputs.
    FY : (p, K) the outputs' Fourier integrals divided by ``T``.
    nus : the normalized channel weights, ``nus[0] == 1``.
    """
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size < 8:
        raise MorbenchError("t must be a 1-D array of at least 8 samples.")
    h = sample_interval(t)  # the one time rule (morbench.core.record)
    U = _as_matrix("U", U, t.size)
    Y = _as_matrix("Y", Y, t.size)
    m, p = U.shape[1], Y.shape[1]
    nus = _check_nu(nu, p)
    grid = modulation_grid(t.size, h, quadrature=quadrature)
    nbk = m * (nb + 1)
    M = _modulating_index(M, wb, grid.w0, grid.L, n, nbk, pm, p)

    K = M + pm + 1
    ws = grid.w0 * max(1.0, (M + pm) / 2.0)
    jw = 1j * grid.w0 * np.arange(K) / ws
    FY = fourier_integrals(Y.T, grid, K - 1) / grid.T  # (p, K)
    FU = fourier_integrals(U.T, grid, K - 1) / grid.T  # (m, K)
    Fb_cols = np.stack([jw ** (nb - i) * FU[j] for j in range(m) for i in range(nb + 1)], axis=1)
    C = modulation_matrix(binomial_coefficients(pm), M + 1)  # sparse banded (eq. 2.7)
    mod = _Modulated(n, nb, pm, M, K, grid.w0, grid.T, ws, jw, Fb_cols, C,
                     exact_weights, whitening)
    mod.regs = [mod.regression(FY[k]) for k in range(p)]
    return mod, FY, nus


def _summed_start(mod: _Modulated, FY: np.ndarray, start: str, max_iter: int,
                  tol: float) -> np.ndarray:
    """Step 1: ``theta_a`` of the summed-output (MISO) model, WLS then (``start="awls"``) AWLS.

    Returns the scaled ``theta_a``.
    """
    n = mod.n
    rs = mod.regression(FY.sum(axis=0))
    xa = None
    for _ in range(1 + (max_iter if start == "awls" else 0)):
        W = mod.weights(xa)
        A = np.hstack([_whiten(W, mod.C, rs.Fa), _whiten(W, mod.C, rs.Fb)])
        x = _lstsq(A, _whiten(W, mod.C, rs.Fy), "the summed outputs (step 1)")
        new = x[:n]
        done = xa is not None and np.linalg.norm(new - xa) <= tol * max(1.0, np.linalg.norm(new))
        xa = new
        if done:
            break
    return xa


def _alternate(blocks: _Blocks, sq: np.ndarray, xa: np.ndarray,
               sweeps: int) -> tuple[np.ndarray, list[np.ndarray]]:
    """Steps 3-4 as written, ``sweeps`` block-coordinate sweeps at fixed ``W``."""
    xb: list[np.ndarray] = []
    for _ in range(sweeps):
        # step 3 (5.10-5.11 / 5.21-5.24): theta_bk given theta_a
        xb = [_lstsq(Ab, b - Aa @ xa, f"output {k + 1}'s numerators")
              for k, (Aa, Ab, b) in enumerate(blocks)]
        # step 4 (5.9 / 5.20): theta_a given theta_bk, the nu-weighted stack
        Aa_all = np.vstack([s * Aa for s, (Aa, _, _) in zip(sq, blocks, strict=True)])
        r_all = np.concatenate([s * (b - Ab @ xbk) for s, (_, Ab, b), xbk in
                                zip(sq, blocks, xb, strict=True)])
        xa = _lstsq(Aa_all, r_all, "the common denominator")
    return xa, xb


def _relax(mod: _Modulated, xa: np.ndarray, nus: np.ndarray, inner: str, inner_sweeps: int,
           max_iter: int, tol: float, scale_a: np.ndarray, history: list[tuple[np.ndarray, float]]
           ) -> tuple[np.ndarray, float, int, bool]:
    """Steps 2-5: re-weight, solve (5.8) / (5.19) at fixed ``W``, until ``theta_a`` settles.

    Appends ``(den[1:], J)`` per re-weighting to ``history``.

    Returns
    -------
    xa : the final scaled ``theta_a``.
    J : the last joint cost.
    iterations : the number of re-weightings.
    converged : whether step 5's rule was met.
    """
    nbk = mod.Fb_cols.shape[1]
    sq = np.sqrt(nus)
    converged = False
    iterations = 0
    J = float("nan")
    for _ in range(max_iter):
        W = mod.weights(xa)  # step 2
        blocks = mod.whitened(W)
        xa_old = xa
        if inner == "joint":
            xa, xb = _joint_solve(blocks, sq, mod.n, nbk)
        else:
            xa, xb = _alternate(blocks, sq, xa, inner_sweeps)
        J = float(sum(nu_k * np.sum((b - Aa @ xa - Ab @ xbk) ** 2) for nu_k, (Aa, Ab, b), xbk in
                      zip(nus, blocks, xb, strict=True)))
        iterations += 1
        history.append(((xa * scale_a).copy(), J))
        if np.linalg.norm(xa - xa_old) <= tol * max(1.0, float(np.linalg.norm(xa))):  # step 5
            converged = True
            break
    return xa, J, iterations, converged


def constrained_awls(
    t: Any,
    U: Any,
    Y: Any,
    order: int,
    *,
    nu: Any = 1.0,
    M: int | None = None,
    wb: float | None = None,
    num_degree: int | None = None,
    mod_order: int | None = None,
    exact_weights: bool = False,
    max_iter: int = 50,
    tol: float = 1e-8,
    inner_sweeps: int = 1,
    inner: str = "joint",
    start: str = "awls",
    quadrature: str = "gregory",
    whitening: str = "auto",
) -> ConstrainedResult:
    """Algorithm 6 (one input) / Algorithm 7 (several inputs): a common denominator for all outputs.

    Parameters
    ----------
    t : (N,) uniformly sampled time.
    U : (N,) or (N, m) inputs.  Y : (N,) or (N, p) outputs.
    order : degree ``n`` of the common denominator ``A``.
    nu : the channel weights of the joint cost (5.6)/(5.18): one number for every output after
        the first, ``p - 1`` numbers (``nu_1..nu_{p-1}`` of the thesis) or ``p`` numbers
        (normalized so the first is 1).  ``>= 0``.
    M, wb : highest modulating index, or the modulating bandwidth in rad/s (``M = floor(wb/w0)``);
        give one.
    num_degree : degree of every numerator (default ``n - 1``).
    mod_order : modulating order (default ``n``).
    exact_weights : Lemma 4's separate real/imaginary weights (2.104-2.105).
    max_iter, tol : step 5's stopping rule, ``||dtheta_a|| <= tol * max(1, ||theta_a||)`` in the
        column-scaled coordinates.
    inner : ``"alternate"``: steps 3-4 as written, ``inner_sweeps`` block-coordinate sweeps
        per re-weighting; ``"joint"`` (default): the exact minimizer of (5.8) / (5.19) at fixed
        ``W``, i.e. (5.9)-(5.11) / (5.20)-(5.24) solved simultaneously -- the limit of infinitely
        many sweeps.  Both have the same fixed point (where step 5 stops, steps 3 and 4 hold at
        ``W(theta_a)``); one sweep per re-weighting converges linearly and, on the lateral
        case under noise, often not within 50 iterations (docs/f18.md).
    inner_sweeps : steps 3-4 repeated this many times per re-weighting (thesis: 1); only for
        ``inner="alternate"``.
    start : ``"awls"`` (step 1 by AWLS, default) or ``"wls"`` (by WLS, Algorithm 1).
    quadrature, whitening : as in :func:`morbench.core.mft.estimate.mft_estimate`.

    Returns
    -------
    ConstrainedResult
    """
    n, nb, pm = _check_options(order, num_degree, mod_order, inner, start, max_iter,
                               inner_sweeps, tol)
    mod, FY, nus = _modulate(t, U, Y, nu, M, wb, n, nb, pm, quadrature, exact_weights,
                             whitening)
    m, p, M, ws = mod.m, mod.p, mod.M, mod.ws
    nbk = m * (nb + 1)
    scale_a = ws ** np.arange(1, n + 1)
    scale_b = np.tile(ws ** (n + np.arange(nb + 1) - nb), m)

    xa = _summed_start(mod, FY, start, max_iter, tol)
    start_den = np.concatenate([[1.0], xa * scale_a])
    history: list[tuple[np.ndarray, float]] = [(start_den[1:].copy(), float("nan"))]
    xa, J, iterations, converged = _relax(mod, xa, nus, inner, inner_sweeps, max_iter, tol,
                                          scale_a, history)
    # numerators consistent with the final denominator (step 3 once more)
    blocks = mod.whitened(mod.weights(xa))
    xb = [_lstsq(Ab, b - Aa @ xa, f"output {k + 1}'s numerators")
          for k, (Aa, Ab, b) in enumerate(blocks)]
    den = np.concatenate([[1.0], xa * scale_a])
    num = np.stack([(xbk * scale_b).reshape(m, nb + 1) for xbk in xb])
    cov = _covariance(blocks, xa, xb, nus, n, nbk)
    D = np.concatenate([scale_a, np.tile(scale_b, p)])
    return ConstrainedResult(den=den, num=num, nu=nus, M=M, w0=mod.w0, mod_order=int(pm),
                             iterations=iterations, converged=converged, history=history,
                             start_den=start_den, cost=J, covariance=cov * np.outer(D, D))


def _covariance(blocks: list[tuple[np.ndarray, np.ndarray, np.ndarray]], xa: np.ndarray,
                xb: list[np.ndarray], nus: np.ndarray, n: int, nbk: int) -> np.ndarray:
    """Sandwich covariance of ``[theta_a, theta_b1, ...]`` (scaled coordinates) at the final W.

    Whitened by the common ``W(theta_a)``, output k's equation error is white with a variance
    ``s_k^2`` estimated from its residual (``rows - nbk - n/p`` degrees of freedom); the
    nu-weighted joint cost gives ``H^{-1} (sum nu_k^2 s_k^2 G_k^T G_k) H^{-1}``,
    ``H = sum nu_k G_k^T G_k``, ``G_k`` output k's rows of the joint regressor.  It treats the
    regressors as exact (the noise in the ``y_k`` columns is neglected, as in Lemma 1).
    """
    p = len(blocks)
    npar = n + p * nbk
    H = np.zeros((npar, npar))
    meat = np.zeros((npar, npar))
    for k, (Aa, Ab, b) in enumerate(blocks):
        G = np.zeros((Aa.shape[0], npar))
        G[:, :n] = Aa
        G[:, n + k * nbk : n + (k + 1) * nbk] = Ab
        r = b - Aa @ xa - Ab @ xb[k]
        dof = max(1.0, Aa.shape[0] - nbk - n / p)
        s2 = float(r @ r) / dof
        GtG = G.T @ G
        H += nus[k] * GtG
        meat += nus[k] ** 2 * s2 * GtG
    Hi = np.linalg.pinv(H)
    return Hi @ meat @ Hi


def ser_db(model: Any, t: np.ndarray, U: np.ndarray, Y: np.ndarray,
           x0: np.ndarray | None = None) -> np.ndarray:
    """Per-output S/E (eq. 5.1), ``20 log10(||y_k|| / ||y_k - yhat_k||)``, of ``model``'s response.

    ``yhat`` is the response of ``model`` (any python-control LTI object with ``p`` outputs and
    ``m`` inputs) to ``U`` from the state ``x0`` of its minimal state-space realization
    (zero by default), simulated with linear interpolation between samples (first-order hold).
    """
    import control

    U = np.asarray(U, dtype=float).reshape(len(t), -1)
    Y = np.asarray(Y, dtype=float).reshape(len(t), -1)
    sys = control.ss(model) if not isinstance(model, control.StateSpace) else model
    X0 = 0 if x0 is None else x0
    yhat = control.forced_response(sys, T=t, U=U.T, X0=X0).outputs
    yhat = np.asarray(yhat).reshape(Y.shape[1], -1).T
    num = np.linalg.norm(Y, axis=0)
    err = np.linalg.norm(Y - yhat, axis=0)
    with np.errstate(divide="ignore"):
        return 20 * np.log10(num / err)
