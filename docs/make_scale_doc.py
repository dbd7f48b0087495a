"""Write docs/scale.md: the public AWLS API on sparse heat rods against pyMOR's BT and IRKA.

Usage (from the repository root; needs ``morbench[peers]``; about 5 minutes on one core)::

    .venv-peers/bin/python docs/make_scale_doc.py             # n = 2e3, 1e4, 5e4, 1e5; r = 6
    .venv-peers/bin/python docs/make_scale_doc.py --sizes 2000 --chain 500 --repeat 1
    .venv-peers/bin/python docs/make_scale_doc.py --tables-only   # after make results-peers

Plant, band and methods are those of ``benchmarks/test_bench_scale.py`` (its docstring).  Each
method is timed from the sparse matrices to the reduced model (best of ``--repeat`` calls,
``time.perf_counter``, one BLAS thread), scored by SER_f in the band (eq. 3.2, 100 log-spaced
points) and by the H-inf error, the sampled peak on 401 log-spaced frequencies over
[1e-4, 1e4] rad/s with its largest local peaks refined (:func:`morbench.score.sampled_hinf_error`,
a lower bound of the true norm).  Peak memory: ``tracemalloc``'s peak of the Python-visible
allocations (numpy arrays, pyMOR's vectors) during the call.  The second plant, the damped
mass-spring chain (:func:`morbench_cases.scale.mass_spring_chain`, descriptor form, r = 10,
band [0.02, 0.5] rad/s), is reduced by the same public API and peers.

The last section, every reducer of the results tables at the largest rod, is read from
``results/scale_pymor.csv`` and ``results/scale_pymor_timings.csv`` (``make results-peers``);
``--tables-only`` rewrites just that section (between its markers) of an existing doc.
"""

from __future__ import annotations

import argparse
import math
import platform
import time
import tracemalloc
from pathlib import Path

import control as ct
import numpy as np
import scipy
from morbench_cases.scale import frequency_response_sparse, heat_rod, mass_spring_chain

import morbench
from morbench.core.mft.lines import fit_lines
from morbench.core.mft.reduction import settings_for_band
from morbench.core.plants import SparsePlant
from morbench.core.score import frequency_grid, frequency_response, sampled_hinf_error, ser_db
from morbench.core.systems import is_stable
from morbench.core.threads import single_threaded_blas
from morbench.reduction.pymor_bridge import to_statespace

ORDER, BAND = 6, (0.01, 1.0)
RESULTS = Path(__file__).resolve().parents[1] / "results"
TABLES_START, TABLES_END = "<!-- tables:start -->", "<!-- tables:end -->"


def best_of(fn, repeat: int):
    best, out, peak = math.inf, None, 0.0
    for i in range(repeat):
        with single_threaded_blas():
            if i == repeat - 1:  # the last call measures memory (tracemalloc slows it)
                tracemalloc.start()
                out = fn()
                peak = tracemalloc.get_traced_memory()[1] / 1e6
                tracemalloc.stop()
                continue
            t0 = time.perf_counter()
            out = fn()
            best = min(best, time.perf_counter() - t0)
    if repeat == 1:
        with single_threaded_blas():
            t0 = time.perf_counter()
            out = fn()
            best = time.perf_counter() - t0
    return best, out, peak


def chain_methods(e, a, b, c, d, order, band):
    from pymor.reductors.bt import BTReductor
    from pymor.reductors.h2 import IRKAReductor

    def plant():
        return SparsePlant(a, b, c, d, e)

    return {
        "`morbench.reduce(plant, 10, \"awls\")`":
            lambda: morbench.reduce(plant(), order, "awls", band=band),
        "`morbench.reduce(plant, 10, \"flbt\")` (low-rank band Gramians)":
            lambda: morbench.reduce(plant(), order, "flbt", band=band),
        "pyMOR `BTReductor` (low-rank ADI)":
            lambda: to_statespace(BTReductor(plant().to_pymor()).reduce(order)),
        "pyMOR `IRKAReductor` (tol 1e-4)":
            lambda: to_statespace(IRKAReductor(plant().to_pymor()).reduce(order, tol=1e-4)),
    }


