"""Figures and the HTML page of an iteration (``diagnose --iterate --plot/--report``)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from morbench.core.errors import MorbenchError

__all__ = ["iterate_figures", "write_iterate_page"]


def _folder(folder: str | Path) -> Path:
    p = Path(folder)
    if p.exists() and not p.is_dir():
        raise MorbenchError(f"--plot {p} is a file; give a folder for the figures")
    if not p.parent.exists():
        raise MorbenchError(f"--plot {p}: the folder {p.parent} does not exist; create it first")
    p.mkdir(exist_ok=True)
    return p


def iterate_figures(res: Any, folder: str | Path | None) -> list[Path]:
    """``iterate_bands.png``: SER per band at each step against the noise ceiling per band;
    ``iterate_spectrum.png``: the residual spectrum of the model as given and of the final
    model over the noise floor.  ``res`` is an :class:`~morbench.diagnosis.iterate.Iteration`."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if folder is None:
        return []
    out = _folder(folder)
    files = []
    rows = [("as given", res["start"]["bands"])] + [
        (f"{s['step']}: +{s['kind']}", s["bands"]) for s in res["steps"]]
    centers = [math.sqrt(b["band"][0] * b["band"][1]) for b in rows[0][1]]
    fig, ax = plt.subplots(figsize=(7, 4))
    for label, bands in rows:
        ax.semilogx(centers, [np.nan if b["ser_db"] is None else b["ser_db"] for b in bands],
                    "o-", label=label)
    last = rows[-1][1]
    ax.semilogx(centers, [np.nan if b["noise_ceiling_db"] is None else b["noise_ceiling_db"]
                          for b in last], "k--", label="noise ceiling")
    ax.set_xlabel("band centre [rad/s]")
    ax.set_ylabel("SER [dB]")
    ax.set_title("the error falling, band by band")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    p = out / "iterate_bands.png"
    fig.savefig(p, dpi=90)
    plt.close(fig)
    files.append(p)
    fig, ax = plt.subplots(figsize=(7, 4))
    for cmp, label in ((res.compares[0], "as given"), (res.compares[-1], "final")):
        sp = cmp.spectra
        ax.loglog(sp["w"][1:], sp["residual_psd"][1:], label=f"residual, {label}")
    sp = res.compares[-1].spectra
    ax.loglog(sp["w"][1:], sp["noise_psd"][1:], "k--", label="noise floor")
    ax.set_xlabel("frequency [rad/s]")
    ax.set_ylabel("PSD")
    ax.set_title("residual spectrum before and after")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    p = out / "iterate_spectrum.png"
    fig.savefig(p, dpi=90)
    plt.close(fig)
    files.append(p)
    return files


def write_iterate_page(res: dict[str, Any], folder: str | Path, figures: list[Path]) -> Path:
    """``folder/index.html``: the stop reason, the steps table and the figures (the diagnosis
    page's writer, :func:`morbench.report.html.write_diagnosis_page`)."""
    from morbench.report.html import write_diagnosis_page

    start = res["start"]
    page = {
        "verdict": res["stop_reason"] + (f" Advice: {res['advice']}" if res.get("advice")
                                         else ""),
        "data": res["data"],
        "baseline": {"ser_db": start["ser_db"], "noise_ceiling_db": start["noise_ceiling_db"],
                     "figures": [str(p) for p in figures], "bands": [
                         {**b, "failing": False} for b in start["bands"]]},
        "steps": [{k: v for k, v in s.items() if k not in ("rejected", "spec")}
                  for s in res["steps"]],
    }
    return write_diagnosis_page(page, folder)
