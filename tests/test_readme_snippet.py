"""The README's Python snippet runs as written (from the repository root, where its data
paths point) and gives what its comments say."""

from __future__ import annotations

import math
import re
from pathlib import Path

import control as ct

ROOT = Path(__file__).resolve().parents[1]


def _snippet() -> str:
    blocks = re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), re.S)
    assert blocks, "the README has no Python snippet"
    return blocks[0]


def test_readme_snippet_runs_as_written(monkeypatch):
    monkeypatch.chdir(ROOT)
    ns: dict = {}
    exec(compile(_snippet(), "README.md", "exec"), ns)  # noqa: S102 - the README's own code
    assert isinstance(ns["red"], ct.StateSpace) and ns["red"].nstates == 3
    assert len(ns["m"].den[0][0]) == 3  # order 2
    assert ns["m"].info.iterations >= 1
    assert isinstance(ns["d"]["verdict"], str) and ns["d"]["verdict"]
    scores = ns["morbench"].score_model(ns["h2"].plant, ns["red"], band="0.01:1000", order=3)
    assert all(math.isfinite(v) for k, v in scores.items() if isinstance(v, float)), scores
