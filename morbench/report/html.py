"""The HTML report: ``results/index.html`` and a page per case, and one diagnosis page.

Every page is one self-contained file: the style sheet and the few lines of JavaScript that sort
a table when its header is clicked are inlined, nothing is fetched from the network, and every
table and figure reads without JavaScript (the figures are the PNG files next to the pages,
linked relatively).  Tables come from pandas (``DataFrame.to_html``); the prose notes under
results/ (evidence, the thesis comparisons, the identification and diagnosis tables, whatever
Markdown a results writer adds) are converted with Python-Markdown.

* :func:`write_site` — ``index.html`` (the headline table, the cases, the notes) beside the
  ``results/`` files, ``CASE.html`` per case (its figures, every band's table, its evidence
  notes) and ``NOTE.html`` per Markdown note.
* :func:`write_diagnosis_page` — ``index.html`` of one ``morbench diagnose --report DIR``.
"""

from __future__ import annotations

import html
import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import markdown
import pandas as pd

from morbench.core.errors import MorbenchError
from morbench.core.floors import floored_text
from morbench.core.paths import atomic_write_text
from morbench.reduction import cases as cases_mod
from morbench.reduction.cases import Case
from morbench.report.front_page import (
    diagnosis_headline,
    identification_headline,
    reduction_headline,
)

__all__ = ["page", "report_folder", "table_html", "write_diagnosis_page", "write_site"]

_CSS = """
body{font-family:system-ui,-apple-system,"Segoe UI",Roboto,sans-serif;margin:1.5em auto;
max-width:1200px;padding:0 1em;color:#222;line-height:1.45}
h1{font-size:1.5em}h2{font-size:1.2em;margin-top:1.6em;border-bottom:1px solid #ddd}
table{border-collapse:collapse;margin:.6em 0 1.2em;font-size:.85em}
th,td{border:1px solid #ccc;padding:.25em .5em;text-align:right;vertical-align:top}
th{background:#f2f2f2}td:first-child,th:first-child{text-align:left}
table.sortable th{cursor:pointer}table.sortable th:after{content:" \\2195";color:#999}
tr:nth-child(even) td{background:#fafafa}table.text td{text-align:left}
img{max-width:100%;height:auto;border:1px solid #eee}
nav{font-size:.9em;margin-bottom:1em;display:flex;flex-wrap:wrap;gap:.2em .8em}
code{background:#f4f4f4;padding:0 .2em}.note{color:#555;font-size:.9em}
"""

# Click a header to sort by that column (numbers numerically, "—" and blanks last); a second
# click reverses.  No other script on the pages.
_JS = """
document.querySelectorAll('table.sortable').forEach(function(t){
  var ths=t.tHead?t.tHead.rows[0].cells:[];
  Array.prototype.forEach.call(ths,function(th,i){
    th.addEventListener('click',function(){
      var b=t.tBodies[0],rows=Array.prototype.slice.call(b.rows),asc=th.dataset.dir!=='asc';
      Array.prototype.forEach.call(ths,function(h){delete h.dataset.dir;});
      th.dataset.dir=asc?'asc':'desc';
      function key(r){var s=r.cells[i]?r.cells[i].textContent.trim():'';
        var v=parseFloat(s);return isNaN(v)||!/^[-+]?[0-9.]/.test(s)?s:v;}
      rows.sort(function(x,y){var a=key(x),c=key(y);
        if(typeof a!==typeof c){return typeof a==='number'?-1:1;}
        return (a<c?-1:a>c?1:0)*(asc?1:-1);});
      rows.forEach(function(r){b.appendChild(r);});
    });
  });
});
window.addEventListener('load',function(){
  document.body.dataset.brokenImages=Array.prototype.filter.call(document.images,
    function(i){return !(i.complete&&i.naturalWidth>0);}).length;
});
"""


def page(title: str, body: str, *, nav: str = "") -> str:
    """A complete HTML page: inline style sheet and table-sorting script, no network."""
    return (
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
        "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">"
        f"<title>{html.escape(title)}</title><style>{_CSS}</style></head>\n<body>\n"
        f"{nav}<h1>{html.escape(title)}</h1>\n{body}\n<script>{_JS}</script>\n</body></html>\n"
    )


def _cell(v: Any, fmt: str | None = None) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "—"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return format(v, fmt) if fmt else f"{v:.4g}"
    return str(v)


