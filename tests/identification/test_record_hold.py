"""Every identifier estimates under the record's hold, through the API and the CLI.

The plant is the C-8 short-period model, q'' + 2.276 q' + 2.558 q = -1.913 de' -
1.82 de, at 50 Hz with a 1 s doublet, noise-free.  ZOH data by ``scipy.signal.cont2discrete`` +
``dlsim``, FOH data by ``scipy.signal.lsim`` (linear between samples): code the suite did not
write.  For each identifier x {ZOH, FOH} x {hold given, auto}: the parameters to 1e-6 relative
or the identifier's stated structural limit (below), and the hold used in the result.
"""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest
from scipy import signal

import morbench
from morbench.core.errors import MorbenchError, MorbenchWarning
from morbench.identification.registry import tf_params
from tests.clirun import run

NUM, DEN = [-1.913, -1.82], [1.0, 2.276, 2.558]
TRUE = np.array([2.558, 2.276, -1.82, -1.913])  # a0, a1, b0, b1
DT = 0.02

#: exact under both holds (1e-6 relative, noise-free)
EXACT = ("oe", "srivc", "equation-error", "output-error", "combined", "subspace")
#: estimate under one hold only, and their structural limit there: the modulating-function
#: identifiers read the samples as a smooth signal (Gregory quadrature), nearest to FOH but not
#: FOH across the doublet's corners (measured 1.5e-3 awls, 1.3e-3 awls-mimo on this one output,
#: 1.1e-2 ls, 4.7e-2 wls with the default bandwidth); passeri's discrete model assumes a held
#: input and is exact there.
ONE_HOLD = {"awls": ("foh", 3e-3), "awls-mimo": ("foh", 3e-3), "ls": ("foh", 2e-2),
            "wls": ("foh", 1e-1), "passeri": ("zoh", 1e-6)}
EXACT_TOL = 1e-6


def _record():
    t = np.arange(0.0, 10.0, DT)
    u = np.where(t < 0.5, 1.0, np.where(t < 1.0, -1.0, 0.0))
    d = signal.cont2discrete(signal.tf2ss(NUM, DEN), DT, method="zoh")
    yz = signal.dlsim(d[:4] + (DT,), u)[1][:, 0]
    yf = signal.lsim((NUM, DEN), u, t, interp=True)[1]
    return t, u, {"zoh": yz, "foh": yf}


T, U, Y = _record()


def _rel(theta):
    return float(np.max(np.abs(np.asarray(theta) - TRUE) / np.abs(TRUE)))


def _expect(method, data_hold):
    """(tolerance or None when the identifier cannot estimate under the data's hold, the hold
    it must report)."""
    if method in EXACT:
        return EXACT_TOL, data_hold
    only, tol = ONE_HOLD[method]
    return (tol if only == data_hold else None), only


@pytest.mark.parametrize("method", EXACT + tuple(ONE_HOLD))
@pytest.mark.parametrize("data_hold", ["zoh", "foh"])
@pytest.mark.parametrize("asked", ["given", "auto"])
def test_api(method, data_hold, asked):
    tol, used = _expect(method, data_hold)
    rec = morbench.Record(U, Y[data_hold], t=T,
                          intersample=data_hold if asked == "given" else "auto")
    if tol is None and asked == "given":
        with pytest.raises(MorbenchError, match=f"cannot estimate under intersample "
                                                f"'{data_hold}'"):
            morbench.fit(rec, 2, method, num_degree=1)
        return
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        model = morbench.fit(rec, 2, method, num_degree=1)
    assert model.info.intersample == used
    if tol is None:  # auto on data of the hold it cannot honour: said, not silent
        assert any(issubclass(x.category, MorbenchWarning)
                   and f"the data favour {data_hold}" in str(x.message) for x in w)
        return
    assert _rel(tf_params(model)) < tol, _rel(tf_params(model))


def _csv(tmp_path, data_hold, line):
    p = tmp_path / f"c8_{data_hold}.csv"
    head = f"# intersample: {data_hold}\n" if line else ""
    p.write_text(head + "t,u,y\n" + "\n".join(
        f"{a:.10g},{b:.10g},{c:.17g}" for a, b, c in zip(T, U, Y[data_hold], strict=True)))
    return p


