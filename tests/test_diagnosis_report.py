"""``morbench diagnose ... --report DIR``: one self-contained page of a diagnosis, its figures
beside it, checked in headless Chromium when it is installed."""

from __future__ import annotations

import re
from html.parser import HTMLParser
from pathlib import Path

import pytest
from clirun import refused, run
from headless import SKIP_REASON, broken_images, chromium, dom

DEMOS = Path(__file__).resolve().parents[1] / "cases" / "demos"


class _Imgs(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.src: list[str] = []

    def handle_starttag(self, tag, attrs):
        if tag == "img":
            self.src.append(dict(attrs)["src"])


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    import json

    from clirun import morbench_subprocess

    folder = tmp_path_factory.mktemp("diag") / "report"
    proc = morbench_subprocess(
        None, "diagnose", DEMOS / "f18_actuator.csv", "--model",
        DEMOS / "f18_actuator.model.json", "--add", "lag", "--report", folder, "--json",
        timeout=600)
    assert proc.returncode == 0, proc.stderr
    return folder, json.loads(proc.stdout)


def test_report_page_has_the_diagnosis(report):
    folder, res = report
    text = (folder / "index.html").read_text(encoding="utf-8")
    assert "http://" not in text and "https://" not in text  # nothing from the network
    imgs = _Imgs()
    imgs.feed(text)
    assert len(imgs.src) == 10  # five compare figures before, five after --add
    for src in imgs.src:
        assert (folder / src).is_file(), src
    assert res["verdict"].split(".")[0] in text.replace("&#x27;", "'")
    tables = re.findall(r"<tbody>(.*?)</tbody>", text, re.S)
    rows = [len(re.findall(r"<tr", t)) for t in tables]
    n_bands = len(res["baseline"]["bands"])
    assert rows[0] == n_bands  # per-band SER against the noise ceiling
    assert rows[1] == len(res["candidates"])  # every candidate with its evidence
    assert "x0 = [" in text and "'" not in text.split("x0 = [")[1].split("]")[0]


def test_report_into_a_file_is_refused(tmp_path, capsys):
    f = tmp_path / "file.txt"
    f.write_text("x")
    refused(capsys, "diagnose", DEMOS / "f18_actuator.csv", "--model",
            DEMOS / "f18_actuator.model.json", "--report", f, fragment="is a file")
    refused(capsys, "diagnose", DEMOS / "f18_actuator.csv", "--model",
            DEMOS / "f18_actuator.model.json", "--report", tmp_path / "no" / "dir",
            fragment="does not exist")
    assert f.read_text() == "x"


def test_compare_prints_x0_as_numbers(capsys):
    code, out, err = run(capsys, "compare", DEMOS / "clean.csv", "--model",
                         DEMOS / "clean.model.json")
    assert code == 0, err
    x0 = re.search(r"x0 \[([^\]]*)\]", out).group(1)
    assert "'" not in x0 and all(float(v) == float(v) for v in x0.split(","))


@pytest.mark.skipif(chromium() is None, reason=SKIP_REASON)
def test_report_in_headless_chromium(report):
    folder, _ = report
    text, console = dom(folder / "index.html")
    assert console == [], console
    assert broken_images(text) == 0
