"""The SLICOT model-reduction collection as matrix cases, checked against the files' own data.

The reference numbers (``hsv``, ``w``, ``mag``) were computed by the collection's authors, not
by morbench; the tolerances and the reasons for them are in docs/slicot.md.  Tests that read
the files skip when ``../shared/data/mor`` (or ``$MORBENCH_SHARED_DATA/mor``) is absent.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
import scipy.io as sio
import scipy.sparse as sp
from clirun import refused, run

from morbench.errors import MorbenchError
from morbench.matrixcase import (
    all_matrix_cases,
    data_folder,
    get_matrix_case,
    load_matrix_case,
)

NAMES = ["building", "pde", "cdplayer", "heat", "iss", "beam", "mna1", "mna5"]
#: the cases with A, B, C and the collection's references (the MNA circuits have neither C nor hsv)
STANDARD = ["building", "pde", "cdplayer", "heat", "iss", "beam"]


def _case(name: str):
    c = get_matrix_case(name)
    if not c.available:
        pytest.skip(f"the SLICOT files are not in {data_folder()} (set MORBENCH_SHARED_DATA)")
    return c


# --- the case format -------------------------------------------------------------------------
def test_the_collection_is_listed_in_order():
    assert list(all_matrix_cases()) == NAMES
    for c in all_matrix_cases().values():
        assert c.default_band in c.bands and c.orders


def test_a_missing_file_is_one_error_naming_the_path_and_the_variable(monkeypatch, tmp_path):
    monkeypatch.setenv("MORBENCH_SHARED_DATA", str(tmp_path))
    c = get_matrix_case("iss")
    assert not c.available
    with pytest.raises(MorbenchError, match="MORBENCH_SHARED_DATA") as e:
        c.load()
    assert str(tmp_path / "mor" / "iss.mat") in str(e.value)


def test_cases_lists_the_collection_and_marks_absent_files(capsys, monkeypatch, tmp_path):
    monkeypatch.setenv("MORBENCH_SHARED_DATA", str(tmp_path))
    code, out, _ = run(capsys, "cases")
    assert code == 0 and "SLICOT collection" in out
    assert all(f"{n}  " in out for n in NAMES) and out.count("[file absent]") == len(NAMES)
    code, out, _ = run(capsys, "cases", "--json")
    rows = {r["name"]: r for r in json.loads(out) if r.get("kind") == "matrix"}
    assert list(rows) == NAMES and not any(r["available"] for r in rows.values())
    assert rows["iss"]["inputs"] == 3 and rows["mna1"]["descriptor"] is True


def test_matrix_market_files_load_like_a_mat_file(monkeypatch, tmp_path):
    rng = np.random.default_rng(24)
    a = sp.random(6, 6, density=0.5, random_state=rng, format="csr") - 4 * sp.identity(6)
    b, c = rng.standard_normal((6, 2)), rng.standard_normal((1, 6))
    (tmp_path / "mor").mkdir()
    for k, m in {"A": a, "B": b, "C": c}.items():
        sio.mmwrite(str(tmp_path / "mor" / f"toy_{k}.mtx"), m)
    toml = tmp_path / "toy.toml"
    toml.write_text('name = "toy"\nstates = 6\ninputs = 2\noutputs = 1\norders = [2]\n'
                    '[files]\nA = "toy_A.mtx"\nB = "toy_B.mtx"\nC = "toy_C.mtx"\n'
                    '[bands]\nfull = [0.1, 10.0]\n', encoding="utf-8")
    monkeypatch.setenv("MORBENCH_SHARED_DATA", str(tmp_path))
    plant = load_matrix_case(toml).load()
    h = plant.frequency_response(np.array([0.5]))[0]
    ref = c @ np.linalg.solve(0.5j * np.eye(6) - a.toarray(), b)
    assert h.shape == (1, 2) and np.allclose(h, ref, rtol=1e-12, atol=0)


def test_a_case_file_that_contradicts_its_matrix_file_is_refused(monkeypatch, tmp_path):
    (tmp_path / "mor").mkdir()
    sio.savemat(str(tmp_path / "mor" / "two.mat"), {"A": -np.eye(2), "B": np.ones((2, 1)),
                                                    "C": np.ones((1, 2))})
    toml = tmp_path / "two.toml"
    toml.write_text('name = "two"\nfile = "two.mat"\nstates = 3\ninputs = 1\noutputs = 1\n'
                    'orders = [1]\n[bands]\nfull = [0.1, 10.0]\n', encoding="utf-8")
    monkeypatch.setenv("MORBENCH_SHARED_DATA", str(tmp_path))
    with pytest.raises(MorbenchError, match="the file has 2 states"):
        load_matrix_case(toml).load()
    toml.write_text(toml.read_text().replace("orders = [1]", "orders = [5]"))
    with pytest.raises(MorbenchError, match="orders must be in 1..2"):
        load_matrix_case(toml)


def test_the_cli_still_refuses_cleanly(capsys, monkeypatch, tmp_path):
    monkeypatch.setenv("MORBENCH_CASES", str(tmp_path / "nowhere"))
    refused(capsys, "cases", fragment="MORBENCH_CASES entry")
