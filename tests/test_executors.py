"""Serial, process-pool and Dask runs give the same tables, byte for byte."""

import pytest

from morbench.errors import MorbenchError
from morbench.executors import map_ordered
from morbench.mft.montecarlo import run_study
from morbench.report import write_results
from morbench.sweep import reduction_sweep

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
