import pytest

from morbench.identification.f18.case import load_case


@pytest.fixture(scope="session")
def longitudinal():
    c = load_case("f18-longitudinal")
    return c, c.data()


@pytest.fixture(scope="session")
def lateral():
    c = load_case("f18-lateral")
    return c, c.data()
