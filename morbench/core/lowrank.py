"""Low-rank Gramian factors of a sparse plant by quadrature of the frequency-domain integral.

For ``E x' = A x + B u, y = C x`` (stable, :class:`morbench.plants.SparsePlant`) the
controllability Gramian restricted to the band ``Omega = {w1 <= |nu| <= w2}`` is
(Gawronski and Juang 1990, eq. 8; Moore 1981 for ``Omega`` = the whole axis)

.. math:: P_\\Omega = \\frac{1}{2\\pi}\\int_\\Omega x(\\nu) x(\\nu)^H d\\nu
          = \\frac{1}{\\pi}\\int_{w_1}^{w_2} \\big(\\Re x \\Re x^T + \\Im x \\Im x^T\\big) d\\nu,
          \\qquad x(\\nu) = (j\\nu E - A)^{-1} B,

(``x(-nu) = conj x(nu)``) and the observability one the same with
``y(nu) = (j nu E - A)^{-H} C^T``; the Hankel singular values of the descriptor model are the
singular values of ``Zo^T E Zc`` with ``P = Zc Zc^T``, ``Q~ = Zo Zo^T``.  A quadrature rule
``sum_k g_k f(nu_k)`` turns the integral into a factor with two real columns per node,
``sqrt(g_k / pi) [Re x_k, Im x_k]``: positive semidefinite by construction (the Gramian of a
model, not a rounded indefinite matrix), one sparse LU of ``j nu_k E - A`` per node shared by
``x_k`` and ``y_k`` (banded LAPACK, O(n) for the heat rod and the mass-spring chain).  This is
the quadrature ("poor man's TBR") route of Phillips and Silveira (2005) and of Benner,
Kuerschner and Saak (2016, section 3) for frequency-limited Gramians.

Why quadrature, not low-rank ADI: SciPy has no low-rank Lyapunov solver
(``solve_continuous_lyapunov`` is dense, O(n^3)); pyMOR's LR-ADI (``lyap_lrcf``) is an optional
extra and has no frequency-limited variant, while the band integral above is exactly what
``flbt`` needs, and the same code gives the full Gramians for the Hankel bound.

The rule: adaptive Gauss-Kronrod (7-15, as QUADPACK's ``qk15``) in ``u = ln nu`` (the
integrand's singularities, at ``nu = -j lambda``, lie a distance ``~ arcsin(damping ratio)``
from the real ``u`` axis), panels of a decade, each bisected while its Kronrod and Gauss
values of ``diag P`` and ``diag Q~`` differ by more than ``rtol`` of the largest entry
(lightly damped resonances get dense nodes, smooth stretches few).  For the full axis
``(0, inf)`` the range is extended by decades until ``x(nu)`` has reached its DC value and
``nu x(nu)`` its high-frequency limit ``-j E^-1 B`` to 1e-3, and the two tails are added in
closed form (``nu_lo x(0) x(0)^T / pi`` and ``E^-1 B B^T E^-T / (pi nu_hi)``, first order).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from morbench.core.errors import MorbenchError

__all__ = ["LowRankGramians", "lowrank_gramians", "lowrank_hsv", "lowrank_truncation"]

# Gauss-Kronrod 7-15 (QUADPACK qk15): 15 Kronrod nodes, the 7 Gauss ones among them.
_XK = np.array([0.991455371120812639206854697526329, 0.949107912342758524526189684047851,
                0.864864423359769072789712788640926, 0.741531185599394439863864773280788,
                0.586087235467691130294144845693013, 0.405845151377397166906606412076961,
                0.207784955007898467600689403773245, 0.0])
_WK = np.array([0.022935322010529224963732008058970, 0.063092092629978553290700663189204,
                0.104790010322250183839876322541518, 0.140653259715525918745189590510238,
                0.169004726639267902826583426598550, 0.190350578064785409913256402421014,
                0.204432940075298892414161999234649, 0.209482141084727828012999174891714])
_WG = np.array([0.129484966168869693270611432679082, 0.279705391489276667901467771423780,
                0.381830050505118944950369775488975, 0.417959183673469387755102040816327])
_GK_X = np.concatenate([-_XK[:-1], _XK[::-1]])
_GK_W = np.concatenate([_WK[:-1], _WK[::-1]])
_G_W = np.zeros(15)
_G_W[1:7:2] = _WG[:3]
_G_W[7] = _WG[3]
_G_W[9:15:2] = _WG[2::-1]
_PANEL = math.log(10.0)  # a decade in u = ln(nu)
_MAX_NODES = 20_000
#: When a factor would pass ``_MAX_MB`` it is compressed (QR + SVD), dropping columns below
#: ``_TRUNC`` of the largest singular value (Gramian eigenvalues below 1e-18 of the largest:
#: under rounding of any Hankel singular value).  Below that the raw quadrature columns are
#: kept: a compression costs O(n k^2) plus an SVD of k x k, while the products the factors
#: are used in (``Zo^T E Zc``, or a few of its singular values by ARPACK) cost O(n k).
_TRUNC = 1e-9
_MAX_MB = 1024.0


@dataclass(frozen=True)
class LowRankGramians:
    """Factors ``Zc`` (n x kc) and ``Zo`` (n x ko) with ``P ~ Zc Zc^T``, ``Q~ ~ Zo Zo^T``.

    ``nodes`` is the number of quadrature nodes (one sparse LU each), ``band`` the integration
    range (rad/s, ``(0, inf)`` for the ordinary Gramians).
    """

    zc: np.ndarray
    zo: np.ndarray
    nodes: int
    band: tuple[float, float]


def _gk(a: float, b: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Kronrod nodes, Kronrod weights and the embedded Gauss weights (0 off its nodes) on
    [a, b]."""
    h = 0.5 * (b - a)
    return a + h * (_GK_X + 1.0), h * _GK_W, h * _G_W


