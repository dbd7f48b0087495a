"""``results/f18_*``: the F-18 Monte Carlo tables (Shen Tables 5.1-5.3), Gilbert's check at the
NASA noise level, the Appendix C initial-state comparison, and figures like 5.7 and 5.13.
Written by :func:`write_f18_results` (``morbench results``)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from morbench.identification.f18.case import load_case
from morbench.identification.f18.montecarlo import STUDIES, run_study

__all__ = ["write_f18_results", "gilbert_table", "initial_state_table"]


def _fmt(v: Any) -> str:
    if isinstance(v, (bool, np.bool_)):
        return "yes" if v else "no"
    if v is None or (isinstance(v, float) and not np.isfinite(v)):
        return "—"
    if isinstance(v, (float, np.floating)):
        return f"{v:.4g}"
    return str(v)


def _md(df: pd.DataFrame) -> str:
    head = "| " + " | ".join(df.columns) + " |\n|" + "---|" * len(df.columns) + "\n"
    return head + "".join("| " + " | ".join(_fmt(v) for v in row) + " |\n"
                          for row in df.itertuples(index=False))


def gilbert_table(df: pd.DataFrame, res: dict, *, nnsr: int = 100) -> pd.DataFrame:
    """§5.3.5 at NNSR = ``nnsr``: the 2I4O Monte Carlo's estimates ``res`` (from
    ``run_study(..., keep=...)``) whose residues are all rank one, with ``sigma_max`` = the
    largest (and, stricter, the smallest) Monte Carlo std of the numerator coefficients."""
    from morbench.core.realization import gilbert_realization

    study = STUDIES["lateral-2I4O"]
    case = load_case(study.case)
    sub = df[(df["study"] == "lateral-2I4O") & (df["nnsr"] == nnsr)
             & df["param"].str.startswith("B[")]
    rows = []
    import control as ct

    p, m, nb1 = len(study.outputs), len(case.inputs), int(case.experiment["num_degree"]) + 1
    for label, sig in (("max numerator std", float(sub["std"].max())),
                       ("min numerator std", float(sub["std"].min())),
                       ("1e-8 (exact)", 1e-8)):
        ones, orders = 0, []
        for th in res["theta"]:
            num = th[: p * m * nb1].reshape(p, m, nb1)
            den = np.concatenate([[1.0], th[p * m * nb1:]])
            H = ct.tf([[list(num[k, j]) for j in range(m)] for k in range(p)],
                      [[list(den)] * m] * p)
            g = gilbert_realization(H, precision=sig)
            ones += int(g.all_rank_one)
            orders.append(g.order)
        rows.append({"sigma_max": label, "value": sig, "runs": len(res["theta"]),
                     "all R_i rank one": ones, "minimal orders seen": sorted(set(orders))})
    return pd.DataFrame(rows)


def initial_state_table(runs: int = 50, seed: int = 14) -> pd.DataFrame:
    """Appendix C against least squares on the NASA lateral model (B.1), x0 = (0.5 deg, -1
    deg/s, 0.3 deg/s, 2 deg), the case's inputs, noise at NNSR = 0 and 100 %."""
    from scipy import signal

    from morbench.identification.initial_state import lstsq_initial_state, observer_initial_state

    case = load_case("f18-lateral")
    sys = case.state_space()
    df = case.data()
    t = df["t"].to_numpy()
    U = df[case.inputs].to_numpy()
    d = np.pi / 180
    x0 = np.array([0.5, -1.0, 0.3, 2.0]) * d
    y = signal.lsim((sys.A, sys.B, sys.C, sys.D), U, t, X0=x0)[1]
    sig = case.unit_sigma()
    rng = np.random.default_rng(seed)
    rows = []
    for nnsr in (0, 100):
        est = {"observer": [], "lstsq": []}
        for _ in range(runs if nnsr else 1):
            yn = y + rng.standard_normal(y.shape) * sig * nnsr / 100
            est["observer"].append(observer_initial_state(sys, t, U, yn).x0)
            est["lstsq"].append(lstsq_initial_state(sys, t, U, yn).x0)
        for meth, xs in est.items():
            xs = np.array(xs) / d
            for i, st in enumerate(case.outputs):
                rows.append({"nnsr": nnsr, "method": meth, "state": st, "true [deg]": x0[i] / d,
                             "mean [deg]": xs[:, i].mean(),
                             "std [deg]": xs[:, i].std(ddof=1) if len(xs) > 1 else 0.0})
    out = pd.DataFrame(rows)
    ob = out[out.method == "observer"].set_index(["nnsr", "state"])["std [deg]"]
    ls = out[out.method == "lstsq"].set_index(["nnsr", "state"])["std [deg]"]
    ratio = (ob / ls.where(ls > 0)) ** 2
    out["var observer / var lstsq"] = [ratio.get((r.nnsr, r.state), np.nan)
                                       if r.method == "observer" else np.nan
                                       for r in out.itertuples()]
    return out