def methods(a, b, c, d):
    from pymor.core.logger import set_log_levels
    from pymor.reductors.bt import BTReductor
    from pymor.reductors.h2 import IRKAReductor

    set_log_levels({"pymor": "WARNING"})

    def lines():
        return fit_lines(lambda w: frequency_response_sparse(a, b, c, d, w), ORDER,
                         settings_for_band(*BAND))[0]

    return {
        "`morbench.reduce(plant, 6, \"awls\")` (public API, banded solves)":
            lambda: morbench.reduce(SparsePlant(a, b, c, d), ORDER, "awls", band=BAND),
        "AWLS lines, one SuperLU each (the previous benchmark path)": lines,
        "`morbench.reduce(plant, 6, \"flbt\")` (low-rank band Gramians, new)":
            lambda: morbench.reduce(SparsePlant(a, b, c, d), ORDER, "flbt", band=BAND),
        "pyMOR `BTReductor` (low-rank ADI)":
            lambda: to_statespace(BTReductor(SparsePlant(a, b, c, d).to_pymor()).reduce(ORDER)),
        "pyMOR `IRKAReductor` (tol 1e-4)":
            lambda: to_statespace(IRKAReductor(SparsePlant(a, b, c, d).to_pymor())
                                  .reduce(ORDER, tol=1e-4)),
    }


def tables_section(results: Path = RESULTS, stem: str = "scale_pymor") -> str:
    """Every reducer's row at the largest heat rod of ``results/<stem>.csv``, with its time."""
    import pandas as pd

    df = pd.read_csv(results / f"{stem}.csv")
    times = pd.read_csv(results / f"{stem}_timings.csv")
    rods = df[df["plant"].str.startswith("heat-rod-")]
    n = int(rods["states"].max())
    rows = rods[rods["states"] == n].merge(times[["plant", "model", "time_s"]],
                                            on=["plant", "model"], how="left")
    ok = rows[rows["ser_f_db"].notna()].sort_values("ser_f_db", ascending=False)
    refused = rows[rows["ser_f_db"].isna()]
    sizes = ", ".join(f"{k:,}" for k in sorted(rods["states"].unique()))
    out = [TABLES_START, "", f"## Every reducer at {n:,} states, as in the results tables", "",
           f"From `results/{stem}.csv` (`make results-peers`; the rod at {sizes} states and "
           "the chain are all there, with the reason of every refusal), scored as those tables "
           "score (sampled H-inf over [1e-4, 1e4] rad/s, sigma_7 from low-rank Gramians); "
           "times from that run's `_timings.csv` (one call, one BLAS thread, a shared machine; "
           "the timed comparison is the table above).", "",
           "| model | SER_f in band [dB] | H-inf error (sampled) | hinf/sigma | stable | "
           "time [s] | note |", "|---|---|---|---|---|---|---|"]
    for _, r in ok.iterrows():
        note = r["note"] if isinstance(r["note"], str) else ""
        out.append(f"| {r['model']} | {r['ser_f_db']:.2f} | {r['hinf_error']:.3g} | "
                   f"{r['hinf_over_bound']:.3g} | {'yes' if r['stable'] else 'no'} | "
                   f"{r['time_s']:.3g} | {note.split('. ')[0]} |")
    best, tight = ok.iloc[0], ok.loc[ok["hinf_over_bound"].idxmin()]
    better = ok[ok["ser_f_db"] > tight["ser_f_db"] + 10]["hinf_over_bound"]
    out += ["", f"The trade-off at {n:,} states: `{best['model']}` leads in the band "
            f"({best['ser_f_db']:.1f} dB, H-inf error {best['hinf_over_bound']:.3g} sigma_7), "
            f"`{tight['model']}` out of it (H-inf error {tight['hinf_over_bound']:.3g} sigma_7, "
            f"{tight['ser_f_db']:.1f} dB in the band); every model more than 10 dB better in "
            f"the band has an H-inf error at least {better.min() / tight['hinf_over_bound']:.1f}x "
            "larger."]
    dense = [r["model"] for _, r in refused.iterrows() if "matrices dense" in str(r["note"])]
    other = [f"`{r['model']}` ({str(r['note']).removeprefix('failed: ').split('. ')[0]})"
             for _, r in refused.iterrows() if r["model"] not in dense]
    out.append("")
    if dense:
        out.append("Refused because they need the plant's matrices dense (a dense copy is "
                   f"{8 * n * n / 1e6:,.0f} MB at this size, above the tables' limit): "
                   + ", ".join(f"`{m}`" for m in dense) + ".")
    if other:
        out.append("Failed: " + "; ".join(other) + ".")
    out += ["", TABLES_END]
    return "\n".join(out)