class _Panels:
    """Quadrature of both Gramians over u = ln(nu): nodes, factor columns, diagonals."""

    def __init__(self, plant) -> None:
        self.plant = plant
        n = plant.nstates
        self.zc, self.zo = np.zeros((n, 0)), np.zeros((n, 0))
        self.pending_c: list[np.ndarray] = []
        self.pending_o: list[np.ndarray] = []
        self.nodes = 0

    def add(self, cols_c: list[np.ndarray], cols_o: list[np.ndarray], force: bool = False
            ) -> None:
        """Accept columns; compress the factors when they pass ``_BLOCK`` columns (memory);
        ``force`` stacks the pending columns without compressing."""
        self.pending_c += cols_c
        self.pending_o += cols_o
        if force:
            self.zc = _stack_columns(self.zc, self.pending_c)
            self.zo = _stack_columns(self.zo, self.pending_o)
            self.pending_c, self.pending_o = [], []
        elif (self.zc.shape[1] + len(self.pending_c)) * self.plant.nstates * 8e-6 > _MAX_MB:
            self.zc = _compress([self.zc, *self.pending_c], _TRUNC)
            self.zo = _compress([self.zo, *self.pending_o], _TRUNC)
            self.pending_c, self.pending_o = [], []

    def _panel(self, a: float, b: float) -> tuple[list, list, np.ndarray]:
        """Factor columns (Kronrod rule) and the Kronrod-minus-Gauss error of diag P, diag Q~."""
        u, gk, gg = _gk(a, b)
        cc, co = [], []
        n = self.plant.nstates
        err = np.zeros((2, n))
        for uk, wk, wg in zip(u, gk, gg, strict=True):
            nu = math.exp(uk)
            x, y = self.plant.solve(1j * nu, adjoint=True)
            f = math.sqrt(wk * nu / math.pi)  # d nu = nu du
            for i, (z, cols) in enumerate(((x, cc), (y, co))):
                cols += [f * z.real, f * z.imag]
                err[i] += (wk - wg) * nu / math.pi * (z.real**2 + z.imag**2)
        self.nodes += u.size
        return cc, co, np.abs(err)

    def integrate(self, u1: float, u2: float, rtol: float) -> None:
        """Adaptive Gauss-Kronrod over [u1, u2]: a panel whose Kronrod and Gauss values of
        ``diag P``, ``diag Q~`` differ by more than ``rtol`` of the largest diagonal entry is
        bisected."""
        edges = np.linspace(u1, u2, max(1, math.ceil((u2 - u1) / _PANEL)) + 1)
        first = [(a, b, self._panel(a, b)) for a, b in zip(edges[:-1], edges[1:], strict=True)]
        scale = np.zeros(2)
        for _, _, (cc, co, _) in first:
            scale[0] = max(scale[0], float(np.max(sum(c**2 for c in cc))))
            scale[1] = max(scale[1], float(np.max(sum(c**2 for c in co))))
        scale = np.maximum(scale, np.finfo(float).tiny)
        stack = first[::-1]
        while stack:
            a, b, (cc, co, err) = stack.pop()
            if np.max(err.max(axis=1) / scale) <= rtol or b - a < 1e-6:
                self.add(cc, co)
                continue
            if self.nodes > _MAX_NODES:
                raise MorbenchError(
                    f"the Gramian quadrature did not converge in {_MAX_NODES} nodes (rtol "
                    f"{rtol:g}); the plant has very lightly damped poles: loosen rtol or use "
                    "pyMOR's low-rank BT (bt with morbench[peers])")
            m = 0.5 * (a + b)
            stack += [(m, b, self._panel(m, b)), (a, m, self._panel(a, m))]


