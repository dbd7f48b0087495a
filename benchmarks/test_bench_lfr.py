"""The grey-box engine's spring path against the special kernel it is to replace.

A mass with a quadratic and a cubic spring (``y'' + 0.8 y' + 4 y + 0.4 y^2 + 2 y^3 = 4 u``, FOH,
a low-passed random input of unit deviation at 0.2 s, about 16 samples per period) on 4e3
and 4e4 samples: ``morbench.diagnosis.simulate.restoring_response`` (numba-compiled ETDRK4)
against ``morbench.diagnosis.lfr.simulate`` (ETDRK4 on the LFR form, its compiled sweep),
groups ``lfr-spring-4k`` and ``lfr-spring-40k``.  Both are checked against each other here
(2e-6 of the peak).  numba's compile happens in the untimed first call.  Under ``make test``
(``--benchmark-disable``) each runs once on a record 10 times shorter.
"""

import numpy as np
import pytest
from scipy import signal

from morbench.diagnosis.lfr import (
    CoulombFriction,
    CubicSpring,
    GreyBox,
    LinearPart,
    QuadraticSpring,
    simulate,
)
from morbench.diagnosis.simulate import restoring_response

A1, A0, B0, K2, K3, DT = 0.8, 4.0, 4.0, 0.4, 2.0, 0.2


def _input(n):
    rng = np.random.default_rng(5)
    u = signal.lfilter([0.3], [1, -0.7], rng.standard_normal(n))
    return u / np.std(u)


def _kernel(u):
    A = np.array([[0.0, 1.0], [-A0, -A1]])
    X, _ = restoring_response(A, np.array([[0.0], [B0]]), np.array([1.0, 0.0]), (K2, K3), u,
                              DT, hold="foh", bf=np.array([0.0, 1.0]))
    return X[:, 0]


def _engine(u):
    model = GreyBox(LinearPart.mass(A1, A0, B0), [QuadraticSpring(k2=K2), CubicSpring(k3=K3)])
    return simulate(model, u, DT, "foh")


def _compare(benchmark, impl, n):
    u = _input(n // 10 if benchmark.disabled else n)
    first, other = (_kernel, _engine) if impl == "restoring_response" else (_engine, _kernel)
    first(u)  # compile (or load numba's cache) outside the timing
    y = benchmark.pedantic(first, args=(u,), rounds=5, iterations=1)
    ref = other(u)
    assert np.max(np.abs(y - ref)) < 2e-6 * np.max(np.abs(ref))


@pytest.mark.benchmark(group="lfr-spring-4k")
@pytest.mark.parametrize("impl", ["restoring_response", "lfr.simulate"])
def test_bench_lfr_spring_4k(benchmark, impl):
    _compare(benchmark, impl, 4000)


@pytest.mark.benchmark(group="lfr-spring-40k")
@pytest.mark.parametrize("impl", ["restoring_response", "lfr.simulate"])
def test_bench_lfr_spring_40k(benchmark, impl):
    _compare(benchmark, impl, 40000)


FC = 0.6  # Coulomb friction on the same mass with the cubic spring (stick-slip events)


def _friction_kernel(u):
    A = np.array([[0.0, 1.0], [-A0, -A1]])
    X, _ = restoring_response(A, np.array([[0.0], [B0]]), np.array([1.0, 0.0]), (0.0, K3),
                              0.5 * u, DT, hold="foh", coulomb=FC)
    return X[:, 0]


def _friction_engine(u):
    model = GreyBox(LinearPart.mass(A1, A0, B0), [CubicSpring(k3=K3), CoulombFriction(fc=FC)])
    return simulate(model, 0.5 * u, DT, "foh")


def _compare_friction(benchmark, impl, n):
    u = _input(n // 10 if benchmark.disabled else n)
    first, other = ((_friction_kernel, _friction_engine) if impl == "stickslip"
                    else (_friction_engine, _friction_kernel))
    first(u)  # compile outside the timing
    y = benchmark.pedantic(first, args=(u,), rounds=5, iterations=1)
    ref = other(u)
    assert np.max(np.abs(y - ref)) < 1e-5 * np.max(np.abs(ref))


@pytest.mark.benchmark(group="lfr-friction-4k")
@pytest.mark.parametrize("impl", ["stickslip", "lfr.simulate"])
def test_bench_lfr_friction_4k(benchmark, impl):
    _compare_friction(benchmark, impl, 4000)


@pytest.mark.benchmark(group="lfr-friction-40k")
@pytest.mark.parametrize("impl", ["stickslip", "lfr.simulate"])
def test_bench_lfr_friction_40k(benchmark, impl):
    _compare_friction(benchmark, impl, 40000)
