"""Run time of every reducer on every case (pytest-benchmark).

``make bench`` writes results/benchmarks.json; compare each reducer with ``bt-matchdc`` of the
same case (same run, same machine): the ratio of medians is what is reported, never absolute
seconds.  ``make test`` runs each once with ``--benchmark-disable`` so they cannot rot.
"""

import pytest

from morbench import cases
from morbench.plugins import available, get_reducer

CASES = cases.names()
REDUCERS = sorted(available())


@pytest.mark.parametrize("reducer_name", REDUCERS)
@pytest.mark.parametrize("case_name", CASES)
def test_reduce(benchmark, case_name, reducer_name):
    case = cases.get(case_name)
    reducer = get_reducer(reducer_name)
    benchmark.group = case_name
    band = case.band("default")
    model = benchmark(reducer.reduce, case.plant, case.order, band=band, case=case)
    assert model.ninputs == 1