def _nnsr_axis(ax: Any, df: pd.DataFrame) -> None:
    levels = sorted(df["nnsr"].unique())
    ax.set_xscale("log")
    ax.set_xticks(levels)
    ax.set_xticklabels([str(v) for v in levels])
    ax.minorticks_off()
    ax.set_xlabel("NNSR [%]")


def _figures(df: pd.DataFrame, out: Path) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    written = []

    def se_rows(study: str, ch: str) -> pd.DataFrame:
        return df[(df["study"] == study) & (df["param"] == f"S/E {ch}")]

    fig, ax = plt.subplots(figsize=(6, 4))
    for ch, col in (("alpha", "C0"), ("q", "C1")):
        r = se_rows("longitudinal", ch)
        ax.errorbar(r["nnsr"], r["mean"], r["std"], color=col, marker="o", capsize=3,
                    label=f"{ch} (ours)")
        ax.plot(r["nnsr"], r["thesis_mean"], color=col, ls="--", marker="x",
                label=f"{ch} (Table 5.1)")
    _nnsr_axis(ax, df)
    ax.set_ylabel("S/E [dB]")
    ax.set_title("F-18 longitudinal, Algorithm 6, 50 runs (cf. Fig. 5.7)")
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
    ax.grid(alpha=0.3)
    p = out / "f18_fig5_7_longitudinal_ser.png"
    fig.tight_layout()
    fig.savefig(p, dpi=110, bbox_inches="tight")  # the legend outside the data
    plt.close(fig)
    written.append(p)

    fig, axes = plt.subplots(1, 3, figsize=(11, 3.6), sharey=True)
    for ax, ch in zip(axes, ("beta", "p", "r"), strict=True):
        for study, col in (("lateral-2I4O", "C0"), ("lateral-2I3O", "C3")):
            r = se_rows(study, ch)
            ax.errorbar(r["nnsr"], r["mean"], r["std"], color=col, marker="o", capsize=3,
                        label=f"{study[-4:]} ours")
            ax.plot(r["nnsr"], r["thesis_mean"], color=col, ls="--", marker="x",
                    label=f"{study[-4:]} thesis")
        _nnsr_axis(ax, df)
        ax.set_title(f"S/E {ch}")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("S/E [dB]")
    axes[-1].legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
    fig.suptitle("F-18 lateral, Algorithm 7, 2I3O vs 2I4O, 50 runs (cf. Fig. 5.13)")
    fig.tight_layout()
    p = out / "f18_fig5_13_lateral_ser.png"
    fig.savefig(p, dpi=110, bbox_inches="tight")  # the legend outside the data
    plt.close(fig)
    written.append(p)
    return written


def _summary(df: pd.DataFrame) -> pd.DataFrame:
    rows = []
    for (study, lv), g in df.groupby(["study", "nnsr"], sort=False):
        par = g[~g["param"].str.startswith("S/E")]
        cmp_ = g[g["agrees_2se"].notna()]
        rows.append({
            "study": study, "NNSR %": lv,
            "max |bias|/std": float(np.nanmax(np.abs(par["bias/std"]))),
            "median MSE/CRLB": float(np.nanmedian(par["mse/crlb"])),
            "95 % interval coverage (median, min)":
                f"{np.nanmedian(par['coverage_95']):.2f}, {np.nanmin(par['coverage_95']):.2f}",
            "rows compared": len(cmp_),
            "agree within 2 MC SE": int(cmp_["agrees_2se"].astype(bool).sum()),
            "median std / printed std": float(np.nanmedian(g["std_ratio"])),
            "converged": int(g["converged"].iloc[0]), "runs": int(g["runs"].iloc[0]),
        })
    return pd.DataFrame(rows)


