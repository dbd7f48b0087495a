"""The AWLS/MFT result tables: chapter-2 Monte Carlo study and chapter-3 reductions."""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd

from morbench.core.plugins import get_reducer
from morbench.core.score import ser_f
from morbench.core.systems import is_stable
from morbench.reduction import cases as cases_mod
from morbench.studies.mft_montecarlo import run_study

__all__ = ["chapter3_table", "ls_variance_spread", "montecarlo_table", "SEEDS"]

#: Seeds of the excitation realizations shown in the chapter-3 spread columns.
SEEDS = tuple(range(10))


def montecarlo_table(n_runs: int = 200, seed: int = 0) -> pd.DataFrame:
    """Shen §2.4 Tables 2.3-2.5 (thesis settings) and the same study with Lemma 4's exact
    weights."""
    a = run_study(n_runs=n_runs, seed=seed)
    a.insert(1, "weights", "approx (2.46)")
    b = run_study(n_runs=n_runs, seed=seed, methods=("wls", "awls"), exact_weights=True)
    b.insert(1, "weights", "exact (2.104-2.105)")
    return pd.concat([a, b], ignore_index=True)


def ls_variance_spread(
    seeds: tuple[int, ...] = SEEDS, n_runs: int = 200, level: float = 12.7
) -> pd.DataFrame:
    """LS variance over the printed one at one NSR level, for several 200-run studies.

    Each seed is a whole independent study of ``n_runs`` runs (seed 0 is the main table's);
    the last row pools them (the mean of the per-study variances, i.e. the within-study
    variance of ``len(seeds) * n_runs`` runs).  It shows how far a 200-run variance moves from
    one study to the next, which is what the printed variances (one 200-run study each) are.
    """
    rows = []
    for sd in seeds:
        d = run_study(n_runs=n_runs, seed=sd, methods=("ls",), nsr=(level,))
        ratios = dict(zip(d["param"], d["var_ratio"], strict=True))
        rows.append({"study": f"seed {sd}", "runs": n_runs,
                     **{f"var_ratio_{p}": r for p, r in ratios.items()}})
    table = pd.DataFrame(rows)
    pooled = {"study": f"pooled seeds {seeds[0]}-{seeds[-1]}", "runs": n_runs * len(seeds)}
    pooled.update(table.filter(like="var_ratio_").mean().to_dict())
    table = pd.concat([table, pd.DataFrame([pooled])], ignore_index=True)
    ratios = table.filter(like="var_ratio_")
    table["within_35_percent"] = ((ratios - 1).abs() <= 0.35).all(axis=1)
    return table


def _published_awls(case: cases_mod.Case, band: str) -> Any:
    for m in case.published.values():
        if m.name.startswith("AWLS") and m.band in (None, band):
            return m
    return None


def chapter3_table(seeds: tuple[int, ...] = SEEDS) -> pd.DataFrame:
    """Live AWLS vs the published AWLS and bt-matchdc for every thesis case-band.

    ``awls`` is the reducer's default (Gaussian excitation, seed 0); the spread columns show the
    same over ``seeds`` excitation realizations, because the thesis' number is one realization;
    ``awls multisine`` and ``awls Bode path`` use the steady-state multisine from simulated I/O
    data and from frequency samples alone.
    """
    awls = get_reducer("awls")
    bt = get_reducer("bt-matchdc")
    rows = []
    for case in (cases_mod.get(n) for n in cases_mod.names()):
        for band_name in case.awls:
            band = case.band(band_name)
            pub = _published_awls(case, band_name)
            if pub is None:
                continue

            def score(
                case: cases_mod.Case = case, band: Any = band, **opts: Any
            ) -> tuple[float, bool]:
                m = awls.reduce(case.plant, case.order, band=band, case=case, **opts)
                return ser_f(case.plant, m, band), is_stable(m)

            live, live_stable = score()
            spread = np.array([score(seed=s)[0] for s in seeds])
            ms, _ = score(excitation="multisine")
            bode, _ = score(excitation="multisine", source="freq")
            pub_ser = ser_f(case.plant, pub.system, band)
            rows.append(
                {
                    "case": case.name,
                    "band": band_name,
                    "w1": band.w1,
                    "w2": band.w2,
                    "M": case.awls[band_name].M,
                    "published AWLS": pub_ser,
                    "eq": pub.eq,
                    "awls": live,
                    "awls - published": live - pub_ser,
                    "meets -0.5 dB": bool(live >= pub_ser - 0.5),
                    "stable": live_stable,
                    "seeds median": float(np.median(spread)),
                    "seeds min": float(spread.min()),
                    "seeds max": float(spread.max()),
                    "awls multisine": ms,
                    "awls Bode path": bode,
                    "Bode - multisine": bode - ms,
                    "bt-matchdc": ser_f(case.plant, bt.reduce(case.plant, case.order), band),
                }
            )
    return pd.DataFrame(rows)
