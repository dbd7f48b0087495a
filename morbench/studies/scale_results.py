"""The scale family in the results tables: every reducer on large sparse plants.

``results/scale.md`` and ``results/scale.csv`` (written by ``morbench results``; with pyMOR
installed ``results/scale_pymor.*``, see :func:`table_stem`): the heat rod of
:mod:`morbench_cases.scale` at 2,000, 10,000, 50,000 and 100,000 states and the damped
mass-spring chain (a second-order descriptor plant, 2,000 states), each reduced by every registered
reducer through the public API (:func:`morbench.reduce`) and by pyMOR's own ``BTReductor``
and ``IRKAReductor`` (peer rows), scored without densifying the plant:

* SER_f in the band (eq. 3.2, 100 log-spaced points, the plant's response by sparse solves);
* the H-inf error as a refined sampled peak (:func:`morbench.score.sampled_hinf_error`, one
  grid per plant shared by every model; a lower bound of the norm);
* sigma_{r+1} from low-rank Gramian factors (:mod:`morbench.core.lowrank`) and ``hinf/sigma``;
* stability (the reduced model's poles) and the reason of every failed or refused row.

The family's plants carry ``max_dense_mb`` = :data:`DENSE_LIMIT_MB`: a method that needs the
plant's matrices dense is refused with its reason (at 2,000 states morbench's dense ``bt``
took 85 s, O(n^3); such methods belong to the H1..H6 tables).  Run times go to
``results/scale_timings.csv`` only, so the same command writes byte-identical tables.
Cost of the whole family, one BLAS thread, on a shared machine: 60-65 s of CPU without pyMOR
(``time.process_time``; ``make results``), of which the 100,000-state rod is 22-27 s (its
Hankel bound, 255 quadrature nodes, about half; ``aaa``'s candidate search, which does not
grow with n, most of the rest); 157 s of CPU with pyMOR (``make results-peers``, user + sys),
where pyMOR's low-rank BT (the ``bt`` row and the peer row) and IRKA at 100,000 states are
most of the added time.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from morbench.core.bands import Band
from morbench.core.errors import MorbenchError
from morbench.core.plants import SparsePlant
from morbench.core.reduction_result import ReductionResult, run_and_collect
from morbench.core.score import (
    frequency_grid,
    frequency_response,
    hankel_bound,
    sampled_hinf_error,
    ser_db,
)
from morbench.core.systems import is_stable, system_order
from morbench.core.threads import single_threaded_blas
from morbench.reduction.pymor_bridge import PYMOR_AVAILABLE

__all__ = ["DENSE_LIMIT_MB", "ScalePlant", "family", "scale_rows", "write_scale"]

#: The dense-copy limit of the family's plants (MB): below the 2,000-state rod's 32 MB.
DENSE_LIMIT_MB = 16.0

#: Frequencies of the sampled H-inf error: 50 a decade over [1e-4, 1e4] rad/s.
HINF_GRID = np.geomspace(1e-4, 1e4, 401)

PYMOR_MISSING = "pyMOR not installed (pip install morbench[peers])"


@dataclass(frozen=True)
class ScalePlant:
    """One member of the family: a name, how to build it, the order and band it is scored at."""

    name: str
    kind: str
    build: Callable[[], SparsePlant]
    order: int
    band: Band


def _rod(n: int) -> Callable[[], SparsePlant]:
    def build() -> SparsePlant:
        from morbench_cases.scale import heat_rod

        return SparsePlant(*heat_rod(n), max_dense_mb=DENSE_LIMIT_MB)

    return build


def _chain(masses: int) -> Callable[[], SparsePlant]:
    def build() -> SparsePlant:
        from morbench_cases.scale import mass_spring_chain

        e, a, b, c, d = mass_spring_chain(masses)
        return SparsePlant(a, b, c, d, e, max_dense_mb=DENSE_LIMIT_MB)

    return build


def family(sizes: Iterable[int] = (2000, 10_000, 50_000, 100_000), chain_masses: int = 1000
           ) -> list[ScalePlant]:
    """The family: heat rods of ``sizes`` states (r = 6, [0.01, 1] rad/s) and the mass-spring
    chain of ``chain_masses`` masses (``2 * chain_masses`` states; r = 10, [0.02, 0.5] rad/s,
    the first five modes)."""
    out = [ScalePlant(f"heat-rod-{n}", "heat rod (1-D diffusion, tridiagonal A)", _rod(n), 6,
                      Band(0.01, 1.0, "band")) for n in sizes]
    out.append(ScalePlant(f"mass-spring-{2 * chain_masses}",
                          "mass-spring chain (second order, descriptor E, banded A)",
                          _chain(chain_masses), 10, Band(0.02, 0.5, "band")))
    return out


def _pymor_peer(kind: str) -> Callable[[SparsePlant, int], ReductionResult]:
    """pyMOR's own reductor at its defaults, as a result carrying pyMOR's warnings (ADI that
    misses its tolerance, IRKA that runs out of iterations)."""
    def call(plant: SparsePlant, order: int) -> ReductionResult:
        import control as ct

        from morbench.reduction.pymor_bridge import (
            irka_convergence,
            pymor_attr,
            pymor_warnings,
            to_statespace,
        )

        source = f"pymor-{kind}"
        converged = None
        with pymor_warnings(source):
            fom = plant.to_pymor()
            if kind == "bt":
                rom = pymor_attr("reductors.bt", "BTReductor", source)(fom).reduce(order)
            else:
                reductor = pymor_attr("reductors.h2", "IRKAReductor", source)(fom)
                rom = reductor.reduce(order, tol=IRKA_TOL)
            m = to_statespace(rom)
        if kind == "irka":
            converged = irka_convergence(reductor, IRKA_TOL, source, "pyMOR's maxit=100")[0]
        return ReductionResult(ct.ss(m.A, m.B, m.C, np.array([[plant.D]])), converged=converged)

    def run(plant: SparsePlant, order: int) -> ReductionResult:
        return run_and_collect(lambda: call(plant, order))

    return run


#: IRKA's tolerance in the peer row (the issue's setting).
IRKA_TOL = 1e-4


#: The peers a user with a large plant would run (pyMOR's defaults; IRKA at the issue's tol).
PEERS = {"pyMOR BTReductor": _pymor_peer("bt"), "pyMOR IRKAReductor (tol 1e-4)":
         _pymor_peer("irka")}


def _first_line(e: BaseException) -> str:
    msg = str(e).strip().splitlines()
    text = msg[0] if msg else ""
    return text if isinstance(e, MorbenchError) else f"{type(e).__name__}: {text}"


def scale_rows(members: Iterable[ScalePlant], reducers: Iterable[str], *,
               peers: bool = True) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """Rows of the scale tables and the matching timings, in table order."""
    from morbench.reduction.api import reduce

    rows, timings = [], []
    for m in members:
        plant = m.build()
        w = frequency_grid(m.band)
        h_band = plant(1j * w)
        h_grid = plant(1j * HINF_GRID)
        try:
            sigma = hankel_bound(plant, m.order)
        except Exception as e:  # pragma: no cover - reported in the table
            sigma, sigma_note = math.nan, _first_line(e)
        else:
            sigma_note = ""
        calls: list[tuple[str, str, Callable[[], Any]]] = [
            ("computed", r, lambda r=r, p=plant, m=m: reduce(p, m.order, r, band=m.band,
                                                             return_result=True))
            for r in reducers
        ]
        if peers:
            calls += [("peer", name, lambda fn=fn, p=plant, m=m: fn(p, m.order))
                      for name, fn in PEERS.items()]
        for kind, name, call in calls:
            row: dict[str, Any] = {"plant": m.name, "states": plant.nstates, "kind": kind,
                                   "model": name, "order": m.order, "w1": m.band.w1,
                                   "w2": m.band.w2, "hankel_bound": sigma}
            t0 = time.perf_counter()
            if kind == "peer" and not PYMOR_AVAILABLE:
                out, note = None, PYMOR_MISSING
            else:
                try:
                    with single_threaded_blas():
                        out = call()
                    note = ""
                except Exception as e:  # any failure is a row with its reason
                    out, note = None, _first_line(e)
            elapsed = time.perf_counter() - t0
            model = getattr(out, "model", out)
            if model is not None:
                row.update(_scores(plant, model, w, h_band, h_grid, sigma))
                said = "; ".join(dict.fromkeys(getattr(out, "warnings", []) or []))
                note = f"warning: {said}" if said else ""
            else:
                row.update(ser_f_db=math.nan, hinf_error=math.nan, hinf_over_bound=math.nan,
                           stable=None)
                note = f"failed: {note}"
            if sigma_note:
                note = f"{note}; no Hankel bound: {sigma_note}" if note else sigma_note
            row["note"] = note
            rows.append(row)
            timings.append({"plant": m.name, "states": plant.nstates, "model": name,
                            "time_s": elapsed, "ok": model is not None})
    return rows, timings


def _scores(plant: SparsePlant, model: Any, w: np.ndarray, h_band: np.ndarray,
            h_grid: np.ndarray, sigma: float) -> dict[str, Any]:
    stable = is_stable(model)
    hinf = sampled_hinf_error(plant, model, HINF_GRID, h_grid) if stable else math.inf
    return {"order": system_order(model),
            "ser_f_db": ser_db(h_band, h_band - frequency_response(model, w)),
            "hinf_error": hinf,
            "hinf_over_bound": hinf / sigma if sigma > 0 else math.nan,
            "stable": stable}


def _pymor_version() -> str:
    if not PYMOR_AVAILABLE:
        return (f"{PYMOR_MISSING}: the pyMOR rows are empty here; the same table with pyMOR's "
                "BT and IRKA rows (and the pyMOR-backed `bt`, `irka`, `vf`, `loewner`) is "
                "`scale_pymor.md`, written by `make results-peers`")
    from importlib.metadata import version

    return f"Run with pyMOR {version('pymor')} (the peer rows, and `bt`, `irka`, `vf`, `loewner`)"


def _markdown(df: pd.DataFrame, members: list[ScalePlant]) -> str:
    from morbench.report.markdown import markdown_table

    out = [
        "# Scale: every reducer on large sparse plants\n\n",
        "Written by `morbench results` (`morbench.scale_results`); do not edit. Each plant is a "
        "`morbench.plants.SparsePlant`, reduced through `morbench.reduce(plant, r, method, "
        "band)` and by pyMOR's own reductors (`peer` rows), scored from sparse solves: "
        "`ser_f_db` in the band (eq. 3.2, 100 log-spaced points); `hinf_error` the sampled "
        "peak of |G - Gr| over 401 log-spaced points in [1e-4, 1e4] rad/s, its three largest "
        "local peaks refined (a lower bound of the norm; inf when unstable); `hankel_bound` "
        "sigma_{r+1} from low-rank Gramian factors (`morbench.lowrank`, quadrature of the "
        "frequency-domain integral); `hinf/sigma` >= 1 for any stable order-r model. The "
        f"plants refuse a dense copy above {DENSE_LIMIT_MB:g} MB (`max_dense_mb`; the "
        "2,000-state rod would take 32 MB and dense `bt` 85 s there): a method that must "
        "densify is a failed row saying so. Run times: `results/scale_timings.csv` (the "
        "ratios against pyMOR, measured properly: `docs/scale.md`, `make bench`).\n",
        f"\n{_pymor_version()}.\n",
    ]
    fmt = {"ser_f_db": ".2f", "hinf/sigma": ".3g"}
    for m in members:
        sub = df[df["plant"] == m.name]
        if sub.empty:
            continue
        n = int(sub["states"].iloc[0])
        out.append(f"\n## {m.name}: {m.kind}, {n:,} states, r = {m.order}, band "
                   f"[{m.band.w1:g}, {m.band.w2:g}] rad/s\n\n")
        table = sub[["kind", "model", "order", "ser_f_db", "hinf_error", "hankel_bound",
                     "hinf_over_bound", "stable", "note"]].rename(
            columns={"hinf_over_bound": "hinf/sigma"})
        # the first sentence of each reason (the CSV has all of it)
        table["note"] = [n.split(". ")[0] if isinstance(n, str) else n for n in table["note"]]
        out.append(markdown_table(table, fmt))
    return "".join(out)


def table_stem() -> str:
    """``"scale"`` without pyMOR, ``"scale_pymor"`` with it.

    The two environments give different rows (pyMOR's peers, and the reducers that hand the plant
    to pyMOR), so each writes its own files and the same command in the same environment writes
    byte-identical tables: ``make results`` (no pyMOR) writes ``scale.*``, ``make results-peers``
    (the ``peers`` extra in ``.venv-peers``) writes ``scale_pymor.*``.
    """
    return "scale_pymor" if PYMOR_AVAILABLE else "scale"


def write_scale(out: str | Path, *, members: list[ScalePlant] | None = None,
                reducers: Iterable[str] | None = None, peers: bool = True) -> list[Path]:
    """Write ``scale.csv``, ``scale.md`` and ``scale_timings.csv`` under ``out``."""
    from morbench.core.plugins import available

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    members = family() if members is None else members
    names = sorted(available()) if reducers is None else list(reducers)
    rows, timings = scale_rows(members, names, peers=peers)
    df = pd.DataFrame(rows)
    stem = table_stem()
    paths = [out / f"{stem}.csv", out / f"{stem}.md", out / f"{stem}_timings.csv"]
    df.to_csv(paths[0], index=False, float_format="%.6g")
    paths[1].write_text(_markdown(df, members), encoding="utf-8")
    pd.DataFrame(timings).to_csv(paths[2], index=False, float_format="%.3g")
    return paths


# ``python -m morbench.studies.scale_results OUT`` (``make results-peers``)
if __name__ == "__main__":
    import sys

    for written in write_scale(sys.argv[1] if len(sys.argv) > 1 else "results"):
        print(f"wrote {written}")
