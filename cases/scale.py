"""A large sparse plant for the scale benchmark: a heated aluminium rod.

Physics (1-D heat equation, temperatures as deviations from ambient)::

    dT/dt = alpha d2T/dx2,             0 < x < L
    -k dT/dx (0, t) = q(t)             Neumann end: the input, a heat flux q [W/m^2] into x = 0
    T(L, t) = 0                        Dirichlet end: x = L held at ambient temperature
    y(t) = T(x_out, t)                 the output, temperature rise [K] at x_out (default L/2)

Default constants (aluminium, 10 cm bar): conductivity k = 237 W/(m K), density
rho = 2700 kg/m^3, specific heat c = 897 J/(kg K), so alpha = k / (rho c) = 9.786e-5 m^2/s;
L = 0.1 m, x_out = L/2.  The exact transfer function is

    H(s) = sinh(g (L - x_out)) / (k g cosh(g L)),     g = sqrt(s / alpha),

with DC gain (L - x_out)/k = 2.11e-4 K per W/m^2, poles -alpha ((j - 1/2) pi / L)^2
(the slowest -0.0241 rad/s, time constant 41 s) and, at x_out = L/2, a magnitude that falls
by 60 dB between DC and about 4 rad/s (diffusion acts like a distributed delay).

Discretization (finite differences / finite volumes, second order): n nodes x_i = i h,
i = 0..n-1, h = L/n; node n (x = L) is the Dirichlet boundary and not a state.  Interior rows
are ``alpha (T_{i-1} - 2 T_i + T_{i+1}) / h^2``; node 0 has a half control volume,
``(h/2) rho c dT_0/dt = k (T_1 - T_0)/h + q``, i.e. row ``2 alpha (T_1 - T_0)/h^2`` and
``B = 2 / (rho c h) e_0``.  The output is the node nearest x_out, ``C = e_{round(x_out/h)}``,
``D = 0``.  The eigenvalues of A are known in closed form (:func:`heat_rod_eigenvalues`):
``-(4 alpha / h^2) sin^2((2j - 1) pi / (4 n))``, j = 1..n, all real and negative; for
n = 2000 they span 0.0241 ... 1.6e6 rad/s (stiffness ratio 6.5e7).

Everything here is deterministic (no random numbers).  Functions:

* :func:`heat_rod` -> ``(A, B, C, D)`` as ``scipy.sparse`` CSR matrices;
* :func:`heat_rod_eigenvalues` -> the n eigenvalues of A, analytically;
* :func:`heat_rod_exact_response` -> the PDE's H(jw) (for checking the discretization);
* :func:`frequency_response_sparse` -> ``C (jwI - A)^-1 B + D`` by one sparse LU per frequency;
* :func:`dense_plant` -> the same model as a dense ``control.StateSpace`` (for bt / flbt);
* :func:`mass_spring_chain` -> a second-order sparse plant of another kind, in descriptor form.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

__all__ = [
    "ALUMINIUM",
    "RodConstants",
    "dense_plant",
    "frequency_response_sparse",
    "heat_rod",
    "heat_rod_eigenvalues",
    "heat_rod_exact_response",
    "mass_spring_chain",
    "output_node",
]


@dataclass(frozen=True)
class RodConstants:
    """Material and geometry of the rod (SI units)."""

    k: float = 237.0  # thermal conductivity, W/(m K)
    rho: float = 2700.0  # density, kg/m^3
    c: float = 897.0  # specific heat, J/(kg K)
    length: float = 0.1  # m
    x_out: float = 0.05  # output location, m (0 <= x_out < length)

    @property
    def alpha(self) -> float:
        """Thermal diffusivity k / (rho c), m^2/s."""
        return self.k / (self.rho * self.c)


#: The default rod: a 10 cm aluminium bar, output at its middle.
ALUMINIUM = RodConstants()


def _check(n_states: int, rod: RodConstants) -> int:
    n = int(n_states)
    if n != n_states or n < 3:
        raise ValueError(f"n_states must be an integer >= 3, got {n_states!r}")
    if not 0.0 <= rod.x_out < rod.length:
        raise ValueError(f"x_out must lie in [0, L) = [0, {rod.length}), got {rod.x_out}")
    return n


def output_node(n_states: int, rod: RodConstants = ALUMINIUM) -> int:
    """Index of the node where the temperature is measured (nearest to ``x_out``)."""
    n = _check(n_states, rod)
    return min(int(round(rod.x_out / (rod.length / n))), n - 1)


def heat_rod(
    n_states: int = 2000, rod: RodConstants = ALUMINIUM
) -> tuple[sp.csr_matrix, sp.csr_matrix, sp.csr_matrix, sp.csr_matrix]:
    """The finite-difference heat rod of the module docstring: ``(A, B, C, D)``, sparse CSR.

    Parameters
    ----------
    n_states : int
        Number of nodes = states (>= 3); the grid spacing is ``h = L / n_states``.
    rod : RodConstants
        Material and geometry (default: :data:`ALUMINIUM`, a 10 cm aluminium bar).

    Returns
    -------
    A : (n, n) tridiagonal, ``3n - 2`` non-zeros, 1/s
    B : (n, 1), W/m^2 -> K/s at node 0
    C : (1, n), the output node
    D : (1, 1) zero
    """
    n = _check(n_states, rod)
    h = rod.length / n
    r = rod.alpha / h**2
    main = np.full(n, -2.0 * r)
    upper = np.full(n - 1, r)
    lower = np.full(n - 1, r)
    upper[0] = 2.0 * r  # half control volume at the Neumann end
    a = sp.diags([lower, main, upper], [-1, 0, 1], shape=(n, n), format="csr")
    b = sp.csr_matrix(([2.0 / (rod.rho * rod.c * h)], ([0], [0])), shape=(n, 1))
    c = sp.csr_matrix(([1.0], ([0], [output_node(n, rod)])), shape=(1, n))
    d = sp.csr_matrix((1, 1))
    return a, b, c, d


def heat_rod_eigenvalues(n_states: int = 2000, rod: RodConstants = ALUMINIUM) -> np.ndarray:
    """The eigenvalues of :func:`heat_rod`'s A, in closed form, slowest first.

    ``lambda_j = -(4 alpha / h^2) sin^2((2j - 1) pi / (4 n))``: the eigenvectors are
    ``v_i = cos((j - 1/2) pi i / n)``, which satisfy the Neumann row at i = 0 and vanish at the
    Dirichlet node i = n.  As n grows, lambda_j -> -alpha ((j - 1/2) pi / L)^2 (the PDE's).
    """
    n = _check(n_states, rod)
    h = rod.length / n
    j = np.arange(1, n + 1)
    return -(4.0 * rod.alpha / h**2) * np.sin((2 * j - 1) * math.pi / (4 * n)) ** 2


def heat_rod_exact_response(w: np.ndarray, rod: RodConstants = ALUMINIUM) -> np.ndarray:
    """The PDE's response ``sinh(g (L - x_out)) / (k g cosh(g L))``, ``g = sqrt(jw / alpha)``.

    Written with decaying exponentials so that it does not overflow at high frequency.
    """
    w = np.asarray(w, dtype=float)
    g = np.sqrt(1j * w / rod.alpha)
    d = rod.length - rod.x_out
    # sinh(g d) / cosh(g L) = e^{g (d - L)} (1 - e^{-2 g d}) / (1 + e^{-2 g L})
    num = np.exp(g * (d - rod.length)) * (1 - np.exp(-2 * g * d))
    ratio = num / (1 + np.exp(-2 * g * rod.length))
    return ratio / (rod.k * g)


def frequency_response_sparse(
    a: sp.spmatrix, b: sp.spmatrix, c: sp.spmatrix, d: sp.spmatrix, w: np.ndarray
) -> np.ndarray:
    """``H(jw) = C (jw I - A)^-1 B + D`` of a SISO sparse model at the frequencies ``w`` (rad/s).

    One sparse LU (``scipy.sparse.linalg.splu``, SuperLU) of ``jw I - A`` per frequency, one
    solve with the dense column B; O(nnz) per frequency for a banded A.  Returns a complex
    array shaped like ``w`` (flattened).
    """
    a = sp.csc_matrix(a, dtype=complex)
    n = a.shape[0]
    if a.shape != (n, n) or b.shape != (n, 1) or c.shape != (1, n) or d.shape != (1, 1):
        raise ValueError(
            f"expected a SISO model: A (n, n), B (n, 1), C (1, n), D (1, 1); got A {a.shape}, "
            f"B {b.shape}, C {c.shape}, D {d.shape}"
        )
    w = np.asarray(w, dtype=float).reshape(-1)
    bd = np.asarray(sp.csr_matrix(b).toarray(), dtype=complex).reshape(-1)
    cs = sp.csr_matrix(c)
    d0 = complex(sp.csr_matrix(d).toarray()[0, 0])
    eye = sp.identity(n, dtype=complex, format="csc")
    out = np.empty(w.size, dtype=complex)
    for i, wi in enumerate(w):
        lu = spla.splu(1j * wi * eye - a)
        out[i] = (cs @ lu.solve(bd))[0] + d0
    return out


def dense_plant(n_states: int = 2000, rod: RodConstants = ALUMINIUM):
    """:func:`heat_rod` as a dense ``control.StateSpace`` (what bt and flbt reduce)."""
    import control as ct

    a, b, c, d = heat_rod(n_states, rod)
    return ct.ss(a.toarray(), b.toarray(), c.toarray(), d.toarray())


def mass_spring_chain(
    n_masses: int = 1000, mass: float = 1.0, stiffness: float = 1000.0,
    damping: float = 1.0, ground_damping: float = 0.05,
) -> tuple[sp.csr_matrix, sp.csr_matrix, sp.csr_matrix, sp.csr_matrix, sp.csr_matrix]:
    """A damped mass-spring chain, fixed at the left wall, free at the right: ``(E, A, B, C, D)``.

    Second-order physics ``M q'' + Cd q' + K q = b F`` with n equal masses ``mass`` [kg],
    springs ``stiffness`` [N/m] between neighbours (and mass 1 to the wall), dampers
    ``damping`` [N s/m] beside every spring and ``ground_damping`` [N s/m] from each mass to
    ground (so every mode is damped).  Input: a force on the last (free) mass; output: its
    displacement (collocated).  First-order descriptor form with interleaved states
    ``(q_1, q_1', q_2, q_2', ...)``: ``E = diag(1, m, 1, m, ...)``, A banded (3 below, 2 above
    the diagonal), so the sparse solves stay banded.  The slowest mode is near
    ``(pi / (2 n)) sqrt(k / m)`` rad/s (0.05 rad/s for the defaults).
    """
    n = int(n_masses)
    if n != n_masses or n < 2:
        raise ValueError(f"n_masses must be an integer >= 2, got {n_masses!r}")
    rows, cols, vals = [], [], []

    def add(i: int, j: int, v: float) -> None:
        rows.append(i)
        cols.append(j)
        vals.append(v)

    for i in range(n):
        add(2 * i, 2 * i + 1, 1.0)  # q_i' = v_i
        ks = stiffness * (2.0 if i < n - 1 else 1.0)  # wall spring for i = 0, none right of n-1
        cs = damping * (2.0 if i < n - 1 else 1.0) + ground_damping
        add(2 * i + 1, 2 * i, -ks)
        add(2 * i + 1, 2 * i + 1, -cs)
        for j in (i - 1, i + 1):
            if 0 <= j < n:
                add(2 * i + 1, 2 * j, stiffness)
                add(2 * i + 1, 2 * j + 1, damping)
    a = sp.csr_matrix((vals, (rows, cols)), shape=(2 * n, 2 * n))
    e = sp.diags(np.tile([1.0, mass], n), format="csr")
    b = sp.csr_matrix(([1.0], ([2 * n - 1], [0])), shape=(2 * n, 1))
    c = sp.csr_matrix(([1.0], ([0], [2 * n - 2])), shape=(1, 2 * n))
    d = sp.csr_matrix((1, 1))
    return e, a, b, c, d
