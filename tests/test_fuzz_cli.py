"""A bounded, seeded hypothesis fuzz of the CSV reader and the CLI: no traceback ever escapes.

Random CSV files (headers right and wrong, 0 to 300 rows, time steps from 1e-9 s to 1e9 s and
non-uniform or decreasing, amplitudes from 1e-301 to 1e299, NaN, inf and garbage cells) go to
:func:`morbench.load_csv`, which must return data or raise :class:`MorbenchError`, and to
``morbench fit`` and ``morbench compare``, which must exit 0 with output or exit 2 with one
line on stderr and nothing on stdout.  ``derandomize=True``: the same examples every run.
"""

from __future__ import annotations

import numpy as np
import pytest
from clirun import run
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from morbench.core.errors import MorbenchError
from morbench.diagnosis.data import load_csv

HEADERS = ["t,u,y", "u,y", "t,u,y", "t,u1,u2,y", "t,u,y1,y2", "a,b,c", "", "t;u;y", "t,u,y,y"]
STEPS = [1e-9, 1e-3, 0.05, 1.0, 1e6, 1e9, 0.0, -0.1, 1e-300]
SCALES = [0.0, 1e-301, 1e-3, 1.0, 1e6, 1e299]
ROWS = [0, 1, 5, 63, 64, 80, 300]
BAD_CELLS = ["nan", "inf", "-inf", "x", "", "1e400", "0x10", "1,5"]


@st.composite
def csv_texts(draw) -> str:
    seed = draw(st.integers(0, 2**31 - 1))
    rng = np.random.default_rng(seed)
    # half the files are well formed (t,u,y, enough rows, one good step): the numerics are
    # fuzzed too, not only the parser
    plain = draw(st.booleans())
    header = "t,u,y" if plain else draw(st.sampled_from(HEADERS))
    n = draw(st.sampled_from(ROWS[4:] if plain else ROWS))
    dt = draw(st.sampled_from(STEPS[:6] if plain else STEPS))
    su, sy = draw(st.sampled_from(SCALES)), draw(st.sampled_from(SCALES))
    ncols = max(len(header.replace(";", ",").split(",")), 1) if header else 3
    t = np.arange(n) * dt
    if not plain and draw(st.booleans()):
        t = t + rng.normal(0, abs(dt) * 0.3 + 1e-300, n)  # jittered
    u = rng.standard_normal(n) * su
    with np.errstate(all="ignore"):  # huge scales overflow to inf: a case the reader must refuse
        lag = np.convolve(np.r_[u, 0.0], np.exp(-np.arange(20) / 5.0))[:n]
        y = (lag + 0.01 * rng.standard_normal(n)) * sy
    cols = [t, u, y] + [rng.standard_normal(n)] * (ncols - 3)
    if not header.startswith("t") and ncols == 2:
        cols = [u, y]
    table = [[repr(float(c[i])) for c in cols[:ncols]] for i in range(n)]
    for _ in range(0 if plain else draw(st.sampled_from([0, 1, 3]))):
        if n:
            table[rng.integers(n)][rng.integers(len(table[0]))] = draw(st.sampled_from(BAD_CELLS))
    lines = ([header] if header else []) + [",".join(r) for r in table]
    return "\n".join(lines) + ("\n" if draw(st.booleans()) else "")


FUZZ = settings(max_examples=100, deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                       HealthCheck.function_scoped_fixture])


@FUZZ
@given(text=csv_texts())
def test_csv_reader_returns_data_or_refuses(tmp_path_factory, text):
    path = tmp_path_factory.mktemp("fuzz") / "data.csv"
    path.write_text(text)
    try:
        data = load_csv(path)
    except MorbenchError as e:
        assert str(e) and "\n" not in str(e)
        return
    assert np.all(np.isfinite(data.t)) and np.all(np.diff(data.t) > 0)
    assert np.all(np.isfinite(data.u)) and np.all(np.isfinite(data.y))


def _contract(code: int, out: str, err: str) -> None:
    assert "Traceback" not in err and "Traceback" not in out, err
    assert code in (0, 2), (code, err)
    if code == 2:
        assert out == "", out
        assert len(err.strip().splitlines()) == 1, err
    else:
        assert out.strip(), "exit 0 with nothing printed"