def _write_table54(out: Path, workers: int | None) -> list[Path]:
    from morbench.identification.f18 import bandwidth

    tab = bandwidth.bandwidth_table(workers=workers)
    p_csv = out / "f18_table54.csv"
    tab.to_csv(p_csv, index=False, float_format="%.6g")
    summ = tab.groupby("method", sort=False).agg(
        **{"stable share (all Fb)": ("stable share", "mean"),
           "median S/E min [dB]": ("median S/E [dB]", "min"),
           "median S/E max [dB]": ("median S/E [dB]", "max")}).reset_index()
    doc = (bandwidth.__doc__ or "").strip().split("\n\n", 1)[1]
    p_md = out / "f18_table54.md"
    p_md.write_text(
        "# Table 5.4 in kind: sensitivity to the modulating bandwidth Fb, live\n\n"
        + " ".join(doc.split()) + "\n\n## Per method, over Fb = 0.3 ... 1.0 Hz\n\n" + _md(summ)
        + "\n## Every cell\n\n" + _md(tab), encoding="utf-8")
    return [p_csv, p_md]


def write_f18_results(out: str | Path = "results", *, figures: bool = True,
                      workers: int | None = 1, quiet: bool = True) -> list[Path]:
    """Run the three Monte Carlo studies (50 runs x 5 levels each) and write ``f18_*``."""
    out = Path(out)
    kept: dict[str, dict] = {name: {} for name in STUDIES}
    frames = [run_study(name, workers=workers, quiet=quiet, keep=kept[name]) for name in STUDIES]
    df = pd.concat(frames, ignore_index=True)
    written = []
    p = out / "f18_montecarlo.csv"
    df.to_csv(p, index=False, float_format="%.6g")
    written.append(p)
    gil = gilbert_table(df, kept["lateral-2I4O"][100])
    ic = initial_state_table()
    cols = ["nnsr", "param", "true", "mean", "std", "bias/std", "thesis_mean", "thesis_std",
            "agrees_2se", "std_ratio", "crlb_std", "mse/crlb", "coverage_95"]
    text = [
        "# F-18 identification, Shen ch. 5, live: Monte Carlo of Tables 5.1-5.3\n\n",
        "Generated by `morbench results` (`morbench.f18.report`); how it is set up and what the "
        "comparison means: `docs/f18.md`.  True systems: the printed NASA models A.2 and B.2, "
        "driven from rest by the synthesized pilot inputs of `cases/f18/` (not the flight "
        "inputs: the numbers differ, the pattern is compared); white Gaussian output noise, "
        "NNSR = 100 % is sigma_alpha 0.1 deg, sigma_q 0.05 deg/s (longitudinal) and sigma_beta "
        "0.1 deg, sigma_p = sigma_r 0.05 deg/s, sigma_phi 0.01 deg (lateral); 50 seeded runs per "
        "level; Algorithm 6 with nu = 0.25 (Table 5.1's heading), Algorithm 7 with nu = 1, M = 9 "
        "and 10.  S/E: zero-state response of the estimate against the noise-free output "
        "(eq. 5.1).  `agrees_2se`: |mean - printed mean| <= 2 sqrt(std^2/50 + printed std^2/50). "
        "`crlb_std`: Cramer-Rao standard deviation (output-error ML, same parametrization, known "
        "zero initial state); `mse/crlb` = mean squared error / CRLB variance; `coverage_95`: "
        "share of runs whose own +/- 1.96 standard errors (the fit's sandwich covariance) "
        "cover the "
        "true value (nominal 0.95).  Every row, "
        "numerators included: `f18_montecarlo.csv`.\n\n",
        "## Summary\n\n", _md(_summary(df)), "\n",
    ]
    for name, st in STUDIES.items():
        sub = df[df["study"] == name]
        if name != "longitudinal":  # printed numerators illegible: show the denominator + S/E
            sub = sub[~sub["param"].str.startswith("B[")]
        text += [f"## {name} (Table {st.table})\n\n", _md(sub[cols]), "\n"]
    text += [
        "## Gilbert's realization check at NNSR = 100 % (§5.3.5)\n\n",
        "The 50 2I4O estimates at the NASA noise level; tolerance delta_SVD = sigma_max "
        "||R_i||_inf.\n\n", _md(gil), "\n",
        "## Appendix C: reversed-time observer vs least squares (NASA B.1, 50 runs)\n\n",
        "Observer poles -10/T (1, 1.1, 1.2, 1.3) (e^{-(A+LC)T} ~ 4.5e-5).  Least squares is the "
        "minimum-variance linear estimate under white noise.\n\n", _md(ic), "\n",
    ]
    p = out / "f18_montecarlo.md"
    p.write_text("".join(text), encoding="utf-8")
    written.append(p)
    written += _write_table54(out, workers)
    if figures:
        written += _figures(df, out / "figures")
    return written
