"""Denery section 6.2: the nonlinear VTOL longitudinal model (6.14) by the combined algorithm.

x = [theta, u, w, q], z = [qu, u^2, uw, qw, sin(theta0 + theta), cos(theta0 + theta), u de, de,
1], x' = A [x; z] (6.14) with 23 unknown derivatives, outputs y = [x; n_x; n_z; q'] (7 channels,
the accelerations without the kinematic (circled) terms), white Gaussian noise of covariance R
(6.15).  The combined algorithm of section 6.2.2: the first pass is the derivative method (the
accelerations are linear in the parameters given the *measured* states: least squares), then
quasi-linearization on (6.16) with W = R^-1 re-estimated from the residuals from the third pass
on (as the text says).  The sensitivity functions (6.19) are replaced by central differences of
the simulated response, all 2q + 1 parameter sets integrated at once (RK4, 4 steps per sample,
input held): the same Gauss-Newton step, computed another way.

Cornell's simulated data are not available: the truth is the "simulated values" column of
figure 17; u0, w0, the input and the record are our choice (docs/denery.md), theta0 and g follow
from the trim (X_0 = g sin theta0, Z_0 = -g cos theta0, M_0 = 0).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

__all__ = ["NAMES", "TRUTH", "identify", "simulate", "study"]

#: figure 17(a)-(b), "simulated values" (M_u^2 = -63e-5, M_uw = -54e-4 as printed)
TRUTH = {
    "X_u": -0.1697, "X_w": 0.0148, "X_u2": -0.0003, "X_uw": -0.0016, "X_ude": 0.0184,
    "X_de": 1.614, "X_0": 1.312,
    "Z_u": -0.9072, "Z_w": -0.6608, "Z_u2": -0.0067, "Z_uw": -0.0025, "Z_ude": 0.0167,
    "Z_de": 1.764, "Z_0": -32.14,
    "M_u": -0.0047, "M_w": -0.0089, "M_q": -0.6324, "M_uq": -0.0012, "M_u2": -63e-5,
    "M_uw": -54e-4, "M_ude": 0.0012, "M_de": 0.4792, "M_0": 0.0,
}
NAMES = list(TRUTH)
#: printed columns of figure 17: equation error, final output error, estimated std
PRINTED = {
    "X_u": (-0.1750, -0.1703, 0.24e-2), "X_w": (0.0190, 0.0151, 0.94e-3),
    "X_u2": (-0.0002, -0.0003, 0.45e-4), "X_uw": (-0.0014, -0.0015, 0.63e-4),
    "X_ude": (0.0648, 0.0205, 0.12e-1), "X_de": (1.614, 1.608, 0.19e-1),
    "X_0": (1.290, 1.316, 0.20e-1), "Z_u": (-0.9638, -0.9159, 0.58e-2),
    "Z_w": (-0.6338, -0.6643, 0.30e-2), "Z_u2": (-0.0055, -0.0070, 0.12e-3),
    "Z_uw": (-0.00082, -0.0028, 0.15e-3), "Z_ude": (0.3381, 0.0372, 0.25e-1),
    "Z_de": (1.885, 1.877, 0.80e-4), "Z_0": (-32.42, -32.23, 0.80e-1),
    "M_u": (-0.0054, -0.0047, 0.24e-4), "M_w": (-0.0095, -0.0089, 0.23e-4),
    "M_q": (-0.5901, -0.6312, 0.11e-2), "M_uq": (-0.0014, -0.0011, 0.11e-3),
    "M_u2": (-29e-4, -65e-5, 0.80e-6), "M_uw": (-82e-4, -55e-4, 0.76e-6),
    "M_ude": (0.0025, 0.0012, 0.44e-4), "M_de": (0.4760, 0.4792, 0.90e-4),
    "M_0": (-88e-4, -21e-4, 0.58e-4),
}
#: 1/R_ii of figure 17(b), simulated values: theta, u, w, q, n_x, n_z, q'
INV_R = np.array([0.36e7, 4.0, 177.8, 0.33e8, 966.3, 38.65, 0.82e9])
#: the weights the equation-error and first output-error passes used (figure 17(b))
INV_R_START = np.array([0.1e6, 10.0, 100.0, 0.1e7, 1000.0, 100.0, 0.1e7])
U0, W0 = 40.0, 2.0  # ft/s (our choice: not in the text)
G = float(np.hypot(TRUTH["X_0"], TRUTH["Z_0"]))
THETA0 = float(np.arctan2(TRUTH["X_0"], -TRUTH["Z_0"]))


def _vec(d: dict[str, float]) -> np.ndarray:
    return np.array([d[k] for k in NAMES])


def _rates(P: np.ndarray, x: np.ndarray, de: float) -> tuple[np.ndarray, np.ndarray]:
    """(x', [n_x, n_z, q']) for parameter sets P (k, 23) and states x (k, 4)."""
    th, u, w, q = x.T
    s, c = np.sin(THETA0 + th), np.cos(THETA0 + th)
    Xs = (P[:, 0] * u + P[:, 1] * w + P[:, 2] * u * u + P[:, 3] * u * w + P[:, 4] * u * de
          + P[:, 5] * de + P[:, 6])
    Zs = (P[:, 7] * u + P[:, 8] * w + P[:, 9] * u * u + P[:, 10] * u * w + P[:, 11] * u * de
          + P[:, 12] * de + P[:, 13])
    Ms = (P[:, 14] * u + P[:, 15] * w + P[:, 16] * q + P[:, 17] * q * u + P[:, 18] * u * u
          + P[:, 19] * u * w + P[:, 20] * u * de + P[:, 21] * de + P[:, 22])
    dx = np.column_stack([q, Xs - W0 * q - q * w - G * s, Zs + U0 * q + q * u + G * c, Ms])
    return dx, np.column_stack([Xs, Zs, Ms])


def simulate(P: np.ndarray, de: np.ndarray, dt: float, substeps: int = 4) -> np.ndarray:
    """Outputs (k, N, 7) for parameter sets P (k, 23) from trim, input held over each sample."""
    P = np.atleast_2d(P)
    k, N = P.shape[0], de.size
    x = np.zeros((k, 4))
    out = np.empty((k, N, 7))
    h = dt / substeps
    with np.errstate(all="ignore"):
        for i in range(N):
            _, acc = _rates(P, x, de[i])
            out[:, i, :4], out[:, i, 4:] = x, acc
            for _ in range(substeps):
                k1, _ = _rates(P, x, de[i])
                k2, _ = _rates(P, x + 0.5 * h * k1, de[i])
                k3, _ = _rates(P, x + 0.5 * h * k2, de[i])
                k4, _ = _rates(P, x + h * k3, de[i])
                x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return out


def multistep(N: int, dt: float, amplitude: float = 0.015) -> np.ndarray:
    """A 3-2-1-1 elevator multistep (1 s unit from 0.5 s), then neutral."""
    t = np.arange(N) * dt
    de = np.zeros(N)
    edges = [(0.5, 3.5, 1), (3.5, 5.5, -1), (5.5, 6.5, 1), (6.5, 7.5, -1)]
    for a, b, s in edges:
        de[(t >= a) & (t < b)] = s * amplitude
    return de


def _derivative_method(y: np.ndarray, de: np.ndarray) -> np.ndarray:
    """First pass (6.19 with x_gamma = 0 and measured states): least squares of the measured
    accelerations on the measured states (example 2.1's derivative method)."""
    th, u, w, q = y[:, :4].T
    one = np.ones_like(u)
    rx = np.column_stack([u, w, u * u, u * w, u * de, de, one])
    rm = np.column_stack([u, w, q, q * u, u * u, u * w, u * de, de, one])
    px = np.linalg.lstsq(rx, y[:, 4], rcond=None)[0]
    pz = np.linalg.lstsq(rx, y[:, 5], rcond=None)[0]
    pm = np.linalg.lstsq(rm, y[:, 6], rcond=None)[0]
    return np.concatenate([px, pz, pm])


def identify(y: np.ndarray, de: np.ndarray, dt: float, oe_passes: int = 5,
             update_from: int = 3) -> dict:
    """The combined algorithm of section 6.2.2; returns the estimate after every pass."""
    p = _derivative_method(y, de)
    hist = [p.copy()]
    w = INV_R_START.copy()
    q = p.size
    cov = None
    for it in range(1, oe_passes + 1):
        h = 1e-6 * np.maximum(np.abs(p), 1e-3)
        P = np.vstack([p, p + np.diag(h), p - np.diag(h)])
        out = simulate(P, de, dt)
        yN = out[0]
        J = (out[1:q + 1] - out[q + 1:]) / (2 * h[:, None, None])  # (q, N, 7)
        r = y - yN
        if it >= update_from:  # W = R^-1 from the residuals (figure 17(b)'s text)
            w = 1.0 / np.maximum(np.var(r, axis=0), 1e-300)
        sw = np.sqrt(w)
        A = (J * sw[None, None, :]).reshape(q, -1).T
        step, *_ = np.linalg.lstsq(A, (r * sw).reshape(-1), rcond=None)
        p = p + step
        hist.append(p.copy())
        cov = np.linalg.inv(A.T @ A)  # (2.32) with W = R^-1 estimated
    return {"history": hist, "std": np.sqrt(np.diag(cov)), "weights": w}


def study(*, seed: int = 62, T: float = 10.0, dt: float = 0.05) -> pd.DataFrame:
    """Figure 17's table rebuilt: truth, equation error, output-error passes, estimated std,
    beside the printed equation-error, final and std columns."""
    N = int(round(T / dt)) + 1
    de = multistep(N, dt)
    y0 = simulate(_vec(TRUTH), de, dt)[0]
    rng = np.random.default_rng(seed)
    y = y0 + rng.standard_normal(y0.shape) / np.sqrt(INV_R)
    res = identify(y, de, dt)
    rows = []
    for j, name in enumerate(NAMES):
        row = {"symbol": name, "simulated value": TRUTH[name],
               "equation error": res["history"][0][j]}
        row |= {f"output error {i}": res["history"][i][j] for i in range(1, len(res["history"]))}
        row |= {"estimated std": res["std"][j],
                "printed equation error": PRINTED[name][0],
                "printed output error (final)": PRINTED[name][1],
                "printed std": PRINTED[name][2]}
        rows.append(row)
    return pd.DataFrame(rows)