def _stack_columns(z: np.ndarray, cols: list[np.ndarray]) -> np.ndarray:
    """``[z, cols...]`` as an n x k array in Fortran order: each column is copied whole
    (``np.column_stack`` writes C order, one strided element per column and row: 13 s for
    512 columns of 100,000 states, against 0.3 s this way)."""
    if not cols:
        return z
    return np.vstack([z.T, *(np.asarray(c).reshape(1, -1) for c in cols)]).T


def _compress(cols: list[np.ndarray], rtol: float) -> np.ndarray:
    """An orthogonal-times-diagonal factor with the same ``Z Z^T`` to ``rtol``, fewer columns."""
    z = _stack_columns(cols[0], cols[1:])
    if z.shape[1] == 0:
        return z
    q, r = np.linalg.qr(z)
    u, s, _ = np.linalg.svd(r, full_matrices=False)
    keep = s > rtol * s[0] if s.size and s[0] > 0 else np.zeros(s.size, bool)
    return (q @ u[:, keep]) * s[keep]


def _full_range(plant, x0: np.ndarray, einv_b: np.ndarray) -> tuple[float, float]:
    """``(nu_lo, nu_hi)`` beyond which ``x(nu)`` is its DC resp. high-frequency limit to 1e-3."""
    nu_lo, ref0 = 1.0, np.linalg.norm(x0)
    for _ in range(60):
        x, _ = plant.solve(1j * nu_lo)
        if np.linalg.norm(x - x0) <= 1e-3 * ref0:
            break
        nu_lo /= 10.0
    nu_hi, refi = 1.0, np.linalg.norm(einv_b)
    for _ in range(60):
        x, _ = plant.solve(1j * nu_hi)
        if np.linalg.norm(1j * nu_hi * x - einv_b) <= 1e-3 * refi:
            break
        nu_hi *= 10.0
    return nu_lo, nu_hi


