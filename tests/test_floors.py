"""The rounding floor (morbench/core/floors.py): values below it print as a bound, in Markdown and
HTML alike, and the floor lies above the noise it hides."""

import math

import control as ct
import numpy as np
import pandas as pd
from floor import ser_not_worse

import morbench
from morbench.core.floors import REL_ERROR_FLOOR, SER_FLOOR_DB, clamp_ser
from morbench.core.plugins import get_reducer
from morbench.core.score import dc_gain_error
from morbench.report.html import table_html
from morbench.report.markdown import markdown_table

VALUES = [4.104e-12, 0.0, 1.11e-16, 6.83e-7, math.nan, math.inf]


def test_markdown_prints_the_floor_not_the_noise():
    df = pd.DataFrame({"model": list("abcdef"), "dc_gain_error": VALUES})
    cells = [line.split(" | ")[1].rstrip(" |") for line in markdown_table(df).splitlines()[2:]]
    assert cells == ["< 1e-10", "< 1e-10", "< 1e-10", "6.83e-07", "—", "inf"]


def test_html_prints_the_same_cells():
    df = pd.DataFrame({"model": list("abcdef"), "dc_gain_error": VALUES})
    out = table_html(df)
    assert out.count("&lt; 1e-10") == 3 and "6.83e-07" in out and "4.104e-12" not in out


def test_other_columns_are_not_floored():
    df = pd.DataFrame({"hinf_error": [4.104e-12]})
    assert "4.104e-12" in markdown_table(df)


def test_the_floor_is_above_the_matched_dc_noise_of_h4():
    # H4 (the worst-conditioned plant) under random similarity transforms of its realization:
    # bt-matchdc's DC-gain error moves between 1.4e-12 and 6.1e-12 (measured), all under the
    # floor, so the printed cell is the same whatever the realization (or the BLAS)
    c = morbench.cases.get("H4")
    p = ct.ss(c.plant)
    rng = np.random.default_rng(0)
    errs = []
    for _ in range(3):
        t = np.linalg.qr(rng.standard_normal((p.nstates, p.nstates)))[0]
        ti = t.T
        m = get_reducer("bt-matchdc").reduce(ct.ss(ti @ p.A @ t, ti @ p.B, p.C @ t, p.D),
                                             c.order)
        errs.append(dc_gain_error(c.plant, m))
    assert max(errs) < REL_ERROR_FLOOR / 10, errs


def test_sers_above_the_floor_count_as_equal():
    assert clamp_ser(308.1) == clamp_ser(299.1) == SER_FLOOR_DB
    assert math.isnan(clamp_ser(math.nan))
    assert ser_not_worse(299.1, 308.1) and ser_not_worse(math.inf, 300.0)
    assert not ser_not_worse(240.0, 308.1)
