"""Passeri's F-105B examples (chapter 4, Tables 4.1-4.8) rebuilt and run statistically.

Truths (checked against the printed matrices, docs/passeri.md):

* longitudinal, flight condition 1 (take-off): A, B of eq. 4.4 as printed, T = 0.783 s,
  ``F = e^{AT}``, ``G = T e^{AT} B`` (not the zero-order-hold integral: that gives
  G = [-0.654, 25.6, -184.9, -1.447], the printed 4.5 is [-1.133, 46.14, -293.8, -0.724]),
  outputs (theta, u, w); the canonical form (4.7) by the transformation (4.6);
* lateral, flight condition 4 (power approach): eq. 4.10 with Table 4.2 (V_T0 = 269 ft/s,
  theta_0 = 0.2 deg, W_0 = 24.38, U_0 = 267.89 ft/s, g = 32.2 ft/s^2, the printed sign
  -g cos(theta_0)/V_T0), T = 0.318 s, the same input map, states ordered (p, r, phi, beta) and
  outputs (p, r, phi): this reproduces the printed canonical triple (4.12) to 7 digits.

The experiment (section 4.1): zero initial state, white Gaussian inputs of variance 0.05 rad^2,
output noise of variance (steady-state output variance) / 10^(S/N / 10) per channel and input
noise of variance 0.05 / 10^(S/N / 10) (the appendix program adds both; the text gives one S/N),
the noise moments known to the estimator (3.38), checkpoints 1, 50, 100, 150, 200.  Each table
entry is the decade-normalized error of :func:`morbench.identification.passeri.decade_error`; we run
many seeds
and report where the printed single run falls in our distribution.
"""

from __future__ import annotations

from importlib import resources

import numpy as np
import pandas as pd
import scipy.linalg as sla

from morbench.core.canonical import passeri_canonical
from morbench.identification.passeri import PasseriSetup, decade_error, estimate

__all__ = ["CHECKPOINTS", "longitudinal", "lateral", "printed_tables", "run", "tables"]

CHECKPOINTS = (1, 50, 100, 150, 200)
G_FT = 32.2


def _discretize(A, B, T):
    Phi = sla.expm(np.asarray(A) * T)
    return Phi, T * Phi @ np.asarray(B)  # Passeri's G = T e^{AT} B


def longitudinal():
    """(F, G, H) canonical of example 4.1 (flight condition 1, T = 0.783 s)."""
    A = np.array([[0.0, 0.0, 0.0, 1.0],
                  [-30.72654, -0.029, 0.0793, -37.47952],
                  [-9.629114, -0.1585, -0.311, 288.5763],
                  [0.000259, 0.000029, -0.00575, -0.41974]])  # eq. 4.4 as printed
    B = np.array([[0.0], [0.0], [-17.3], [-2.595519]])
    F, G = _discretize(A, B, 0.783)
    return passeri_canonical(F, G, np.eye(3, 4))


def lateral():
    """(F, G, H) canonical of example 4.2 (flight condition 4, T = 0.318 s)."""
    th = np.deg2rad(0.2)
    V, W0, U0 = 269.0, 24.38016, 267.8929
    Yv, Yda, Ydr = -0.1878, -0.0021, 0.0241
    Lb, Lp, Lr, Lda, Ldr = -21.5, -1.185, 1.251, 3.72, 2.86
    Nb, Np_, Nr, Nda, Ndr = 4.38, 0.0725, -0.242, -0.277, -0.975
    # states (p, r, phi, beta): eq. 4.10 reordered so that the outputs are (p, r, phi)
    A = np.array([[Lp, Lr, 0.0, Lb],
                  [Np_, Nr, 0.0, Nb],
                  [1.0, np.tan(th), 0.0, 0.0],
                  [W0 / V, -U0 / V, -G_FT * np.cos(th) / V, Yv]])
    B = np.array([[Lda, Ldr], [Nda, Ndr], [0.0, 0.0], [Yda, Ydr]])
    F, G = _discretize(A, B, 0.318)
    return passeri_canonical(F, G, np.eye(3, 4))