def lowrank_gramians(plant, w1: float = 0.0, w2: float = math.inf, *,
                     rtol: float = 1e-6) -> LowRankGramians:
    """Low-rank factors of the band Gramians of a stable :class:`SparsePlant` (module doc).

    Parameters
    ----------
    plant : SparsePlant
    w1, w2 : float
        Band edges in rad/s, ``0 <= w1 < w2 <= inf``; ``(0, inf)`` gives the ordinary Gramians.
    rtol : float
        Local accuracy of the adaptive rule, relative to the largest diagonal entry.
    """
    if not (0.0 <= w1 < w2) or math.isnan(w2):
        raise MorbenchError(f"the Gramian band needs 0 <= w1 < w2, got {w1}:{w2}")
    panels = _Panels(plant)
    lo, hi = w1, w2
    tails_c: list[np.ndarray] = []
    tails_o: list[np.ndarray] = []
    if w1 == 0.0 or math.isinf(w2):
        x0, y0 = plant.solve(0.0, adjoint=True)
        x0, y0 = x0.real, y0.real
        if plant.E is None:
            eb, ec = plant.B, plant.C
        else:
            lu = spla.splu(sp.csc_matrix(plant.E))
            eb, ec = lu.solve(plant.B), lu.solve(plant.C, trans="T")
        nu_lo, nu_hi = _full_range(plant, x0, eb)
        if w1 == 0.0:
            lo = min(nu_lo, 0.1 * w2)
            tails_c.append(math.sqrt(lo / math.pi) * x0)
            tails_o.append(math.sqrt(lo / math.pi) * y0)
        if math.isinf(w2):
            hi = max(nu_hi, 10.0 * max(w1, lo))
            tails_c.append(eb / math.sqrt(math.pi * hi))
            tails_o.append(ec / math.sqrt(math.pi * hi))
    panels.integrate(math.log(lo), math.log(hi), rtol)
    panels.add(tails_c, tails_o, force=True)
    return LowRankGramians(panels.zc, panels.zo, panels.nodes, (float(w1), float(w2)))


def _e_times(plant, z: np.ndarray) -> np.ndarray:
    return z if plant.E is None else plant.E @ z


def _e_times_t(plant, z: np.ndarray) -> np.ndarray:
    return z if plant.E is None else plant.E.T @ z


def lowrank_hsv(plant, gramians: LowRankGramians | None = None, *, rtol: float = 1e-6,
                count: int | None = None) -> np.ndarray:
    """Hankel singular values ``svd(Zo^T E Zc)``, largest first (of ``gramians``, else of the
    full Gramians computed to ``rtol``): all of them (as many as the factors have columns), or
    the ``count`` largest, by ARPACK (``scipy.sparse.linalg.svds``) on the product as an
    operator, never forming the k x k matrix (O(n k) a step)."""
    g = gramians or lowrank_gramians(plant, rtol=rtol)
    zc, zo = g.zc, g.zo
    if count is None or 3 * count >= min(zc.shape[1], zo.shape[1]):
        s = np.linalg.svd(zo.T @ _e_times(plant, zc), compute_uv=False)
        return s if count is None else s[:count]
    op = spla.LinearOperator(
        (zo.shape[1], zc.shape[1]), dtype=float,
        matvec=lambda v: zo.T @ _e_times(plant, zc @ v),
        rmatvec=lambda v: zc.T @ (_e_times_t(plant, zo @ v)))
    s = spla.svds(op, k=count, return_singular_vectors=False, random_state=0, tol=0)
    return np.sort(s)[::-1]


def lowrank_truncation(plant, order: int, gramians: LowRankGramians):
    """Square-root balanced truncation from low-rank factors: ``(control.StateSpace, sigma)``.

    ``Zo^T E Zc = U S V^T``, ``T = Zc V_r S_r^-1/2``, ``W = Zo U_r S_r^-1/2`` (so ``W^T E T
    = I``), reduced model ``(W^T A T, W^T B, C T, D)`` -- only n x r matrices, never n x n.
    """
    import control as ct

    u, s, vt = np.linalg.svd(gramians.zo.T @ _e_times(plant, gramians.zc),
                             full_matrices=False)
    if s.size < order or s[order - 1] <= max(s.size, 1) * np.finfo(float).eps * s[0]:
        raise MorbenchError(
            f"the band-limited Gramians have numerical rank {int(np.sum(s > 1e-15 * s[0]))} "
            f"below the requested order {order}; lower the order or widen the band")
    sr = 1.0 / np.sqrt(s[:order])
    t = gramians.zc @ vt[:order].T * sr
    w = gramians.zo @ u[:, :order] * sr
    ar = w.T @ (plant.A @ t)
    br = (w.T @ plant.B).reshape(-1, 1)
    cr = (plant.C @ t).reshape(1, -1)
    return ct.ss(ar, br, cr, np.array([[plant.D]])), s
