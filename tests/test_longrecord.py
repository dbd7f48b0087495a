"""Long records: the modulation matrix is never dense, and the CSV reader's fast
path gives Python's ``float`` of every field, bit for bit, or hands over to the line-by-line
reader (whose refusals name the line)."""

from __future__ import annotations

import tracemalloc

import numpy as np
import pytest
from scipy import signal

from morbench.core.csvfast import numeric_rows
from morbench.core.errors import MorbenchError
from morbench.core.mft.banded import modulation_matrix
from morbench.core.mft.modulation import binomial_coefficients
from morbench.diagnosis.data import load_csv
from morbench.identification.fit import fit


def test_modulation_matrix_is_the_dense_band_of_eq_2_7():
    c = binomial_coefficients(3)
    C = modulation_matrix(c, 6).toarray()
    dense = np.zeros((6, 9))
    for m in range(6):
        dense[m, m:m + 4] = c
    np.testing.assert_array_equal(C, dense)
    X = np.random.default_rng(0).standard_normal((9, 2)) * (1 + 2j)
    np.testing.assert_allclose(modulation_matrix(c, 6) @ X, dense @ X, rtol=1e-15)


def _record(n: int, dt: float = 0.02):
    rng = np.random.default_rng(16)
    b, a = signal.butter(4, 12.0 * dt / np.pi)
    u = signal.lfilter(b, a, rng.standard_normal(n + 200))[200:]
    t = np.arange(n) * dt
    y = signal.lsim(([-1.5358, -0.2435], [1, 0.5095, 0.3579]), u, t)[1]  # lsim: not our sim
    return t, u, y + 0.01 * np.std(y) * rng.standard_normal(n)


def test_fit_on_2e5_samples_stays_small_in_memory():
    # before: the dense (M + 1) x (M + p + 1) matrix, M = 6,470 here: 335 MB, 2.3 GB at 3e5
    t, u, y = _record(200_000)
    tracemalloc.start()
    try:
        model = fit(t, u, y, 2)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert model.info.info["M"] > 5_000  # the energy band is wide: the dense case
    assert peak < 150e6, f"peak {peak / 1e6:.0f} MB"
    np.testing.assert_allclose(model.info.info["den"], [1, 0.5095, 0.3579], rtol=0.02)


def test_fast_rows_are_pythons_float_bit_for_bit():
    rng = np.random.default_rng(7)
    x = (rng.standard_normal(20_000) * 10.0 ** rng.integers(-300, 300, 20_000)).tolist()
    fields = ([repr(v) for v in x] + [f"{v:.25e}" for v in x[:5000]]
              + [f"{v:.3g}" for v in x[:5000]] + ["inf", "-Infinity", "1e400", "1e-400", " 2 "])
    arr = numeric_rows([f"{s},1" for s in fields], 2)
    assert arr is not None and arr.shape == (len(fields), 2)
    ref = np.array([float(s) for s in fields])
    assert np.array_equal(arr[:, 0], ref)


@pytest.mark.parametrize("line", ["1,2", "1,2,3,4", "1,NA,3", "1,,3", "1,1_0,3", '1,"2",3',
                                  "1,0x10,3", "1,\u0661,3", "1,nan nan,3"])
def test_fast_rows_hand_anything_else_to_the_line_reader(line):
    assert numeric_rows(["0,1,2", line, "3,4,5"], 3) is None


def test_load_csv_refusals_still_name_the_line(tmp_path):
    p = tmp_path / "d.csv"
    p.write_text("t,u,y\n0,1,2\n1,x,3\n2,1,1\n")
    with pytest.raises(MorbenchError, match="line 3 has a non-numeric field"):
        load_csv(p)
    p.write_text("t,u,y\n0,1,2\n1,3\n2,1,1\n")
    with pytest.raises(MorbenchError, match="line 3 has 2 fields, the header 3"):
        load_csv(p)


def test_load_csv_fast_and_slow_paths_agree(tmp_path):
    t, u, y = _record(3_000)
    rows = zip(t.tolist(), u.tolist(), y.tolist(), strict=True)
    body = "\n".join(f"{a!r},{b!r},{c!r}" for a, b, c in rows)
    fast, slow = tmp_path / "fast.csv", tmp_path / "slow.csv"
    fast.write_text("t,u,y\n" + body + "\n")
    slow.write_text("t,u,y\n# a comment\n\n" + body.replace("\n", "\n\n", 3) + "\n")
    a, b = load_csv(fast), load_csv(slow)
    assert np.array_equal(a.t, b.t) and np.array_equal(a.u, b.u) and np.array_equal(a.y, b.y)
    assert np.array_equal(a.y[:, 0], y)
