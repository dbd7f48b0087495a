"""API arguments and data scales checked before any solver runs (root causes left
in docs/hardening.md): each refusal is one MorbenchError naming the problem and the fix, where
a raw TypeError/ValueError, a LAPACK failure or a hang used to come out."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap

import control as ct
import numpy as np
import pytest
from clirun import refused
from scipy import signal

import morbench
from morbench.core.errors import MorbenchError
from morbench.core.score import check_model, score_model
from morbench.diagnosis import compare, from_arrays
from morbench.identification.fit import fit
from morbench.reduction import cases

DT = 0.05


def _record(n: int = 600):
    rng = np.random.default_rng(416)
    u = rng.standard_normal(n)
    t = np.arange(n) * DT
    y = signal.lsim(([1.0], [1.0, 0.7, 1.0]), u, t)[1]  # scipy, not our simulator
    return t, u, y


@pytest.mark.parametrize("kwargs, match", [
    ({"order": "2"}, r"order must be a whole number >= 1, got '2' \(str\)"),
    ({"order": 2.0}, r"order must be a whole number >= 1, got 2.0 \(float\)"),
    ({"order": True}, r"order must be a whole number"),
    ({"order": 0}, r"order must be a whole number >= 1, got 0"),
    ({"order": 2, "num_degree": "1"}, r"num_degree must be a whole number >= 0"),
    ({"order": 2, "bogus": 3}, r"identifier 'awls' takes no option 'bogus'; its options: M, "),
    ({"order": 2, "method": "oe", "bogus": 3},
     r"identifier 'oe' takes no option 'bogus'; its options: intersample, max_nfev"),
])
def test_fit_arguments(kwargs, match):
    t, u, y = _record()
    with pytest.raises(MorbenchError, match=match):
        fit(t, u, y, **kwargs)


def test_fit_takes_numpy_integers():
    t, u, y = _record()
    model = fit(t, u, y, np.int64(2), num_degree=np.int32(0))
    np.testing.assert_allclose(model.info.info["den"], [1.0, 0.7, 1.0], rtol=0.05)


@pytest.mark.parametrize("scale, match", [
    ((1.0, 1.0, 1.0, True), r"t must be strictly increasing \(t\[1\]"),
    ((1e-300, 1.0, 1.0, False), r"sample interval 5e-302 s is outside 1e-100..1e\+100 s; "
                                r"rescale time"),
    ((1e9, 1.0, 1e299, False), r"the output y varies by .*e\+29\d over the record; rescale"),
    ((1.0, 1.0, 1e-301, False), r"the output y varies by .*e-30\d over the record; rescale"),
    ((1.0, 1e-301, 1.0, False), r"the input u varies by .*e-30\d over the record; rescale"),
])
@pytest.mark.parametrize("method", ["awls", "srivc"])
def test_fit_scales(scale, match, method):
    ts, us, ys, reverse = scale
    t, u, y = _record()
    t = t[::-1] if reverse else t
    with pytest.raises(MorbenchError, match=match):
        fit(t * ts, u * us, y * ys, 2, method)


def test_fit_cli_tiny_dt_is_one_line(capsys, tmp_path):
    _, u, y = _record()
    p = tmp_path / "uy.csv"
    np.savetxt(p, np.c_[u, y], delimiter=",", header="u,y", comments="")
    refused(capsys, "fit", p, "--order", "2", "--dt", "1e-300",
            fragment="sample interval 1e-300 s is outside")


def test_compare_checks_the_input_scale():
    t, u, y = _record()
    data = from_arrays(u * 1e-301, y, t=t)
    with pytest.raises(MorbenchError, match=r"the input u varies by .* rescale it"):
        compare(data, {"num": [1.0], "den": [1.0, 0.7, 1.0]})


def test_reduce_band_of_words_is_refused():
    h3 = cases.get("H3")
    with pytest.raises(MorbenchError, match=r"a band is two numbers \(w1, w2\) in rad/s"):
        morbench.reduce(h3.plant, 2, band=("a", "b"))


@pytest.mark.parametrize("num, den, match", [
    ([np.nan], [1.0, 1.0], "NaN or inf coefficients"),
    ([1.0], [np.inf, 1.0], "NaN or inf coefficients"),
    ([1e308], [1e-308, 1.0], "overflow when its denominator is made monic"),
    ([1.0, 0.0, 0.0], [1.0, 1.0], "improper"),
])
def test_check_model_refuses_before_any_solver(num, den, match):
    with pytest.raises(MorbenchError, match=match):
        check_model(ct.tf(num, den))


def test_check_model_state_space_and_types():
    with pytest.raises(MorbenchError, match="state-space matrices have NaN"):
        check_model(ct.ss([[-1.0]], [[1.0]], [[np.nan]], [[0.0]]))
    with pytest.raises(MorbenchError, match="must be a python-control system"):
        check_model([1, 2])
    check_model(ct.tf([1.0], [1.0, 2.0]))  # a plain model passes


def test_a_stable_model_with_an_infinite_score_is_an_error():
    h3 = cases.get("H3")  # a pole at -1e300: the response under-/overflows
    with pytest.raises(MorbenchError, match="came out infinite for this stable model"):
        score_model(h3.plant, ct.tf([1.0], [1e-300, 1.0]), band="0.1:10", order=3)


_HANG = textwrap.dedent("""
    import control as ct, numpy as np, warnings
    warnings.simplefilter("ignore")
    from morbench import cases, score
    from morbench.core.errors import MorbenchError
    h3 = cases.get("H3")
    for num, den in (([np.nan], [1, 1]), ([1e308], [1e-308, 1])):
        try:
            score.score_model(h3.plant, ct.tf(num, den), band="0.1:10", order=3)
        except MorbenchError as e:
            print("refused:", e)
""")


def test_score_model_of_the_issue_returns_at_once():
    # before: slycot td04ad never returned (the suite would hang: a subprocess with a timeout)
    proc = subprocess.run([sys.executable, "-c", _HANG], capture_output=True, text=True,
                          timeout=120, check=False)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.count("refused:") == 2, proc.stdout


def test_score_cli_of_the_issue_is_one_line(capsys):
    refused(capsys, "score", "--case", "H3", "--model",
            json.dumps({"num": [1e308], "den": [1e-308, 1]}), fragment="coefficients")
