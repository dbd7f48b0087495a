"""Headless Chromium for tests: load a local page, take a screenshot, read the DOM after load.

Chromium (the Debian package ``chromium``) is driven by its command line only: ``--screenshot``
writes a PNG, ``--dump-dom`` prints the DOM once the page has loaded (its scripts have run),
and ``--enable-logging=stderr`` prints every console message and uncaught exception as a
``CONSOLE`` line (the level is not printed, so any console line counts as an error: the report's
pages log nothing).  Each run gets a fresh profile folder.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import tempfile
from pathlib import Path

FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--enable-logging=stderr", "--v=0", "--window-size=1280,1000"]


def chromium() -> str | None:
    """The Chromium executable on PATH, or None."""
    for name in ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable"):
        found = shutil.which(name)
        if found:
            return found
    return None


SKIP_REASON = ("headless Chromium is not installed (apt-get install chromium; .ci/run installs "
               "it): the report's browser check did not run")


def _run(page: Path, *extra: str, timeout: float = 120) -> subprocess.CompletedProcess:
    exe = chromium()
    assert exe is not None, SKIP_REASON
    with tempfile.TemporaryDirectory(prefix="morbench-chromium-") as profile:
        return subprocess.run(
            [exe, *FLAGS, f"--user-data-dir={profile}", *extra, page.resolve().as_uri()],
            capture_output=True, text=True, timeout=timeout, check=False)


def console_lines(stderr: str) -> list[str]:
    """Console messages and uncaught exceptions of the page, from Chromium's log."""
    return [line for line in stderr.splitlines() if ":CONSOLE" in line]


def screenshot(page: Path, png: Path) -> list[str]:
    """Write a screenshot of ``page`` to ``png``; return the page's console lines."""
    proc = _run(page, f"--screenshot={png}")
    assert png.exists(), f"no screenshot of {page}: {proc.stderr[-2000:]}"
    return console_lines(proc.stderr)


def dom(page: Path) -> tuple[str, list[str]]:
    """The page's DOM after load, and its console lines."""
    proc = _run(page, "--dump-dom")
    assert proc.returncode == 0, proc.stderr[-2000:]
    return proc.stdout, console_lines(proc.stderr)


def broken_images(dom_text: str) -> int | None:
    """The count the page's load handler wrote (``data-broken-images`` on ``<body>``), None when
    the script did not run."""
    m = re.search(r'<body[^>]*data-broken-images="(\d+)"', dom_text)
    return None if m is None else int(m.group(1))


def column_after_clicks(page: Path, table_id: str, column: int, clicks: int,
                        workdir: Path) -> list[str]:
    """The cells of ``column`` of table ``table_id`` after clicking its header ``clicks`` times
    in the browser (the page is loaded in an iframe of a harness page in ``workdir``;
    ``--allow-file-access-from-files`` lets the harness read it)."""
    import json

    harness = workdir / "sort-harness.html"
    harness.write_text(
        '<!DOCTYPE html><html><body><pre id="out">pending</pre>'
        f'<iframe id="f" src="{page.resolve().as_uri()}"></iframe><script>'
        "document.getElementById('f').addEventListener('load',function(){"
        "var d=this.contentDocument,t=d.getElementById(" + json.dumps(table_id) + "),"
        f"th=t.tHead.rows[0].cells[{column}];for(var k=0;k<{clicks};k++){{th.click();}}"
        "document.getElementById('out').textContent=JSON.stringify(Array.prototype.map.call("
        f"t.tBodies[0].rows,function(r){{return r.cells[{column}].textContent;}}));}});"
        "</script></body></html>", encoding="utf-8")
    proc = _run(harness, "--allow-file-access-from-files", "--dump-dom")
    m = re.search(r'<pre id="out">([^<]*)</pre>', proc.stdout)
    assert m is not None and m.group(1) != "pending", proc.stderr[-2000:]
    return json.loads(m.group(1).replace("&quot;", '"'))


def evaluate(page: Path, expression: str, workdir: Path, width: int = 800) -> object:
    """The JSON value of a JavaScript ``expression`` evaluated on ``page`` once it has loaded,
    with ``d`` its document, the page shown in an iframe ``width`` pixels wide (in a harness
    page in ``workdir``, as :func:`column_after_clicks` does)."""
    import json

    harness = workdir / "eval-harness.html"
    harness.write_text(
        '<!DOCTYPE html><html><body style="margin:0"><pre id="out">pending</pre>'
        f'<iframe id="f" style="width:{width}px;height:900px;border:0" '
        f'src="{page.resolve().as_uri()}"></iframe><script>'
        "document.getElementById('f').addEventListener('load',function(){"
        "var d=this.contentDocument;document.getElementById('out').textContent="
        f"JSON.stringify({expression});}});</script></body></html>", encoding="utf-8")
    proc = _run(harness, "--allow-file-access-from-files", "--dump-dom")
    m = re.search(r'<pre id="out">([^<]*)</pre>', proc.stdout)
    assert m is not None and m.group(1) != "pending", proc.stderr[-2000:]
    return json.loads(m.group(1).replace("&quot;", '"'))
