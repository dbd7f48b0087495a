"""The square-root cascade (sqrt_outflow, overflow): simulator against solve_ivp, the fit on
records made by solve_ivp, the ranking by diagnose, clean records, bad input, the real tanks.

Records: two stores x1' = b u - k1 sqrt(x1), x2' = k1 sqrt(x1) - k2 sqrt(x2), y = x2 + zero,
integrated by scipy's solve_ivp sample by sample (rtol 1e-10), input held (ZOH) or linear
(FOH) between samples; dt = 4 s like the cascaded-tanks benchmark.
"""

from pathlib import Path

import numpy as np
import pytest
from scipy import signal
from scipy.integrate import solve_ivp

from morbench.core.errors import MorbenchError
from morbench.core.score import ser_db
from morbench.diagnosis import diagnose
from morbench.diagnosis.data import from_arrays
from morbench.diagnosis.effects import CATALOGUE
from morbench.diagnosis.model import Model, model_from_spec
from morbench.diagnosis.oefit import fit
from morbench.diagnosis.tanksim import cascade_states

TANKS = Path(__file__).resolve().parents[3] / "shared" / "data" / "cascaded-tanks.csv"
DT = 4.0
K, B, ZERO = (0.06, 0.05), 0.05, 0.5


def _input(seed: int, n: int = 1024, hold_samples: int = 16) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.repeat(rng.uniform(1.5, 5.0, -(-n // hold_samples)), hold_samples)[:n]


def _ivp(u, x0, hold="zoh", k=K, b=B, cap1=np.inf, share=0.0, cap2=np.inf):
    """Levels at the samples by solve_ivp (rtol 1e-10), one integration per sample interval."""
    N = u.size
    X = np.empty((N, len(x0)))
    x = np.array(x0, dtype=float)

    def rhs(t, x, j):
        v = u[j] if hold == "zoh" else u[j] + (u[j + 1] - u[j]) * (t / DT - j)
        q = np.sqrt(np.maximum(x, 0.0))
        d1 = b * v - k[0] * q[0]
        spill = 0.0
        if x[0] >= cap1 and d1 > 0:
            spill, d1 = d1, 0.0
        d2 = k[0] * q[0] - k[1] * q[1] + share * spill
        if x[1] >= cap2 and d2 > 0:
            d2 = 0.0
        return [d1, d2]

    for j in range(N):
        X[j] = x
        if j < N - 1:
            s = solve_ivp(rhs, (j * DT, (j + 1) * DT), x, args=(j,), rtol=1e-10, atol=1e-12)
            x = np.minimum(s.y[:, -1], [cap1, cap2])
    return X


@pytest.mark.parametrize("hold", ["zoh", "foh"])
def test_simulator_matches_solve_ivp(hold):
    u = _input(1, 300) + 0.3 * np.sin(0.05 * np.arange(300))
    X = cascade_states(u, DT, K, B, [2.0, 1.5], hold=hold)
    Xr = _ivp(u, [2.0, 1.5], hold)
    assert np.max(np.abs(X - Xr)) <= 1e-6 * np.max(Xr)  # RK4 at rate*h <= 0.05


def test_overflow_simulator_matches_solve_ivp():
    """Caps reached and left: within 1e-3 of the peak (projection is first order at the
    instant a cap is reached; solve_ivp here caps at the sample)."""
    u = _input(2, 300) * 1.6
    kw = dict(cap1=12.0, share=0.4, cap2=10.0)
    X = cascade_states(u, DT, K, B, [2.0, 1.5], level1=12.0, share=0.4, level2=10.0)
    Xr = _ivp(u, [2.0, 1.5], **kw)
    assert np.max(X[:, 0]) == pytest.approx(12.0) and np.max(X[:, 1]) == pytest.approx(10.0)
    assert np.max(np.abs(X - Xr)) <= 1e-3 * np.max(Xr)


def _record(seed=3, noise=0.02, hold="zoh"):
    u = _input(seed)
    y = _ivp(u, [2.0, 1.5], hold)[:, 1] + ZERO
    y = y + noise * np.random.default_rng(seed + 100).standard_normal(y.size)
    return u, y


def _linear_first(u, y):
    from morbench.diagnosis.realdata_study import linear_start

    return model_from_spec(linear_start(from_arrays(u, y, dt=DT), 2))


@pytest.mark.parametrize("hold", ["zoh", "foh"])
def test_fit_recovers_openings_from_the_linear_fit(hold):
    u, y = _record(hold=hold)
    lin = _linear_first(u, y)
    r = fit(u, y, DT, lin, ["sqrt_outflow"], starts=[{"sqrt_outflow": {}}], hold=hold)
    e = r.model.effect("sqrt_outflow").params
    assert e["k1"] == pytest.approx(K[0], rel=0.05)
    assert e["k2"] == pytest.approx(K[1], rel=0.05)
    assert e["b"] == pytest.approx(B, rel=0.05)
    assert e["zero"] == pytest.approx(ZERO, abs=0.05)
    # the standard errors cover the truth (a 4-sigma check on one record)
    assert abs(e["k1"] - K[0]) < 4 * r.uncertainty["sqrt_outflow.k1"]
    # the model's linear part is the linearization: real poles at k/(2 sqrt(x*))
    assert np.all(np.isreal(np.roots(r.model.den)))


def test_diagnose_ranks_sqrt_outflow_first():
    u, y = _record(seed=5)
    lin = _linear_first(u, y)
    d = diagnose(from_arrays(u, y, dt=DT, intersample="zoh"), lin.to_spec())
    best = d["candidates"][0]
    assert best["kind"] == "sqrt_outflow" and best["significant"]
    assert best["params"]["k1"] == pytest.approx(K[0], rel=0.05)
    assert best["params"]["k2"] == pytest.approx(K[1], rel=0.05)


@pytest.mark.slow  # a whole diagnose of the catalogue
def test_clean_linear_cascade_gets_nothing():
    """A linear cascade of two stores (lsim, FOH, 512 samples) with noise: sqrt_outflow is
    fitted (it applies) and is not significant, and nothing is added."""
    u = _input(7, 512)
    sys = signal.lti([0.002], np.polymul([1, 0.05], [1, 0.02]))
    _, yl, _ = signal.lsim(sys, u, np.arange(u.size) * DT)
    y = yl + 0.01 * np.random.default_rng(7).standard_normal(u.size)
    lin = _linear_first(u, y)
    assert CATALOGUE["sqrt_outflow"].applies(lin) is None  # it is a candidate
    d = diagnose(from_arrays(u, y, dt=DT, intersample="foh"), lin.to_spec())
    sig = [c["kind"] for c in d["candidates"] if c.get("significant")]
    assert "sqrt_outflow" not in sig and sig == []
    c = next(c for c in d["candidates"] if c["kind"] == "sqrt_outflow")
    assert c["applicable"] and not c["significant"]  # fitted, and it does not pay


def test_bad_combinations_are_one_line_errors():
    lin = {"num": [0.002], "den": [1.0, 0.07, 0.001]}
    with pytest.raises(MorbenchError, match="add sqrt_outflow first"):
        model_from_spec({**lin, "effects": [{"kind": "overflow", "params": {
            "level1": 10, "share": 0.5, "level2": 10}}]})
    with pytest.raises(MorbenchError, match="not an oscillator"):
        model_from_spec({"num": [1.0], "den": [1.0, 0.2, 4.0], "effects": [
            {"kind": "sqrt_outflow", "params": {"k1": 0.1, "k2": 0.1, "b": 0.1}}]})
    with pytest.raises(MorbenchError, match="not combined with lag"):
        model_from_spec({**lin, "effects": [
            {"kind": "sqrt_outflow", "params": {"k1": 0.1, "k2": 0.1, "b": 0.1}},
            {"kind": "lag", "params": {"pole": 1.0}}]})
    m = model_from_spec({**lin, "effects": [
        {"kind": "sqrt_outflow", "params": {"k1": 0.1, "k2": 0.1, "b": 0.1}}]})
    from morbench.diagnosis.rank import _applicable

    assert "not combined" in _applicable("delay", m)
    assert _applicable("overflow", m) is None
    assert isinstance(m, Model) and m.nonlinear_state


@pytest.mark.skipif(not TANKS.is_file(), reason="shared cascaded-tanks data not present")
@pytest.mark.slow  # a whole diagnose of the catalogue
def test_real_tanks_sqrt_outflow_and_overflow_beat_the_linear_stand_in():
    """On the benchmark's estimation record; scored on the validation record with a free
    initial state.  The linear loop's best was 20.13 dB on validation (order 2 + lag)."""
    from morbench.diagnosis.compare import compare
    from morbench.diagnosis.realdata_study import linear_start, load_dataset

    est, val = load_dataset("cascaded-tanks")
    u, y = est.siso()
    lin = model_from_spec(linear_start(est, 2))
    r = fit(u, y, DT, lin, ["sqrt_outflow"], starts=[{"sqrt_outflow": {}}])
    e = r.model.effect("sqrt_outflow").params
    X = r.levels
    r2 = fit(u, y, DT, r.model, ["sqrt_outflow", "overflow"], starts=[{"overflow": {
        "level1": float(np.quantile(X[:, 0], 0.95)), "share": 0.5,
        "level2": float(np.max(y) - e["zero"])}}])
    assert ser_db(y, r2.residual) > 24.0
    v = compare(val, r2.model, intersample="zoh").summary["ser_db"]
    assert v > 22.0  # 22.9 dB measured (RMSE about 0.44 V)
    cap = r2.model.effect("overflow").params["level2"] + r2.model.effect(
        "sqrt_outflow").params["zero"]
    assert cap == pytest.approx(10.0, abs=0.1)  # the measured level saturates at 10 V


def test_an_input_that_changes_sign_is_screened_out():
    """A pump's flow is never negative: on a zero-mean input the default ranking does not fit
    a square-root cascade (clean first-order record, lsim)."""
    rng = np.random.default_rng(4)
    u = signal.lfilter([0.2], [1, -0.8], rng.standard_normal(600))
    t = np.arange(u.size) * 0.05
    y = signal.lsim(([2.0], [1.0, 2.0]), u, t)[1] + 0.001 * rng.standard_normal(u.size)
    d = diagnose(from_arrays(u, y, t=t, intersample="foh"), {"num": [2.0], "den": [1.0, 2.0]})
    c = next(c for c in d["candidates"] if c["kind"] == "sqrt_outflow")
    assert c.get("screened") and "changes sign" in c["reason"]


def test_a_failed_covariance_is_a_warning_and_the_fit_stands(monkeypatch):
    """When the Jacobian's pseudo-inverse fails, the fit is kept without standard errors and
    a MorbenchWarning says so (nothing silent)."""
    from morbench.core.errors import MorbenchWarning

    u, y = _record()
    lin = _linear_first(u, y)

    def broken(*a, **k):
        raise np.linalg.LinAlgError("SVD did not converge")

    monkeypatch.setattr(np.linalg, "pinv", broken)
    with pytest.warns(MorbenchWarning, match="standard errors are not reported"):
        r = fit(u, y, DT, lin, ["sqrt_outflow"], starts=[{"sqrt_outflow": {}}], hold="zoh")
    assert r.model.effect("sqrt_outflow").params["k1"] == pytest.approx(K[0], rel=0.05)
    assert not any(k.startswith("sqrt_outflow.") for k in r.uncertainty)