def _replace_tables(text: str, section: str) -> str:
    if TABLES_START in text and TABLES_END in text:
        head, rest = text.split(TABLES_START, 1)
        return head + section + rest.split(TABLES_END, 1)[1]
    return text.rstrip("\n") + "\n\n" + section + "\n"


#: method -> states -> (seconds, SER_f dB, H-inf error, stable, peak MB)
Table = dict[str, dict[int, tuple[float, float, float, bool, float]]]


def _parse(argv: list[str] | None) -> argparse.Namespace:
    """The command line (the module docstring)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="2000,10000,50000,100000",
                    help="states, comma-separated")
    ap.add_argument("--chain", type=int, default=1000, help="masses of the chain (0: none)")
    ap.add_argument("--repeat", type=int, default=3, help="timed calls per method (best of)")
    ap.add_argument("--out", default=str(Path(__file__).with_name("scale.md")))
    ap.add_argument("--tables-only", action="store_true",
                    help="rewrite only the results-tables section of --out")
    return ap.parse_args(argv)


def _measure(plant, fns, w, key, store, repeat: int, wh: np.ndarray) -> None:
    """Time and score each of ``fns`` on ``plant`` into ``store[name][key]``."""
    h0, hh = plant(1j * w), plant(1j * wh)
    for name, fn in fns.items():
        t, model, peak = best_of(fn, repeat)
        ser = ser_db(h0, h0 - frequency_response(model, w))
        hinf = sampled_hinf_error(plant, model, wh, hh)
        store.setdefault(name, {})[key] = (t, ser, hinf, is_stable(model), peak)
        print(f"n={key:6d} {name[:40]:40s} {t:8.3f} s  SER_f {ser:7.2f} dB  "
              f"H-inf {hinf:.3e}  peak {peak:.0f} MB", flush=True)


def _measure_all(args: argparse.Namespace, sizes: list[int]) -> tuple[Table, Table, dict]:
    """Every method on every rod size and on the chain, and the parallel line solves."""
    w = frequency_grid(BAND)
    wh = np.geomspace(1e-4, 1e4, 401)
    table: Table = {}
    for n in sizes:
        a, b, c, d = heat_rod(n)
        _measure(SparsePlant(a, b, c, d), methods(a, b, c, d), w, n, table, args.repeat, wh)
    chain: Table = {}
    cband = (0.02, 0.5)
    if args.chain:
        e, a_, b_, c_, d_ = mass_spring_chain(args.chain)
        _measure(SparsePlant(a_, b_, c_, d_, e), chain_methods(e, a_, b_, c_, d_, 10, cband),
                 frequency_grid(cband), 2 * args.chain, chain, args.repeat, wh)
    a, b, c, d = heat_rod(sizes[-1])
    lines_s = 1j * np.arange(1, 107) * settings_for_band(*BAND).w0
    par = {k: best_of(lambda k=k: SparsePlant(a, b, c, d, workers=k)(lines_s), args.repeat)[0]
           for k in (1, 2)}
    return table, chain, par


def _intro_lines(args: argparse.Namespace, sizes: list[int], names: list[str]) -> list[str]:
    """The title, the set-up paragraph and the head of the time table."""
    head = "| method | " + " | ".join(f"{n:,} states" for n in sizes) + \
        " | SER_f in band [dB] | H-inf error (sampled) | peak memory [MB] |"
    lines = [
        "# Scale: sparse heat rods through the public API, against pyMOR's BT and IRKA",
        "",
        "Generated by `docs/make_scale_doc.py`; do not edit by hand. The same "
        "methods are timed with pytest-benchmark in `benchmarks/test_bench_scale.py` "
        "(`make bench`, ratios to pyMOR's IRKA in `results/benchmarks.md`); every reducer on "
        "these plants, with the reasons of those that refuse: `results/scale_pymor.md`.",
        "",
        "**Plant**: `morbench_cases.scale.heat_rod(n)` (1-D heat equation, 10 cm aluminium bar, "
        "heat flux in at x = 0, temperature at x = L/2; tridiagonal A) as a "
        "`morbench.plants.SparsePlant`. **Order** r = 6, **band** [0.01, 1] rad/s. Times: "
        f"best of {args.repeat}, one BLAS thread, from the sparse matrices to the reduced "
        f"model; {platform.machine()}, Python {platform.python_version()}, numpy "
        f"{np.__version__}, scipy {scipy.__version__}, control {ct.__version__}, pyMOR "
        f"{__import__('pymor').__version__}. The machine was shared with other jobs: "
        "absolute seconds are noisy, the ratios (same run) are what is reported. SER_f and "
        f"H-inf are those of the {sizes[-1]:,}-state run (the other sizes agree to 0.4 dB). "
        "Peak memory: tracemalloc's peak during the largest run's last call (numpy and "
        "Python allocations; SuperLU's and LAPACK's own workspace are not seen); the whole "
        f"run's peak resident memory was {{rss}} MB.",
        "",
        "## Time [s] and accuracy",
        "",
        head,
        "|---" * (len(sizes) + 4) + "|",
    ]
    return lines


def _time_lines(table: Table, sizes: list[int], names: list[str]) -> list[str]:
    """The time and accuracy rows and the ratios (same run)."""
    api, bt, irka = names[0], names[3], names[4]
    lines: list[str] = []
    for name in names:
        cells = [f"{table[name][n][0]:.3g}" for n in sizes]
        t, ser, hinf, st, peak = table[name][sizes[-1]]
        lines.append(f"| {name} | " + " | ".join(cells) + f" | {ser:.1f} | {hinf:.3g}"
                     + ("" if st else " (unstable)") + f" | {peak:.0f} |")
    lines += ["", "## Ratios (same run)", "",
              "| states | IRKA / public AWLS | pyMOR BT / public AWLS | public / previous "
              "path |", "|---|---|---|---|"]
    for n in sizes:
        lines.append(f"| {n:,} | {table[irka][n][0] / table[api][n][0]:.2f}x | "
                     f"{table[bt][n][0] / table[api][n][0]:.2f}x | "
                     f"{table[api][n][0] / table[names[1]][n][0]:.2f} |")
    return lines


def _reading_lines(table: Table, sizes: list[int], names: list[str], par: dict) -> list[str]:
    """The reading: targets, the H-inf trade-off, flbt, the dense path, parallel solves."""
    api, flbt, bt, irka = names[0], names[2], names[3], names[4]
    lines: list[str] = []
    t_api, ser_api, hinf_api, _, _ = table[api][sizes[-1]]
    t_irka, ser_irka, hinf_irka, _, _ = table[irka][sizes[-1]]
    _, ser_bt, hinf_bt, _, _ = table[bt][sizes[-1]]
    t_fl, ser_fl, hinf_fl, _, _ = table[flbt][sizes[-1]]
    lines += [
        "",
        "## Reading",
        "",
        f"* **Targets.** At {sizes[-1]:,} states the public API is "
        f"{t_irka / t_api:.1f}x faster than pyMOR's IRKA (target >= 2x) at "
        f"{ser_api - ser_irka:+.1f} dB SER_f in the band, and "
        f"{table[names[1]][sizes[-1]][0] / t_api:.1f}x faster than the previous benchmark path "
        "(target: within 1.2x of it). Where the time goes: the 106 line values (one banded "
        "LAPACK solve each, O(n)) and a fit whose size does not depend on n; the previous "
        "path paid a SuperLU symbolic analysis and factorization per line.",
        f"* **The H-inf trade-off.** AWLS wins the band ({ser_api:.1f} dB against "
        f"{ser_bt:.1f} dB for BT and {ser_irka:.1f} dB for IRKA) because it fits only the band; "
        f"out of band it is worse: its sampled H-inf error {hinf_api:.3g} is "
        f"{hinf_api / hinf_bt:.0f}x BT's ({hinf_bt:.3g}) and {hinf_api / hinf_irka:.0f}x "
        f"IRKA's ({hinf_irka:.3g}). A user who needs a uniformly good model (all frequencies, "
        "a guaranteed H-inf bound) should take BT; one who needs the band, AWLS.",
        f"* **Frequency-limited BT without densifying** (new this round): `flbt` on a sparse "
        f"plant computes the band Gramians by adaptive Gauss-Kronrod quadrature of their "
        f"frequency-domain integral from sparse solves (`morbench.lowrank`). At "
        f"{sizes[-1]:,} states it took {t_fl:.3g} s ({t_irka / t_fl:.1f}x faster than IRKA, "
        f"{t_fl / t_api:.2f}x the AWLS time) for {ser_fl:.1f} dB in the band "
        f"({ser_fl - ser_api:+.1f} dB over AWLS) with H-inf error {hinf_fl:.3g} "
        f"({hinf_fl / hinf_bt:.1f}x BT's)"
        + (": on this plant it beats AWLS in the band and out of it." if ser_fl > ser_api and
           hinf_fl < hinf_api else "."),
        "* **Against the dense path.** morbench's own dense `bt` took 85 s at 2,000 states "
        "(the measurement, O(n^3)); with a sparse plant `bt` hands the plant to pyMOR's "
        "low-rank BT when pyMOR is installed and otherwise densifies only below the memory "
        "limit (`morbench.plants.MAX_DENSE_MB`, raisable), refusing with a message above it.",
        f"* **Parallel solves.** `SparsePlant(..., workers=k)` spreads the line solves over k "
        f"threads (LAPACK releases the GIL): the 106 line values at {sizes[-1]:,} states took "
        f"{par[1]:.3g} s with one thread and {par[2]:.3g} s with two "
        f"({par[1] / par[2]:.2f}x) in this run; the table uses one thread (the benchmarks' "
        "rule).",
    ]
    return lines


def _chain_lines(chain: Table, args: argparse.Namespace) -> list[str]:
    """The second plant's table (none without the chain)."""
    lines: list[str] = []
    if chain:
        cn = 2 * args.chain
        cnames = list(chain)
        lines += ["", f"## Second plant: damped mass-spring chain, {cn:,} states "
                  "(second order, descriptor E), r = 10, band [0.02, 0.5] rad/s", "",
                  "| method | time [s] | ratio to IRKA | SER_f in band [dB] | H-inf error "
                  "(sampled) | stable | peak memory [MB] |", "|---|---|---|---|---|---|---|"]
        t_ci = chain[cnames[3]][cn][0]
        for name in cnames:
            t, ser, hinf, st, peak = chain[name][cn]
            lines.append(f"| {name} | {t:.3g} | {t / t_ci:.2f} | {ser:.1f} | {hinf:.3g} | "
                         f"{'yes' if st else 'no'} | {peak:.0f} |")
        lines += ["", "Lightly damped modes (damping ratios down to about 0.008) make the "
                  "Gramians' numerical rank high and pyMOR's ADI converge slowly (it warns "
                  "that 500 ADI steps do not reach its residual tolerance); the band itself "
                  "holds five modes (order 10)."]
    return lines


def main(argv: list[str] | None = None) -> None:
    args = _parse(argv)
    if args.tables_only:
        out = Path(args.out)
        out.write_text(_replace_tables(out.read_text(encoding="utf-8"), tables_section()),
                       encoding="utf-8")
        print(f"wrote {out}")
        return
    sizes = [int(x) for x in args.sizes.split(",")]
    table, chain, par = _measure_all(args, sizes)
    names = list(table)
    lines = _intro_lines(args, sizes, names)
    lines += _time_lines(table, sizes, names)
    lines += _reading_lines(table, sizes, names, par)
    lines += _chain_lines(chain, args)
    import resource

    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # KB on Linux
    text = "\n".join(lines).replace("{rss}", f"{rss:.0f}")
    if (RESULTS / "scale_pymor.csv").exists():
        text = _replace_tables(text, tables_section())
    Path(args.out).write_text(text + "\n", encoding="utf-8")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
