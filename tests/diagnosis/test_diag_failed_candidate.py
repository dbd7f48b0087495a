"""A candidate whose fit fails numerically is a failed row with its reason, not a failed
diagnosis (the 2e5-sample benchmark met "Eigenvalues did not converge" in one candidate)."""

import numpy as np
import pytest

from morbench.core.errors import MorbenchWarning
from morbench.diagnosis import diagnose
from morbench.diagnosis.iterate_cases import delay_offset


def test_failed_candidate_fit_is_a_row_with_its_reason(monkeypatch):
    import sys

    mod = sys.modules["morbench.diagnosis.rank"]  # the ranking fits each candidate
    real = mod.fit

    def flaky(*args, label="", **kw):
        if label == "+lag":
            raise np.linalg.LinAlgError("Eigenvalues did not converge")
        return real(*args, label=label, **kw)

    monkeypatch.setattr(mod, "fit", flaky)
    data, model, _ = delay_offset(n=1500)
    with pytest.warns(MorbenchWarning, match="lag: its fit failed"):
        d = diagnose(data, model, kinds=["lag", "offset"])
    lag = next(c for c in d["candidates"] if c["kind"] == "lag")
    assert lag["failed"] and not lag["applicable"] and "LinAlgError" in lag["reason"]
    off = next(c for c in d["candidates"] if c["kind"] == "offset")
    assert off["applicable"] and off["significant"]  # the others are still ranked


# the model the loop had reached at step 2 on iterate_cases.delay_offset(n=4000, seed=7) ranked
# on its first 1000 samples (the long-record benchmark's settings under make test): a resonance
# beside a linear part degenerated to poles -1745 and -2.1e-7 rad/s (dt = 0.05 s)
DEGENERATE = {"num": [3.189720874084708], "den": [1.0, 1745.3658940408075, 0.00037049441571938656],
              "effects": [{"kind": "resonance", "params": {
                  "omega": 1.9485458029945733, "zeta": 0.19204332972358976,
                  "r1": -0.4694952159496825, "r0": 1.6544098978569814}}]}


def test_the_seed_7_candidate_is_fitted_and_ranked():
    """Its +lag fit met a free-response mode rounded to exactly 0 (NaN in the design matrix,
    then ``LinAlgError`` in the least-squares step); now every candidate is a fitted row and
    the hidden delay ranks first, within 5 % of the truth."""
    import warnings

    from morbench.diagnosis import from_arrays
    from morbench.diagnosis.longrecord import RANK_SAMPLES, WHOLE_LIMIT, ranking_window

    data, _, truth = delay_offset(n=4000, seed=7)
    i0, i1 = ranking_window(data, RANK_SAMPLES // 50, WHOLE_LIMIT // 50)
    win = from_arrays(data.u[i0:i1, 0], data.y[i0:i1, 0], dt=data.dt, intersample="foh")
    with warnings.catch_warnings():
        warnings.simplefilter("error", MorbenchWarning)
        d = diagnose(win, DEGENERATE, kinds=["lag", "delay"])
    rows = {c["kind"]: c for c in d["candidates"]}
    assert rows["lag"]["applicable"] and not rows["lag"].get("failed"), rows["lag"]
    assert np.isfinite(rows["lag"]["bic"])
    best = d["candidates"][0]
    assert best["kind"] == "delay" and best["significant"]
    assert best["params"]["tau"] == pytest.approx(truth["delay"]["tau"], rel=0.05)


def test_a_failed_start_of_the_mode_residues_is_a_warning(monkeypatch):
    """``_Nonlinear.start_residues``: when the start model cannot be simulated the residues
    start at zero, said by a MorbenchWarning (it was a silent ``pass``)."""
    from morbench.core.errors import MorbenchError
    from morbench.diagnosis import model_from_spec
    from morbench.diagnosis.oefit import _Nonlinear

    data, _, _ = delay_offset(n=300)
    u, y = data.siso()
    base = model_from_spec({"num": [2.0], "den": [1.0, 0.8, 4.0]})
    prob = _Nonlinear(u, y, data.dt, base, ["cubic_stiffness", "resonance"], "foh")
    st = {"cubic_stiffness": {"k3": 1.0}, "resonance": {"omega": 9.0, "zeta": 0.05, "r1": 0.0,
                                                        "r0": 0.0}}
    th = prob.theta0(base, st)

    def boom(self, *a, **k):
        raise MorbenchError("the substep would exceed the limit")

    monkeypatch.setattr(type(prob.model(th, "s")), "nonlinear_states", boom)
    with pytest.warns(MorbenchWarning, match="residues start at zero.*substep"):
        out = prob.start_residues(th)
    assert np.all(np.isfinite(out))
