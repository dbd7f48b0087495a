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

The rule: composite Gauss-Legendre in ``u = ln nu`` (the integrand's singularities, at
``nu = -j lambda``, lie a distance ``~ arcsin(damping ratio)`` from the real ``u`` axis),
panels of half a decade, each panel bisected while its 8-node and 2 x 8-node values of
``diag P`` and ``diag Q~`` differ by more than ``rtol`` of the largest entry (adaptive: lightly
damped resonances get dense nodes, smooth stretches few).  For the full axis ``(0, inf)`` the
range is extended by decades until ``x(nu)`` has reached its DC value and ``nu x(nu)`` its
high-frequency limit ``-j E^-1 B`` to 1e-3, and the two tails are added in closed form
(``nu_lo x(0) x(0)^T / pi`` and ``E^-1 B B^T E^-T / (pi nu_hi)``, first order).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .errors import MorbenchError

__all__ = ["LowRankGramians", "lowrank_gramians", "lowrank_hsv", "lowrank_truncation"]

_GL_X, _GL_W = np.polynomial.legendre.leggauss(8)
_PANEL = 0.5 * math.log(10.0)  # half a decade in u = ln(nu)
_MAX_NODES = 20_000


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


def _gl(a: float, b: float) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Legendre nodes and weights on [a, b] (8 points)."""
    h = 0.5 * (b - a)
    return a + h * (_GL_X + 1.0), h * _GL_W


class _Panels:
    """Quadrature of both Gramians over u = ln(nu): nodes, factor columns, diagonals."""

    def __init__(self, plant) -> None:
        self.plant = plant
        self.cols_c: list[np.ndarray] = []
        self.cols_o: list[np.ndarray] = []
        self.nodes = 0

    def _panel(self, a: float, b: float) -> tuple[list, list, np.ndarray, np.ndarray]:
        u, g = _gl(a, b)
        cc, co = [], []
        dc = np.zeros(self.plant.nstates)
        do = np.zeros(self.plant.nstates)
        for uk, gk in zip(u, g, strict=True):
            nu = math.exp(uk)
            x, y = self.plant.solve(1j * nu, adjoint=True)
            wk = math.sqrt(gk * nu / math.pi)  # d nu = nu du
            for z, cols, diag in ((x, cc, dc), (y, co, do)):
                cols += [wk * z.real, wk * z.imag]
                diag += (wk * wk) * (z.real**2 + z.imag**2)
        self.nodes += u.size
        return cc, co, dc, do

    def integrate(self, u1: float, u2: float, rtol: float) -> None:
        edges = np.linspace(u1, u2, max(1, math.ceil((u2 - u1) / _PANEL)) + 1)
        coarse = [(a, b, self._panel(a, b)) for a, b in zip(edges[:-1], edges[1:], strict=True)]
        scale_c = max(float(np.max(sum(p[2][2] for p in coarse))), np.finfo(float).tiny)
        scale_o = max(float(np.max(sum(p[2][3] for p in coarse))), np.finfo(float).tiny)
        stack = coarse[::-1]
        while stack:
            a, b, whole = stack.pop()
            m = 0.5 * (a + b)
            left, right = self._panel(a, m), self._panel(m, b)
            err_c = np.max(np.abs(left[2] + right[2] - whole[2])) / scale_c
            err_o = np.max(np.abs(left[3] + right[3] - whole[3])) / scale_o
            if max(err_c, err_o) <= rtol or b - a < 1e-6:
                for part in (left, right):
                    self.cols_c += part[0]
                    self.cols_o += part[1]
                continue
            if self.nodes > _MAX_NODES:
                raise MorbenchError(
                    f"the Gramian quadrature did not converge in {_MAX_NODES} nodes (rtol "
                    f"{rtol:g}); the plant has very lightly damped poles: loosen rtol or use "
                    "pyMOR's low-rank BT (bt with morbench[peers])")
            stack += [(m, b, right), (a, m, left)]


def _compress(cols: list[np.ndarray], rtol: float) -> np.ndarray:
    """An orthogonal-times-diagonal factor with the same ``Z Z^T`` to ``rtol``, fewer columns."""
    z = np.column_stack(cols)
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
                     rtol: float = 1e-9) -> LowRankGramians:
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
    zc = _compress(panels.cols_c + tails_c, 1e-14)
    zo = _compress(panels.cols_o + tails_o, 1e-14)
    return LowRankGramians(zc, zo, panels.nodes, (float(w1), float(w2)))


def _e_times(plant, z: np.ndarray) -> np.ndarray:
    return z if plant.E is None else plant.E @ z


def lowrank_hsv(plant, gramians: LowRankGramians | None = None) -> np.ndarray:
    """Hankel singular values ``svd(Zo^T E Zc)`` (as many as the factors' rank), largest first."""
    g = gramians or lowrank_gramians(plant)
    return np.linalg.svd(g.zo.T @ _e_times(plant, g.zc), compute_uv=False)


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
