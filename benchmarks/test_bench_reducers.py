"""Run time of every reducer on every case (pytest-benchmark).

``make bench`` writes results/benchmarks.json; compare each reducer with ``bt-matchdc`` of the
same case (same run, same machine): the ratio of medians is what is reported, never absolute
seconds.  ``make test`` runs each once with ``--benchmark-disable`` so they cannot rot.
"""

import pytest

from morbench.core.errors import MorbenchError
from morbench.core.plugins import available, get_reducer, is_available
from morbench.reduction import cases

CASES = cases.names()
# plugins whose optional dependency is missing are listed by `morbench reducers`, not timed
REDUCERS = sorted(n for n in available() if is_available(get_reducer(n)))


@pytest.mark.parametrize("reducer_name", REDUCERS)
@pytest.mark.parametrize("case_name", CASES)
def test_reduce(benchmark, case_name, reducer_name):
    case = cases.get(case_name)
    reducer = get_reducer(reducer_name)
    benchmark.group = case_name
    band = case.band("default")
    try:
        reducer.reduce(case.plant, case.order, band=band, case=case)
    except MorbenchError as e:  # e.g. mffm has too few modulating lines in H2's narrow band
        pytest.skip(f"{reducer_name} does not apply to {case_name}: {e}")
    model = benchmark(reducer.reduce, case.plant, case.order, band=band, case=case)
    assert model.ninputs == 1