def table_html(df: pd.DataFrame, formats: dict[str, str] | None = None, *,
               table_id: str | None = None, links: dict[str, dict[str, str]] | None = None,
               text: bool = False) -> str:
    """A sortable HTML table of ``df`` (pandas ``to_html``), numbers formatted per column.

    ``links`` maps a column to {cell text: href}: those cells become links; ``text=True``
    aligns every cell left (tables of sentences).  A column of
    :data:`morbench.core.floors.FLOORED_COLUMNS` prints its values at the rounding floor as
    ``"< 1e-10"``.
    """
    formats = formats or {}
    shown = pd.DataFrame({c: [floored_text(c, v) or _cell(v, formats.get(c)) for v in df[c]]
                          for c in df.columns},
                         columns=list(df.columns))
    escape = True
    if links:
        escape = False
        shown = shown.map(html.escape)
        for col, targets in links.items():
            if col in shown.columns:
                shown[col] = [f'<a href="{html.escape(targets[html.unescape(v)])}">{v}</a>'
                              if html.unescape(v) in targets else v for v in shown[col]]
    cls = "sortable text" if text else "sortable"
    out = shown.to_html(index=False, escape=escape, classes=cls, border=0, table_id=table_id)
    return out.replace(f' class="dataframe {cls}"', f' class="{cls}"')


def _markdown_html(text: str) -> str:
    return markdown.markdown(text, extensions=["tables"]).replace("<table>",
                                                                  '<table class="sortable">')


_HEAD_FMT = {"live SER_f": ".2f", "short of oracle": ".2f", "live SER_t": ".2f",
             "live hinf/sigma": ".3f", "published AWLS SER_f": ".2f",
             "published BR SER_f": ".2f", "oracle SER_f": ".2f"}
_CASE_COLS = ["kind", "model", "eq", "order", "ser_f_db", "oracle_gap_db", "ser_t_db",
              "hinf_error", "hinf_over_bound", "dc_gain_error", "stable", "note"]
_CASE_FMT = {"ser_f_db": ".2f", "oracle_gap_db": ".2f", "ser_t_db": ".2f",
             "hinf_over_bound": ".3f"}
#: Markdown files under results/ that are not notes of their own (written as pages elsewhere).
_NOT_NOTES = {"headline.md"}


def _nav(links: Sequence[tuple[str, str]]) -> str:
    return "<nav>" + "".join(f'<a href="{html.escape(h)}">{html.escape(t)}</a>'
                             for t, h in links) + "</nav>\n"


#: the navigation bar of every page: the three benches and the notes, as sections of the front
#: page (the cases and every note are listed there), so that it fits one line of any page
_SITE_NAV = [("morbench results", "index.html"), ("reduction", "index.html#reduction"),
             ("identification", "index.html#identification"),
             ("diagnosis", "index.html#diagnosis"), ("notes", "index.html#notes")]


def _case_page(case: Case, rows: pd.DataFrame, out: Path, nav: str) -> str:
    body = [
        f"<p>Source: {html.escape(case.source)}. Reduction order r = {case.order}; time score "
        f"on the {html.escape(case.response)} response over [0, {case.horizon:g}] s. SER in dB "
        "(eq. 3.1-3.2); <code>hinf_over_bound</code> is the H-inf error over the Hankel bound "
        "sigma_{r+1}. Click a column header to sort.</p>"
    ]
    for band_name, sub in rows.groupby("band_name", sort=False):
        w1, w2 = sub["w1"].iloc[0], sub["w2"].iloc[0]
        name = html.escape(str(band_name))
        body.append(f'<h2 id="band-{name}">band {name} = [{w1:.4g}, {w2:.4g}] rad/s</h2>')
        fig = Path("figures") / f"{case.name}-{band_name}.png"
        every = Path("figures") / f"{case.name}-{band_name}-all.png"
        if (out / fig).exists():
            body.append(f'<p><img src="{fig.as_posix()}" alt="{case.name} band {band_name}: '
                        'plant, oracle, best three live and the published models"></p>')
        if (out / every).exists():
            body.append(f'<p class="note">Every model, one panel each: <a href="'
                        f'{every.as_posix()}">{every.name}</a></p>')
        cols = [c for c in _CASE_COLS if c in sub.columns]
        body.append(table_html(sub[cols], _CASE_FMT))
    notes = [f"<li><b>{html.escape(k)}</b>: {html.escape(v)}</li>"
             for k, v in getattr(case, "plant_notes", {}).items() if v]
    notes += [f"<li><b>{html.escape(m.name)} ({html.escape(m.eq)})</b>: "
              f"{html.escape(m.note)}</li>" for m in case.published.values() if m.note]
    if notes:
        body.append("<h2>Evidence notes</h2><ul>" + "".join(notes) + "</ul>")
    return page(f"{case.name}: {case.title}", "\n".join(body), nav=nav)


