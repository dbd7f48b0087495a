"""High-order models: ``compare`` takes an order-60 model; ``diagnose`` refuses one
above its stated limit at once, naming the limit and how to raise it."""

from __future__ import annotations

import json
import time

import numpy as np
import pytest
from clirun import refused
from scipy import signal

from morbench.core.errors import MorbenchError
from morbench.diagnosis import compare, diagnose, from_arrays
from morbench.diagnosis.limits import MAX_DIAGNOSE_ORDER, check_diagnose_order

NOISE = 0.02


def _order60(n_order: int = 60, N: int = 4000):
    """A stable modal model (pairs at 0.1..10 rad/s) and its data by scipy's lsim."""
    rng = np.random.default_rng(60)
    w = np.geomspace(0.1, 10, n_order // 2)
    z = rng.uniform(0.05, 0.5, n_order // 2)
    A = np.zeros((n_order, n_order))
    for i, (wk, zk) in enumerate(zip(w, z, strict=True)):
        wd = wk * np.sqrt(1 - zk**2)
        A[2 * i:2 * i + 2, 2 * i:2 * i + 2] = [[-zk * wk, wd], [-wd, -zk * wk]]
    B = rng.standard_normal((n_order, 1))
    C = rng.standard_normal((1, n_order))
    D = np.zeros((1, 1))
    dt = 0.05
    u = rng.standard_normal(N)
    t = np.arange(N) * dt
    y = signal.lsim((A, B, C, D), u, t)[1]
    y = y + NOISE * np.std(y) * rng.standard_normal(N)
    spec = {"A": A.tolist(), "B": B.tolist(), "C": C.tolist(), "D": D.tolist()}
    return from_arrays(u, y, t=t, intersample="foh"), spec, (t, u, y)


def test_compare_takes_an_order_60_model():
    data, spec, _ = _order60()
    res = compare(data, spec)
    # the true model: its SER is the noise level, 20 log10(1 / 0.02) = 34 dB (within 1.5 dB)
    assert abs(res.summary["ser_db"] - 20 * np.log10(1 / NOISE)) < 1.5
    assert np.isfinite(res.summary["ser_db"])


def test_diagnose_refuses_order_60_at_once_naming_the_limit():
    data, spec, _ = _order60()
    t0 = time.perf_counter()
    with pytest.raises(MorbenchError, match=rf"order 60, above diagnose's limit of "
                                            rf"{MAX_DIAGNOSE_ORDER} .*--max-order 60"):
        diagnose(data, spec)
    assert time.perf_counter() - t0 < 30  # refused before any fit (it ran > 10 min before)


def test_diagnose_cli_order_limit_and_how_to_raise_it(capsys, tmp_path):
    data, spec, (t, u, y) = _order60(n_order=4)
    csv = tmp_path / "d.csv"
    np.savetxt(csv, np.c_[t, u, y], delimiter=",", header="t,u,y", comments="")
    model = tmp_path / "m.json"
    model.write_text(json.dumps(spec))
    refused(capsys, "diagnose", csv, "--model", model, "--max-order", "3",
            fragment="the model has order 4, above diagnose's limit of 3")
    refused(capsys, "diagnose", csv, "--model", model, "--max-order", "0",
            fragment="--max-order must be a whole number >= 1")


def test_check_diagnose_order_accepts_up_to_the_limit():
    check_diagnose_order(MAX_DIAGNOSE_ORDER)
    check_diagnose_order(60, max_order=60)
    with pytest.raises(MorbenchError, match="--max-order 13"):
        check_diagnose_order(MAX_DIAGNOSE_ORDER + 1)
