"""Elapsed-time progress: shown past the delay, never before, never when not asked."""

import io
import time

from morbench.core.progress import elapsed_progress


def test_progress_appears_only_past_the_delay():
    quick, slow = io.StringIO(), io.StringIO()
    with elapsed_progress("compare", delay=0.5, enabled=True, stream=quick):
        pass
    assert quick.getvalue() == ""
    with elapsed_progress("diagnose", delay=0.05, enabled=True, stream=slow):
        time.sleep(0.8)
    text = slow.getvalue()
    assert "\rdiagnose: 0 s elapsed" in text or "\rdiagnose: 1 s elapsed" in text, text
    assert text.endswith("\r")  # the line is cleared at the end


def test_no_progress_on_a_file_by_default():
    out = io.StringIO()  # not a terminal
    with elapsed_progress("diagnose", delay=0.0, stream=out):
        time.sleep(0.3)
    assert out.getvalue() == ""