@pytest.mark.parametrize("command", [
    ["fit", "{path}", "--order", "1"],
    ["compare", "{path}", "--model", '{"num": [1], "den": [1, 1]}', "--windows", "2"],
])
@settings(FUZZ, max_examples=40)
@given(text=csv_texts())
def test_cli_never_shows_a_traceback(tmp_path_factory, capfd, command, text):
    # capfd, not capsys: LAPACK writes its "illegal value" lines to file descriptor 1
    path = tmp_path_factory.mktemp("fuzz") / "data.csv"
    path.write_text(text)
    capfd.readouterr()
    _contract(*run(capfd, *[str(path) if a == "{path}" else a for a in command]))


_MODELS = ['{"num": [1], "den": [1, 1]}', '{"num": [1, 2, 3], "den": [1, 1]}',
           '{"num": [1], "den": [1, -1]}', '{"num": [], "den": [1]}', '{"num": [1]}',
           '{"num": [1], "den": [0]}', "published:BR", "published:nope", "H2:published:BR",
           "not json", "{", '{"num": ["a"], "den": [1, 1]}', '{"num": [1], "den": [1, 1e-9]}']
_BANDS = ["default", "full", "nope", "0.1:10", "10:0.1", "-1:10", "0:0", "1e-3:1e3", "a:b", "1"]
_SEEDS = ["1", "2", "0", "-1", "1:0", "0:2", "a", "1,1", "1,2", "1000000000", ""]
_NSR = ["0", "5", "0,5", "-1", "nan", "inf", "a", "5,5", ""]
_REDUCERS = ["bt", "bt-matchdc", "hankel", "nope", "bt,bt", "", "bt,hankel"]


@st.composite
def argvs(draw, tmp: str) -> list[str]:
    kind = draw(st.sampled_from(["score", "sweep", "plot", "run"]))
    case = draw(st.sampled_from(["H3", "H3", "H1", "nope", ""]))
    band = ["--band", draw(st.sampled_from(_BANDS))] if draw(st.booleans()) else []
    if kind == "score":
        return ["score", "--case", case, "--model", draw(st.sampled_from(_MODELS)), *band]
    if kind == "sweep":
        return ["sweep", "--case", case, "--reducer", draw(st.sampled_from(_REDUCERS)),
                "--seeds", draw(st.sampled_from(_SEEDS)), "--nsr", draw(st.sampled_from(_NSR)),
                "--max-runs", "4", "--workers", "1", "--quiet", *band]
    if kind == "plot":
        models = draw(st.sampled_from(["bt,BR", "nope", "", "bt,bt", "BR", "published:AWLS"]))
        return ["plot", "--case", case, "--models", models, "--out", f"{tmp}/fig.png",
                "--force", *band]
    order = draw(st.sampled_from(["3", "0", "-1", "6", "x", "2"]))
    return ["run", "--case", case, "--reducer", draw(st.sampled_from(_REDUCERS[:4])),
            "--order", order, "--quiet", *band]


@settings(FUZZ, max_examples=40)
@given(data=st.data())
def test_cli_options_never_show_a_traceback(tmp_path_factory, capfd, data):
    tmp = str(tmp_path_factory.mktemp("argv"))
    argv = data.draw(argvs(tmp))
    capfd.readouterr()
    _contract(*run(capfd, *argv))


_CELL = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.sampled_from(["nan", "-inf", "Infinity", "1e400", "1e-400", " 1.5 ", "1.", ".5", "+1",
                     "1e", "-", "1-2", "1.2.3", "", " ", "--1", "infinit", "naN", "1_0"]),
    st.text(alphabet="0123456789eE+-.nafity ", max_size=8),
)


@settings(FUZZ, max_examples=300)
@given(rows=st.lists(st.lists(_CELL, min_size=1, max_size=4), min_size=1, max_size=6),
       ncols=st.integers(1, 4))
def test_fast_csv_rows_are_the_line_readers_or_none(rows, ncols):
    """morbench.core.csvfast (numpy's C reader) gives exactly Python's float of every field, or
    None so that the line-by-line reader runs; never a different number, never an exception."""
    from morbench.core.csvfast import numeric_rows

    body = [",".join(r) for r in rows]
    arr = numeric_rows(body, ncols)
    if arr is None:
        return
    ref = np.array([[float(x) for x in ln.split(",")] for ln in body])  # must not raise
    assert ref.shape == arr.shape == (len(body), ncols)
    assert np.array_equal(arr, ref, equal_nan=True)
