"""The HTML report: self-contained pages, links and images that resolve, the headline rows;
and the same pages opened in headless Chromium (screenshot, console errors, images loaded)."""

from __future__ import annotations

import re
import struct
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import urlparse

import pandas as pd
import pytest
from headless import (
    SKIP_REASON,
    broken_images,
    chromium,
    column_after_clicks,
    dom,
    evaluate,
    screenshot,
)

from morbench.report.html import write_site
from morbench.report.results import write_results

REDUCERS = ["bt", "bt-matchdc", "hankel"]


class _Refs(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.refs: list[tuple[str, str]] = []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        for key in ("href", "src"):
            if a.get(key):
                self.refs.append((tag, a[key]))


def refs(page: Path) -> list[tuple[str, str]]:
    p = _Refs()
    p.feed(page.read_text(encoding="utf-8"))
    return p.refs


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    out = tmp_path_factory.mktemp("results")
    write_results(out, case_names=["H3"], reducers=REDUCERS, readme=None)
    write_site(out)
    return out


def _headline_rows(html_text: str) -> int:
    table = re.search(r'<table[^>]*id="headline".*?</table>', html_text, re.S)
    assert table is not None, "no headline table"
    body = re.search(r"<tbody>(.*?)</tbody>", table.group(0), re.S)
    return len(re.findall(r"<tr", body.group(1)))


def test_pages_are_self_contained_and_their_links_resolve(site):
    pages = sorted(site.glob("*.html"))
    assert {"index.html", "H3.html", "evidence.html"} <= {p.name for p in pages}
    for page in pages:
        for tag, ref in refs(page):
            u = urlparse(ref)
            assert u.scheme == "" and u.netloc == "", f"{page.name}: {tag} -> {ref} (network)"
            if ref.startswith("#"):
                continue
            assert (site / u.path).is_file(), f"{page.name}: broken {tag} -> {ref}"
    case_imgs = [r for t, r in refs(site / "H3.html") if t == "img"]
    assert case_imgs == ["figures/H3-default.png", "figures/H3-full.png"]


def test_headline_table_has_one_row_per_case_band(site):
    head = pd.read_csv(site / "H3.csv")
    n_bands = head["band_name"].nunique()
    assert n_bands == 2
    assert _headline_rows((site / "index.html").read_text(encoding="utf-8")) == n_bands


def test_case_page_lists_every_row_of_the_case_table(site):
    df = pd.read_csv(site / "H3.csv")
    text = (site / "H3.html").read_text(encoding="utf-8")
    tables = re.findall(r"<tbody>(.*?)</tbody>", text, re.S)
    assert [len(re.findall(r"<tr", t)) for t in tables] == list(
        df.groupby("band_name", sort=False).size())


needs_chromium = pytest.mark.skipif(chromium() is None, reason=SKIP_REASON)


def _png_size(path: Path) -> tuple[int, int]:
    head = path.read_bytes()[:24]
    assert head[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
    return struct.unpack(">II", head[16:24])


@needs_chromium
def test_report_in_headless_chromium(site, tmp_path):
    png = tmp_path / "index.png"
    console = screenshot(site / "index.html", png)
    assert console == [], console
    assert _png_size(png) == (1280, 1000)
    assert png.stat().st_size > 20_000  # a rendered table, not a blank page
    for page in sorted(site.glob("*.html")):
        text, console = dom(page)
        assert console == [], f"{page.name}: {console}"
        assert broken_images(text) == 0, f"{page.name}: images that did not load"
    text, _ = dom(site / "index.html")
    assert _headline_rows(text) == 2


@needs_chromium
def test_the_browser_check_catches_broken_images_and_script_errors(site, tmp_path):
    # the checks above can fail: a page with a missing image and a failing script
    bad = tmp_path / "bad.html"
    good = (site / "H3.html").read_text(encoding="utf-8")
    bad.write_text(good.replace("figures/H3-full.png", "figures/none.png")
                   .replace("<script>", "<script>undefinedFunction();</script><script>"),
                   encoding="utf-8")
    (tmp_path / "figures").symlink_to(site / "figures")
    text, console = dom(bad)
    assert broken_images(text) == 1
    assert any("undefinedFunction" in line for line in console), console


RESULTS = Path(__file__).resolve().parents[1] / "results"


@pytest.mark.skipif(not (RESULTS / "index.html").exists(), reason="results/ not generated yet")
def test_committed_report_matches_the_headline():
    md_rows = [line for line in (RESULTS / "headline.md").read_text().splitlines()
               if line.startswith("| H")]
    assert _headline_rows((RESULTS / "index.html").read_text(encoding="utf-8")) == len(md_rows)
    for page in sorted(RESULTS.glob("*.html")):
        for tag, ref in refs(page):
            if not ref.startswith("#"):
                path = urlparse(ref).path  # a link to a section of a page: the page
                assert (RESULTS / path).is_file(), f"{page.name}: broken {tag} -> {ref}"


@needs_chromium
def test_headline_sorts_when_a_header_is_clicked(tmp_path):
    page = RESULTS / "index.html"
    if not page.exists():
        pytest.skip("results/ not generated yet")
    column = 4  # live SER_f
    up = [float(v) for v in column_after_clicks(page, "headline", column, 1, tmp_path)]
    down = [float(v) for v in column_after_clicks(page, "headline", column, 2, tmp_path)]
    n_rows = sum(line.startswith("| H") for line in (RESULTS / "headline.md").read_text()
                 .splitlines())
    assert up == sorted(up) and len(up) == n_rows
    assert up != [float(v) for v in pd.read_csv(RESULTS / "headline.md", sep="|",
                                                skiprows=[1]).iloc[:, 5]]  # order changed
    assert down == sorted(up, reverse=True)


@pytest.mark.skipif(not (RESULTS / "all.csv").exists(), reason="results/ not generated yet")
def test_morbench_results_writes_the_report_last(tmp_path, capsys, monkeypatch):
    import shutil

    from clirun import run

    import morbench.report.results as report

    def fake_write_results(out, **kw):  # the grid itself is tested in test_results.py
        shutil.copy(RESULTS / "all.csv", out / "all.csv")
        (out / "ident_table.md").write_text("# another bench\n\n| a | b |\n|---|---|\n| 1 | 2 |\n")
        return [out / "all.csv", out / "ident_table.md"]

    monkeypatch.setattr(report, "write_results", fake_write_results)
    code, out, err = run(capsys, "results", "--out", tmp_path, "--no-readme", "--quiet")
    assert code == 0, err
    assert (tmp_path / "index.html").is_file()
    note = (tmp_path / "ident_table.html").read_text(encoding="utf-8")
    assert '<table class="sortable">' in note and "<td>2</td>" in note
    assert 'href="ident_table.html"' in (tmp_path / "index.html").read_text(encoding="utf-8")


@pytest.fixture(scope="module")
def committed_site(tmp_path_factory):
    """The site rebuilt from a copy of the committed results/ (every bench's files)."""
    import shutil

    if not (RESULTS / "all.csv").exists():
        pytest.skip("results/ not generated yet")
    out = tmp_path_factory.mktemp("committed") / "results"
    shutil.copytree(RESULTS, out)
    write_site(out)
    return out


def _table_rows(html_text: str, table_id: str) -> list[list[str]]:
    table = re.search(rf'<table[^>]*id="{table_id}".*?</table>', html_text, re.S)
    assert table is not None, f"no {table_id} table"
    body = re.search(r"<tbody>(.*?)</tbody>", table.group(0), re.S).group(1)
    return [[re.sub(r"<[^>]+>", "", c).strip() for c in re.findall(r"<td[^>]*>(.*?)</td>", r, re.S)]
            for r in re.findall(r"<tr>(.*?)</tr>", body, re.S)]


def test_the_front_page_shows_the_three_benches(committed_site):
    text = (committed_site / "index.html").read_text(encoding="utf-8")
    for section in ("reduction", "identification", "diagnosis", "notes"):
        assert f'id="{section}"' in text, section
    ident_cases = {pd.read_csv(p)["case"].iloc[0] for p in RESULTS.glob("ident_*.csv")
                   if "mse_over_crlb" in pd.read_csv(p, nrows=1).columns}
    ident = _table_rows(text, "identification")
    assert {r[0] for r in ident} == ident_cases and len(ident) == len(ident_cases)
    shen = next(r for r in ident if r[0] == "shen24-x0zero")
    assert shen[1] == "12.7"  # the lowest noise level of the case
    records = (RESULTS / "diagnosis_iterate.md").read_text(encoding="utf-8").count("Ends at SER")
    real = (RESULTS / "realdata.md").read_text(encoding="utf-8").count("\n## ")
    diag = _table_rows(text, "diagnosis")
    assert len(diag) == records + real
    tanks = next(r for r in diag if r[0] == "cascaded-tanks")
    assert "NLSS2" in tanks[-1]  # the published anchor beside the loop's validation SER
    delay = next(r for r in diag if r[0] == "delay + offset")
    assert set(delay[3].split(", ")) == {"delay", "offset"}


@needs_chromium
def test_the_navigation_fits_one_line_of_a_narrow_page(committed_site, tmp_path):
    for name in ("index.html", "H3.html", "evidence.html"):
        got = evaluate(committed_site / name,
                       "(function(){var n=d.querySelector('nav');return [n.scrollWidth,"
                       "n.clientWidth,n.getBoundingClientRect().height,"
                       "parseFloat(getComputedStyle(n).lineHeight)||20];})()",
                       tmp_path, width=800)
        scroll, client, height, line = got
        assert scroll <= client, f"{name}: the navigation runs off the page ({got})"
        assert height < 2 * line, f"{name}: the navigation takes more than one line ({got})"
