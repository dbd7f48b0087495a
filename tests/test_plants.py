"""Plants of any size (morbench.plants): sparse and frequency-response plants through the
public API, checked against dense python-control models built another way."""

import control as ct
import numpy as np
import pytest
import scipy.sparse as sp
from morbench_cases.scale import (
    dense_plant,
    frequency_response_sparse,
    heat_rod,
    heat_rod_exact_response,
    mass_spring_chain,
)

import morbench
from morbench.core.errors import MorbenchError
from morbench.core.plants import FrequencyResponsePlant, SparsePlant, as_plant
from morbench.core.score import frequency_grid, frequency_response, ser_db

BAND = (0.01, 1.0)


def test_banded_solves_equal_superlu_and_the_dense_model():
    a, b, c, d = heat_rod(300)
    p = SparsePlant(a, b, c, d)
    w = np.geomspace(1e-3, 1e3, 50)
    h = p(1j * w)
    np.testing.assert_allclose(h, frequency_response_sparse(a, b, c, d, w), rtol=1e-9)
    np.testing.assert_allclose(h, frequency_response(dense_plant(300), w), rtol=1e-8)
    assert p.nstates == 300 and p._band == (1, 1)  # tridiagonal: the banded LAPACK path


def test_descriptor_plant_equals_the_dense_second_order_model():
    e, a, b, c, d = mass_spring_chain(40)
    p = SparsePlant(a, b, c, d, e)
    dense = ct.ss(np.linalg.solve(e.toarray(), a.toarray()),
                  np.linalg.solve(e.toarray(), b.toarray()), c.toarray(), d.toarray())
    assert np.all(np.linalg.eigvals(dense.A).real < 0)  # every mode damped
    w = np.geomspace(1e-2, 1e2, 80)
    np.testing.assert_allclose(p(1j * w), frequency_response(dense, w), rtol=1e-8)
    # a general (non-banded) sparsity pattern takes the SuperLU path: same numbers
    perm = np.random.default_rng(0).permutation(a.shape[0])
    q = SparsePlant(a[perm][:, perm], b[perm], c[:, perm], d, e[perm][:, perm])
    assert sum(q._band) > 32
    np.testing.assert_allclose(q(1j * w), p(1j * w), rtol=1e-9)


def test_threads_give_the_same_numbers():
    a, b, c, d = heat_rod(500)
    w = np.geomspace(1e-2, 1e1, 31)
    np.testing.assert_array_equal(SparsePlant(a, b, c, d, workers=3)(1j * w),
                                  SparsePlant(a, b, c, d)(1j * w))


def test_public_awls_on_a_sparse_plant_equals_the_dense_bode_path():
    """The API never densifies the sparse plant; its model equals AWLS from the dense model's
    exact line values (python-control evaluates those), to rounding."""
    a, b, c, d = heat_rod(300)
    sparse = morbench.reduce(SparsePlant(a, b, c, d), 6, "awls", band=BAND)
    dense = morbench.reduce(dense_plant(300), 6, "awls", band=BAND, source="freq",
                            excitation="multisine")
    w = frequency_grid(BAND)
    hs, hd = frequency_response(sparse, w), frequency_response(dense, w)
    assert ser_db(hd, hd - hs) > 100  # same model to 1e-5 relative
    h0 = frequency_response(dense_plant(300), w)
    assert ser_db(h0, h0 - hs) > 115  # measured 123.6 dB (docs/scale.md)


def test_a_pde_frequency_response_is_a_plant():
    """The rod's exact (PDE) response, no matrices at all."""
    p = FrequencyResponsePlant(heat_rod_exact_response, nstates=10**6)
    red = morbench.reduce(p, 6, "awls", band=BAND)
    assert morbench.ser_f(p, red, BAND) > 100
    with pytest.raises(MorbenchError, match="only a frequency response"):
        morbench.reduce(p, 6, "bt-matchdc")


def test_dense_methods_refuse_above_the_memory_limit_and_say_how_to_raise_it(monkeypatch):
    a, b, c, d = heat_rod(2000)
    p = SparsePlant(a, b, c, d)
    with pytest.raises(MorbenchError, match=r"32 MB for 2000 states, above the 10 MB limit.*"
                                            r"MORBENCH_MAX_DENSE_MB"):
        p.to_statespace(max_dense_mb=10)
    monkeypatch.setenv("MORBENCH_MAX_DENSE_MB", "10")
    with pytest.raises(MorbenchError, match="hankel.*needs the plant's matrices"):
        morbench.reduce(p, 6, "hankel")
    monkeypatch.setenv("MORBENCH_MAX_DENSE_MB", "ten")
    with pytest.raises(MorbenchError, match="must be a number of megabytes"):
        p.to_statespace()


def test_sparse_plants_from_tuples_and_bad_input():
    a, b, c, d = heat_rod(50)
    assert isinstance(as_plant((a, b, c, d)), SparsePlant)
    with pytest.raises(MorbenchError, match="SISO"):
        SparsePlant(a, sp.hstack([b, b]), c, d)
    with pytest.raises(MorbenchError, match="NaN or inf"):
        SparsePlant(a * np.nan, b, c, d)
    with pytest.raises(MorbenchError, match="not a plant"):
        as_plant("H3")
    with pytest.raises(MorbenchError, match="between 1 and 49"):
        morbench.reduce((a, b, c, d), 50, "awls", band=BAND)


def test_pymor_round_trip_and_pymor_methods_on_the_sparse_model():
    pytest.importorskip("pymor", reason="pyMOR not installed: pip install 'morbench[peers]'")
    a, b, c, d = heat_rod(400)
    p = SparsePlant(a, b, c, d)
    back = SparsePlant.from_pymor(p.to_pymor())
    w = np.geomspace(1e-2, 1e1, 20)
    np.testing.assert_allclose(back(1j * w), p(1j * w), rtol=1e-12)
    for name, floor in (("bt", 95.0), ("irka", 95.0)):
        res = morbench.reduce(p, 6, name, band=BAND, return_result=True)
        assert morbench.ser_f(p, res.model, BAND) > floor, name
    bt = morbench.reduce(p, 6, "bt", return_result=True)
    # pyMOR's bound 2 sum_{k>r} sigma_k holds for the sampled error
    wh = np.geomspace(1e-4, 1e4, 200)
    err = np.max(np.abs(p(1j * wh) - frequency_response(bt.model, wh)))
    assert err <= bt.bounds["hinf_upper"] * (1 + 1e-6)


def test_the_guide_scale_snippet_runs_as_written():
    from pathlib import Path

    guide = Path(__file__).resolve().parents[1] / "docs" / "reduction-bench.md"
    text = guide.read_text(encoding="utf-8")
    block = text.split("## Scale: large sparse plants", 1)[1].split("```python\n", 1)[1]
    code = block.split("```", 1)[0].replace("50_000", "300")  # small, same code
    ns = {"morbench": morbench}
    exec(compile(code, "docs/reduction-bench.md", "exec"), ns)
    assert morbench.ser_f(ns["plant"], ns["red"], BAND) > 115
