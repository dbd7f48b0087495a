"""Serial, process-pool and Dask runs give the same tables, byte for byte."""

import pytest

from morbench.core.errors import MorbenchError
from morbench.core.executors import map_ordered
from morbench.reduction.sweep import reduction_sweep
from morbench.report.results import write_results
from morbench.studies.mft_montecarlo import run_study

CASES = ["H3", "H6"]
REDUCERS = ["bt-matchdc", "awls", "ffpade"]
TABLES = ["all.csv", "H3.csv", "H6.csv", "H3.md", "H6.md"]


def _square(x):
    return x * x


def test_map_ordered_keeps_order_and_checks_workers():
    tasks = list(range(7))
    assert map_ordered(_square, tasks) == [t * t for t in tasks]
    assert map_ordered(_square, tasks, workers=2) == [t * t for t in tasks]
    with pytest.raises(MorbenchError, match="at least 1"):
        map_ordered(_square, tasks, workers=0)


@pytest.fixture(scope="module")
def serial_tables(tmp_path_factory):
    out = tmp_path_factory.mktemp("serial")
    write_results(out, case_names=CASES, reducers=REDUCERS, figures=False, readme=None)
    return {name: (out / name).read_bytes() for name in TABLES}


def test_workers_give_identical_tables(serial_tables, tmp_path):
    write_results(tmp_path, case_names=CASES, reducers=REDUCERS, figures=False, readme=None,
                  workers=2)
    for name in TABLES:
        assert (tmp_path / name).read_bytes() == serial_tables[name], name


def test_dask_local_gives_identical_tables(serial_tables, tmp_path):
    pytest.importorskip("distributed", reason="dask.distributed not installed")
    write_results(tmp_path, case_names=CASES, reducers=REDUCERS, figures=False, readme=None,
                  dask="local")
    for name in TABLES:
        assert (tmp_path / name).read_bytes() == serial_tables[name], name


def test_sweeps_are_executor_independent():
    a = reduction_sweep("H4", ["awls", "bt-matchdc"], [0, 10], [0, 1])
    b = reduction_sweep("H4", ["awls", "bt-matchdc"], [0, 10], [0, 1], workers=2)
    assert a.equals(b)
    assert len(a) == 8
    noisy = a[(a["model"] == "awls") & (a["nsr_percent"] == 10)]["ser_f_db"].to_numpy()
    clean = a[(a["model"] == "awls") & (a["nsr_percent"] == 0)]["ser_f_db"].to_numpy()
    assert (noisy != clean).all()  # the noise reached the data
    ref = a[a["model"] == "bt-matchdc"]
    assert ref["ser_f_db"].nunique() == 1 and ref["note"].str.contains("deterministic").all()
    s1 = run_study(n_runs=10, nsr=(12.7, 51.5))
    s2 = run_study(n_runs=10, nsr=(12.7, 51.5), workers=2)
    assert s1.equals(s2)


def test_sparse_frequency_solves_are_identical_on_every_executor():
    """SparsePlant spreads its solves with map_ordered(threads=True); the values are those of
    the serial run, bit for bit, and so are the Gramian-based scores built on them."""
    import numpy as np
    from morbench_cases.scale import heat_rod, mass_spring_chain

    from morbench.core.plants import SparsePlant

    s = 1j * np.geomspace(1e-3, 1e3, 37)
    e, a, b, c, d = mass_spring_chain(50)
    for args in (heat_rod(400), (a, b, c, d, e)):
        serial = SparsePlant(*args)(s)
        for k in (2, 3, 8):
            np.testing.assert_array_equal(SparsePlant(*args, workers=k)(s), serial)
    assert map_ordered(_square, range(5), workers=3, threads=True) == [0, 1, 4, 9, 16]