def write_site(out: str | Path) -> list[Path]:
    """Write ``index.html``, ``CASE.html`` per case and ``NOTE.html`` per Markdown note in
    ``out``, the results folder, from what is there: ``all.csv`` (every row; the headline is
    recomputed from it as :mod:`morbench.report.results` does), the figures and every ``*.md`` note
    (whichever bench wrote it).  Run it after everything else (``morbench results`` does).
    """
    out = Path(out)
    if not (out / "all.csv").is_file():
        raise MorbenchError(f"{out} has no all.csv; run morbench results --out {out} first")
    rows = pd.read_csv(out / "all.csv")
    cases = [cases_mod.get(n) for n in dict.fromkeys(rows["case"])]
    headline = reduction_headline(rows, cases)
    notes = sorted(p for p in out.glob("*.md")
                   if p.name not in _NOT_NOTES and p.stem not in {c.name for c in cases})
    nav = _nav(_SITE_NAV)
    written = []
    for case in cases:
        p = out / f"{case.name}.html"
        atomic_write_text(p, _case_page(case, rows[rows["case"] == case.name], out, nav))
        written.append(p)
    for note in notes:
        p = out / f"{note.stem}.html"
        atomic_write_text(p, page(note.stem, _markdown_html(note.read_text(encoding="utf-8")),
                                  nav=nav))
        written.append(p)
    body = _reduction_section(headline, cases) + _identification_section(out)
    body += _diagnosis_section(out) + _notes_section(notes)
    p = out / "index.html"
    atomic_write_text(p, page("morbench results", "\n".join(body), nav=nav))
    written.append(p)
    return written


def _reduction_section(headline: pd.DataFrame, cases: Sequence[Case]) -> list[str]:
    links = {"case": {c.name: f"{c.name}.html" for c in cases}}
    return [
        '<h2 id="reduction">Reduction: the best reducer per case and band</h2>',
        "<p>Every case-band: the best live reducer by SER_f in dB (eq. 3.2), how far it is "
        "short of the <code>oracle</code> (the stable order-r band optimum, a reference), its "
        "SER_t and H-inf error over the Hankel bound, beside the published AWLS and B-R "
        "models. Click a case for its figures and every model; click a header to sort.</p>",
        table_html(headline, _HEAD_FMT, table_id="headline", links=links),
        "<p>Cases: " + ", ".join(
            f'<a href="{c.name}.html">{c.name}</a> ({html.escape(c.title)})'
            for c in cases) + "</p>",
    ]


def _identification_section(out: Path) -> list[str]:
    table = identification_headline(out)
    if table is None:
        return []
    links = {"case": {c: f"ident_{c}.html" for c in table["case"]
                      if (out / f"ident_{c}.md").is_file()}}
    return [
        '<h2 id="identification">Identification: MSE over the Cramér–Rao bound</h2>',
        "<p>Per identification case and identifier: the median over the parameters of the "
        "Monte Carlo MSE over the Cramér–Rao bound of the experiment, at the case's lowest "
        "noise level (1 is the best any unbiased identifier can do; failed fits are counted, "
        "never scored). Click a case for every level and parameter.</p>",
        table_html(table, table_id="identification", links=links),
    ]


def _diagnosis_section(out: Path) -> list[str]:
    table = diagnosis_headline(out)
    if table is None:
        return []
    return [
        '<h2 id="diagnosis">Diagnosis: the loop from the linear part</h2>',
        "<p>Each record: the effects the loop found by itself and kept, the SER before and "
        "after, and the reference: the true noise ceiling of a synthetic record (the SER of the "
        "true model on it), the best published model on a measured validation record. Details: "
        '<a href="diagnosis_iterate.html">diagnosis_iterate</a>, '
        '<a href="realdata.html">realdata</a>.</p>',
        table_html(table, table_id="diagnosis", text=True),
    ]


def _notes_section(notes: Sequence[Path]) -> list[str]:
    if not notes:
        return []
    return ['<h2 id="notes">Notes and other tables</h2><ul>' + "".join(
        f'<li><a href="{p.stem}.html">{html.escape(p.stem)}</a> (from {p.name})</li>'
        for p in notes) + "</ul>"]


def _num(v: Any, fmt: str = ".2f") -> str:
    return _cell(v, fmt) if isinstance(v, float | int) and not isinstance(v, bool) else _cell(v)


