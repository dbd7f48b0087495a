"""``compare --x0 observer`` (Shen's Appendix C) beside the least-squares initial state, through
the public API and the CLI: agreement on noise-free data (dlsim/lsim records, not our simulator)
and their variances under noise (seeded Monte Carlo)."""

import json

import control as ct
import numpy as np
from scipy import signal

from morbench.diagnosis import compare, from_arrays
from tests.clirun import refused, run

NUM, DEN = [2.0, 1.0], [1.0, 0.8, 4.0]
DT, N = 0.02, 1500
X0 = np.array([0.5, -0.3])  # in control.ss(tf) coordinates (only the outputs are compared)


def _siso_record():
    rng = np.random.default_rng(3)
    u = np.repeat(rng.standard_normal(N // 25), 25)  # a held random staircase (ZOH exact)
    sys = ct.ss(ct.tf(NUM, DEN))
    d = signal.cont2discrete((sys.A, sys.B, sys.C, sys.D), DT, "zoh")
    y = signal.dlsim(d, u, x0=X0)[1][:, 0]
    return DT * np.arange(N), u, y


def test_noise_free_siso_agree():
    # the observer's start error decays by e^{-10}: its x0 within 1e-3 relative of least
    # squares', and its output within 1e-3 of the record's scale (SER > 60 dB)
    t, u, y = _siso_record()
    d = from_arrays(u, y, t=t, intersample="zoh")
    ls = compare(d, {"num": NUM, "den": DEN})
    ob = compare(d, {"num": NUM, "den": DEN}, x0="observer")
    assert ls.summary["ser_db"] > 200
    assert ob.summary["ser_db"] > 60
    a, b = np.array(ls.summary["x0"]), np.array(ob.summary["x0"])
    assert np.max(np.abs(a - b)) < 1e-3 * np.max(np.abs(a))
    assert "Appendix C" in ob.summary["x0_method"]


def test_noise_free_simo_longitudinal_agree(longitudinal):
    # F-18 longitudinal A.1 (1 input, outputs alpha and q) as a state-space model, record by
    # scipy lsim (linear between samples = foh) from a nonzero initial state.  (The lateral
    # B.1 has the unstable spiral root, which compare refuses.)
    c, df = longitudinal
    sys = c.state_space()
    t = df.t.to_numpy()
    U = df[c.inputs].to_numpy()
    x0 = np.array([0.01, -0.02])
    Y = signal.lsim((sys.A, sys.B, sys.C, sys.D), U, t, X0=x0)[1]
    d = from_arrays(U, Y, t=t, intersample="foh")
    spec = {k: np.asarray(getattr(sys, k)).tolist() for k in "ABCD"}
    ls = compare(d, spec).summary
    ob = compare(d, spec, x0="observer").summary
    assert np.allclose(ls["x0"], x0, atol=1e-6 * np.abs(x0).max())
    assert np.allclose(ob["x0"], x0, atol=1e-3 * np.abs(x0).max())
    assert min(o["ser_db"] for o in ob["outputs"]) > 50


def test_variance_under_noise_through_compare():
    # 60 seeded runs, white output noise at 10 % of the output's rms: both unbiased within
    # 3 Monte Carlo standard errors; least squares (the minimum-variance linear unbiased
    # estimate) has the smaller variance of every state -- measured ratio in docs/f18.md
    t, u, y = _siso_record()
    ref = compare(from_arrays(u, y, t=t, intersample="zoh"), {"num": NUM, "den": DEN})
    truth = np.array(ref.summary["x0"])
    rng = np.random.default_rng(1415)
    sig = 0.1 * np.std(y)
    est = {"lstsq": [], "observer": []}
    for _ in range(60):
        d = from_arrays(u, y + sig * rng.standard_normal(N), t=t, intersample="zoh")
        for m in est:
            est[m].append(compare(d, {"num": NUM, "den": DEN}, x0=m, windows=1).summary["x0"])
    ls, ob = np.array(est["lstsq"]), np.array(est["observer"])
    for e in (ls, ob):
        assert np.all(np.abs(e.mean(0) - truth) < 3 * e.std(0) / np.sqrt(60))
    assert np.all(ls.var(0) < ob.var(0))


def test_cli_x0_observer(tmp_path, capsys):
    t, u, y = _siso_record()
    f = tmp_path / "rec.csv"
    np.savetxt(f, np.column_stack([t, u, y]), delimiter=",", header="t,u,y", comments="")
    model = json.dumps({"num": NUM, "den": DEN})
    code, out, _ = run(capsys, "compare", f, "--model", model, "--x0", "observer", "--json")
    assert code == 0
    s = json.loads(out)
    assert "Appendix C" in s["x0_method"] and s["ser_db"] > 60
    refused(capsys, "compare", f, "--model", model, "--x0", "kalman", fragment="--x0 'kalman'")


def test_observer_refuses_a_restoring_force_model():
    # a cubic-stiffness model (a restoring force inside the dynamics): Appendix C is linear
    import pytest

    from morbench.core.errors import MorbenchError

    t, u, y = _siso_record()
    spec = {"num": [4.0], "den": [1.0, 0.8, 4.0],
            "effects": [{"kind": "cubic_stiffness", "params": {"k3": 0.5}}]}
    with pytest.raises(MorbenchError, match="--x0 observer needs a linear model"):
        compare(from_arrays(u, y, t=t, intersample="zoh"), spec, x0="observer")


def test_cli_simo_csv_both_estimates(tmp_path, capsys, longitudinal):
    # the MIMO CSV path through `morbench compare`: t,u,y1,y2 of the F-18 longitudinal A.1
    # from a nonzero initial state (scipy lsim), the model as a state-space JSON
    c, df = longitudinal
    sys = c.state_space()
    t = df.t.to_numpy()
    u = df["delta_h"].to_numpy()
    x0 = np.array([0.01, -0.02])
    Y = signal.lsim((sys.A, sys.B, sys.C, sys.D), u, t, X0=x0)[1]
    f = tmp_path / "lon.csv"
    np.savetxt(f, np.column_stack([t, u, Y]), delimiter=",", header="t,u,y1,y2", comments="",
               fmt="%.12e")
    model = json.dumps({k: np.asarray(getattr(sys, k)).tolist() for k in "ABCD"})
    got = {}
    for m in ("lstsq", "observer"):
        code, out, err = run(capsys, "compare", f, "--model", model, "--x0", m,
                             "--intersample", "foh", "--json")
        assert code == 0, err
        s = json.loads(out)
        assert [o["name"] for o in s["outputs"]] == ["y1", "y2"]
        got[m] = np.array(s["x0"])
    assert np.allclose(got["lstsq"], x0, atol=1e-6 * np.abs(x0).max())
    assert np.allclose(got["observer"], x0, atol=1e-3 * np.abs(x0).max())
