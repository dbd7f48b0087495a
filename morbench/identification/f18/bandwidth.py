"""Table 5.4 in kind: sensitivity of LS / WLS / AWLS (with and without Algorithm 3's stability
constraint) to the modulating bandwidth ``Fb = 0.3 ... 1.0 Hz`` (Shen §5.4.2).

The thesis fitted a 4th-order SISO model from the pilot stick ``eta_h`` to the pitch rate ``q``
on flight data (actuator 5.30 in series with the aircraft).  Here: the longitudinal case's
stored pilot stick and noise-free ``q`` (actuator 5.30 then A.2: a true 4th-order system with a
relative degree of one, so the numerator has degree 3), white noise on ``q`` at NNSR 100 %
(sigma_q = 0.05 deg/s), ``M = floor(Fb T)`` with our 18 s record (the thesis' ``M = 40 Fb``
means a 40 s record), ``runs`` seeded noise realizations per cell.  A cell reports the share of
stable estimates and the median S/E (eq. 5.1) of the model's zero-state response against the
noise-free ``q``; the first realization's verdict and S/E are given beside it, the form the
thesis prints (one record per cell).
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
from scipy import signal

from morbench.core.errors import MorbenchError
from morbench.core.executors import map_ordered
from morbench.core.mft.estimate import mft_estimate
from morbench.core.mft.modulation import modulation_grid
from morbench.identification.f18.case import load_case

__all__ = ["FB_HZ", "METHODS", "PRINTED_54", "bandwidth_table"]

FB_HZ = (0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0)
METHODS = (("AWLS constrained", "awls", True), ("AWLS unconstrained", "awls", False),
           ("WLS", "wls", False), ("LS", "ls", False))
# Table 5.4 as printed: (stable?, S/E dB) per Fb for the four columns.  The 0.3 Hz AWLS
# unconstrained entry reads "eldata" in the OCR (taken as "stable").
PRINTED_54 = {
    0.3: ((True, 5.84), (True, 5.84), (False, -4.78), (True, -6.79)),
    0.4: ((True, 6.83), (True, 6.83), (False, 2.09), (False, -3.39)),
    0.5: ((True, 7.13), (True, 7.13), (True, 1.86), (False, 1.53)),
    0.6: ((True, 6.91), (False, 7.56), (True, 3.08), (False, -7.41)),
    0.7: ((True, 6.51), (False, 8.07), (True, 3.32), (False, -53.22)),
    0.8: ((True, 6.41), (False, 8.10), (False, -27.63), (False, -41.04)),
    0.9: ((True, 6.56), (False, 7.94), (False, -33.98), (False, -27.60)),
    1.0: ((True, 6.47), (False, 8.00), (False, -61.97), (False, -121.1)),
}


def _ser(num: np.ndarray, den: np.ndarray, t: np.ndarray, u: np.ndarray, y: np.ndarray) -> float:
    with np.errstate(all="ignore"):
        try:
            yh = signal.lsim((num, den), u, t)[1]
        except (ValueError, np.linalg.LinAlgError):
            return -math.inf
        err = np.linalg.norm(y - yh)
    if not np.isfinite(err):
        return -math.inf
    return float(20 * np.log10(np.linalg.norm(y) / err))


def _cell(task: tuple[float, int, int]) -> list[dict]:
    fb, runs, seed = task
    case = load_case("f18-longitudinal")
    df = case.data()
    t = df["t"].to_numpy()
    eta = df["eta_delta_h"].to_numpy()
    q0 = df["q"].to_numpy()
    sig = float(case.unit_sigma(["q"])[0])
    grid = modulation_grid(t.size, float(t[1] - t[0]))
    M = int(math.floor(fb * 2 * math.pi / grid.w0 + 1e-9))
    rows = []
    for label, method, stable in METHODS:
        verdicts, sers = [], []
        for r in range(runs):
            rng = np.random.default_rng([seed, int(round(fb * 10)), r])
            q = q0 + sig * rng.standard_normal(q0.size)
            try:
                res = mft_estimate(t, eta, q, 4, method=method, M=M, num_degree=3,
                                   stable=stable, max_iter=50)
            except MorbenchError:
                verdicts.append(False)
                sers.append(-math.inf)
                continue
            verdicts.append(bool(np.all(np.roots(res.den).real < 0)))
            sers.append(_ser(res.num, res.den, t, eta, q0))
        rows.append({"Fb [Hz]": fb, "M": M, "method": label,
                     "stable share": float(np.mean(verdicts)),
                     "median S/E [dB]": float(np.median(sers)),
                     "run 0": "stable" if verdicts[0] else "unstable",
                     "run 0 S/E [dB]": sers[0]})
    return rows


def bandwidth_table(runs: int = 10, seed: int = 5402, workers: int | None = 1) -> pd.DataFrame:
    """The Table 5.4 grid, ours beside the printed cells."""
    out = map_ordered(_cell, [(fb, runs, seed) for fb in FB_HZ], workers=workers)
    rows = [r for cell in out for r in cell]
    for r in rows:
        i = [m[0] for m in METHODS].index(r["method"])
        st, se = PRINTED_54[r["Fb [Hz]"]][i]
        r["thesis"] = "stable" if st else "unstable"
        r["thesis S/E [dB]"] = se
    return pd.DataFrame(rows)