def _free(F, G, p):
    """Passeri's free parameters: rows p+1..n of F... i.e. the last p rows (f_21 ..), and G."""
    n = F.shape[0]
    m = n - p
    names, vals = [], []
    for i in range(m, n):
        for j in range(n):
            names.append(f"f{i + 1}{j + 1}")
            vals.append(F[i, j])
    for i in range(n):
        for j in range(G.shape[1]):
            names.append(f"g{i + 1}{j + 1}")
            vals.append(G[i, j])
    return names, np.array(vals)


def simulate(F, G, H, N: int, snr_db: float, rng: np.random.Generator, u_var: float = 0.05):
    """(z, w, R, Q): noisy outputs and inputs of one run and the noise covariances."""
    n, r = G.shape
    u = rng.standard_normal((N, r)) * np.sqrt(u_var)
    x = np.zeros(n)
    Y = np.empty((N, H.shape[0]))
    for k in range(N):
        Y[k] = H @ x
        x = F @ x + G @ u[k]
    P = sla.solve_discrete_lyapunov(F, u_var * G @ G.T)  # P = F P F^T + G R G^T
    var_y = np.diag(H @ P @ H.T)
    ratio = 10.0 ** (snr_db / 10.0)
    R = np.diag(var_y / ratio)
    Q = np.eye(r) * u_var / ratio
    z = Y + rng.standard_normal(Y.shape) * np.sqrt(np.diag(R))
    w = u + rng.standard_normal(u.shape) * np.sqrt(np.diag(Q))
    return z, w, R, Q


def run(system: str, snr_db: float, seed: int, checkpoints=CHECKPOINTS):
    """Decade-normalized errors of one run: {iteration: (names, errors)}."""
    F, G, H = longitudinal() if system == "longitudinal" else lateral()
    n, r = G.shape
    p = H.shape[0]
    setup0 = PasseriSetup.make(n, p, r)
    N = setup0.first_samples + max(checkpoints) - 1
    rng = np.random.default_rng(seed)
    z, w, R, Q = simulate(F, G, H, N, snr_db, rng)
    setup = PasseriSetup.make(n, p, r, R=R, Q=Q)
    est = estimate(setup, z, w, checkpoints)
    names, truth = _free(F, G, p)
    out = {}
    for c, (Fh, Gh) in est.items():
        _, vals = _free(Fh, Gh, p) if Fh is not None else (names, np.full(truth.size, np.nan))
        out[c] = (names, decade_error(truth, vals))
    return out


def printed_tables() -> pd.DataFrame:
    """Passeri's printed Tables 4.3-4.8 (``cases/ident/passeri/f105b_printed.csv``)."""
    path = resources.files("morbench_cases").joinpath("ident", "passeri", "f105b_printed.csv")
    text = path.read_text()
    from io import StringIO

    return pd.read_csv(StringIO(text), comment="#")


def tables(seeds: int = 200, seed0: int = 1972) -> pd.DataFrame:
    """Every printed entry beside our distribution over ``seeds`` runs.

    Columns: table, system, snr_db, param, iteration, printed_error, our median, p10, p90, and
    ``printed percentile`` (the share of our runs with an error at or below the printed one).
    """
    printed = printed_tables()
    rows = []
    for (table, system, snr), grp in printed.groupby(["table", "system", "snr_db"], sort=True):
        errs: dict[int, list[np.ndarray]] = {c: [] for c in CHECKPOINTS}
        names = None
        for s in range(seeds):
            res = run(system, float(snr), seed0 + s)
            for c in CHECKPOINTS:
                names, e = res[c]
                errs[c].append(e)
        for _, row in grp.iterrows():
            j = names.index(row["param"])
            dist = np.array(errs[int(row["iteration"])])[:, j]
            dist = dist[np.isfinite(dist)]
            rows.append({
                "table": table, "system": system, "snr_db": int(snr), "param": row["param"],
                "iteration": int(row["iteration"]), "printed_error": row["printed_error"],
                "median": float(np.median(dist)), "p10": float(np.percentile(dist, 10)),
                "p90": float(np.percentile(dist, 90)),
                "printed percentile": float(np.mean(dist <= row["printed_error"]) * 100),
            })
    return pd.DataFrame(rows)