@pytest.mark.parametrize("method", EXACT + tuple(ONE_HOLD))
@pytest.mark.parametrize("data_hold", ["zoh", "foh"])
@pytest.mark.parametrize("asked", ["given", "auto"])
def test_cli(method, data_hold, asked, tmp_path, capsys):
    """The hold given by the file's ``# intersample:`` line, or none (auto)."""
    tol, used = _expect(method, data_hold)
    path = _csv(tmp_path, data_hold, asked == "given")
    argv = ["fit", path, "--order", 2, "--num-degree", 1, "--method", method, "--json"]
    code, out, err = run(capsys, *argv)
    if tol is None and asked == "given":
        assert code == 2 and out == "" and len(err.strip().splitlines()) == 1
        assert f"cannot estimate under intersample '{data_hold}'" in err
        return
    assert code == 0, err
    r = json.loads(out)
    assert r["intersample"]["chosen"] == r["intersample"]["estimated_under"] == used
    code, text, err = run(capsys, *argv[:-1])  # the printed result names the hold too
    assert code == 0 and f"under {used.upper()}" in text, (text, err)
    if tol is None:
        assert f"the data favour {data_hold}" in " ".join(r.get("warnings", []))
        return
    theta = [r["params"][k] for k in ("a0", "a1", "b0", "b1")]
    assert _rel(theta) < tol


@pytest.mark.parametrize("hold", ["zoh", "foh"])
def test_cli_intersample_changes_the_estimate_and_prints_the_hold(hold, tmp_path, capsys):
    """``--intersample foh`` returned the ZOH model; now it is the estimate's hold."""
    path = _csv(tmp_path, "foh", line=False)
    code, out, err = run(capsys, "fit", path, "--order", 2, "--num-degree", 1, "--method",
                         "oe", "--intersample", hold)
    assert code == 0, err
    assert f"under {hold.upper()}" in out
    code, out, _ = run(capsys, "fit", path, "--order", 2, "--num-degree", 1, "--method", "oe",
                       "--intersample", hold, "--json")
    r = json.loads(out)
    theta = [r["params"][k] for k in ("a0", "a1", "b0", "b1")]
    if hold == "foh":
        assert _rel(theta) < EXACT_TOL
    else:  # the ZOH estimate of FOH data is biased (the half-sample delay): a different model
        assert _rel(theta) > 1e-3


def test_the_hold_is_given_once(tmp_path, capsys):
    path = _csv(tmp_path, "foh", line=False)
    code, out, err = run(capsys, "fit", path, "--order", 2, "--method", "oe", "--intersample",
                         "foh", "-o", "intersample=zoh")
    assert code == 2 and "given twice" in err


def test_auto_on_a_tie_keeps_the_declared_hold():
    """A smooth, slow input with 5 % noise: both holds fit alike; the declared hold is kept
    (here zoh, on FOH data: the data cannot tell), and the result says they were alike."""
    t = np.arange(0.0, 40.0, DT)
    u = np.sin(0.3 * t) + 0.4 * np.sin(0.7 * t)
    y = signal.lsim((NUM, DEN), u, t, interp=True)[1]
    rng = np.random.default_rng(7)
    y = y + 0.05 * np.std(y) * rng.standard_normal(y.size)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", MorbenchWarning)
        from morbench.identification.registry import get_identifier, identify_under_hold
        res = identify_under_hold(get_identifier("oe"), t, u, y, 2, "auto", declared="zoh",
                                  num_degree=1)
    ch = res.info["intersample_choice"]
    assert ch["alike"] and ch["chosen"] == "zoh" and "declared" in ch["reason"]


def test_the_matrix_covers_every_registered_identifier():
    from morbench.identification.registry import available_identifiers

    # the package's own (a test may register a third-party one for a while)
    own = {name for name, ep in available_identifiers().items()
           if getattr(ep, "value", "").startswith("morbench_identifiers.")}
    assert len(own) >= 11 and own <= set(EXACT) | set(ONE_HOLD)
