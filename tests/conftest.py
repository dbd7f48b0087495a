import os

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")


@pytest.fixture(scope="session")
def all_cases():
    import morbench

    return {n: morbench.cases.get(n) for n in morbench.cases.names()}
