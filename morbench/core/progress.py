"""Progress for long single computations: an elapsed-time line on stderr past a second.

The grid and the sweeps have a tqdm bar over their tasks (:mod:`morbench.core.executors`); a
``compare`` or ``diagnose`` is one computation without a count, so :func:`elapsed_progress`
shows how long it has been running once it passes ``delay`` seconds, and clears the line when
it ends.  Only on a terminal: when stderr is a file or a pipe (tests, scripts) nothing is
written, so a refusal stays one line.
"""

from __future__ import annotations

import sys
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager

__all__ = ["elapsed_progress"]


@contextmanager
def elapsed_progress(desc: str, *, delay: float = 1.0, enabled: bool | None = None,
                     stream=None) -> Iterator[None]:
    """Show ``desc: 3 s elapsed`` on ``stream`` (stderr) while the block runs past ``delay``.

    ``enabled`` None means: only when ``stream`` is a terminal.
    """
    stream = sys.stderr if stream is None else stream
    if enabled is None:
        enabled = bool(getattr(stream, "isatty", lambda: False)())
    if not enabled:
        yield
        return
    stop = threading.Event()

    def show() -> None:
        # one line rewritten in place; tqdm is for counted tasks (the grids), and on some
        # terminals (a pty without a size) its bar for an uncounted one comes out empty
        if stop.wait(delay):
            return
        t0, line = time.monotonic() - delay, ""
        while True:
            line = f"{desc}: {time.monotonic() - t0:.0f} s elapsed"
            stream.write("\r" + line)
            stream.flush()
            if stop.wait(0.5):
                break
        stream.write("\r" + " " * len(line) + "\r")
        stream.flush()

    thread = threading.Thread(target=show, name="morbench-progress", daemon=True)
    thread.start()
    try:
        yield
    finally:
        stop.set()
        thread.join()