def _bands_table(bands: Sequence[dict[str, Any]]) -> pd.DataFrame:
    return pd.DataFrame([{
        "band [rad/s]": f"[{b['band'][0]:.4g}, {b['band'][1]:.4g}]",
        "SER [dB]": b.get("ser_db"),
        "noise ceiling [dB]": b.get("noise_ceiling_db"),
        "failing": b.get("failing"),
    } for b in bands])


def _figures_html(paths: Sequence[str], folder: Path) -> str:
    out = []
    for p in paths:
        rel = Path(os.path.relpath(Path(p).resolve(), folder.resolve())).as_posix()
        out.append(f'<p><img src="{html.escape(rel)}" alt="{html.escape(Path(p).stem)}"></p>')
    return "\n".join(out)


def report_folder(path: str | Path, option: str = "--report") -> Path:
    """Create (or reuse) the folder of a report; refuse a file or a missing parent folder."""
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise MorbenchError(f"{option} {p} is a file; give a folder for the report")
    if not p.exists() and not p.parent.exists():
        raise MorbenchError(f"{option} {p}: the folder {p.parent} does not exist; create it first")
    try:
        p.mkdir(exist_ok=True)
    except OSError as e:
        raise MorbenchError(f"{option} {p}: cannot create it ({e.strerror})") from None
    return p


def write_diagnosis_page(res: dict[str, Any], folder: str | Path) -> Path:
    """``folder/index.html`` for one diagnosis: the verdict, the overlay and the other compare
    figures, the per-band SER against the noise ceiling, each candidate's evidence, the
    before/after table of ``--add`` and the steps of an iteration when the result has them."""
    folder = Path(folder)
    base = res.get("baseline", {})
    body = [f"<p><b>Verdict.</b> {html.escape(str(res.get('verdict', '')))}</p>"]
    data = res.get("data", {})
    if data:
        body.append(f"<p class=\"note\">data: {html.escape(str(data.get('source', '')))}, "
                    f"{data.get('n_samples', '?')} samples, dt = {_num(data.get('dt'), '.4g')} "
                    "s</p>")
    if "long_record" in res:  # ranked on a window: the tables below are the window's
        body.append(f"<p class=\"note\"><b>Long record.</b> "
                    f"{html.escape(str(res['long_record']['rule']))}; the tables and figures "
                    "below are the ranking window's.</p>")
    body.append("<h2>The model as given</h2>")
    body.append(f"<p>SER {_num(base.get('ser_db'))} dB, fit {_num(base.get('fit_percent'))} %, "
                f"noise ceiling {_num(base.get('noise_ceiling_db'))} dB; x0 = "
                f"[{', '.join(f'{v:.4g}' for v in base.get('x0', []))}]</p>")
    body.append(_figures_html(base.get("figures", []), folder))
    if base.get("bands"):
        body.append("<h2>Per-band SER against the noise ceiling</h2>")
        body.append(table_html(_bands_table(base["bands"]),
                               {"SER [dB]": ".2f", "noise ceiling [dB]": ".2f"}))
    cands = res.get("candidates", [])
    if cands:
        body.append("<h2>Candidate effects (ranked by BIC)</h2>")
        body.append(table_html(pd.DataFrame([{
            "effect": c.get("kind"),
            "applicable": c.get("applicable"),
            "BIC": c.get("bic"),
            "SER [dB]": c.get("ser_db"),
            "gain [dB]": c.get("gain_db"),
            "significant": c.get("significant"),
            "evidence": c.get("evidence") or c.get("reason", ""),
        } for c in cands]), {"BIC": ".1f", "SER [dB]": ".2f", "gain [dB]": ".2f"}, text=True))
    steps = res.get("steps") or res.get("iterations")
    if isinstance(steps, list) and steps:
        body.append("<h2>Iteration steps</h2>")
        body.append(table_html(pd.DataFrame([
            {k: v for k, v in s.items() if isinstance(v, str | int | float | bool)}
            for s in steps if isinstance(s, dict)])))
    after = res.get("after")
    if isinstance(after, dict):
        body.append(f"<h2>After adding {html.escape(' + '.join(res.get('added', [])))}</h2>")
        body.append(f"<p>SER {_num(after.get('ser_db'))} dB"
                    + (f", significant: {_cell(after.get('significant'))}"
                       if "significant" in after else "") + "</p>")
        body.append(_figures_html(after.get("figures", []), folder))
        if after.get("bands"):
            body.append(table_html(_bands_table(after["bands"]),
                                   {"SER [dB]": ".2f", "noise ceiling [dB]": ".2f"}))
    p = report_folder(folder) / "index.html"
    atomic_write_text(p, page("morbench diagnosis", "\n".join(body)), option="--report")
    return p

