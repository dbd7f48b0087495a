"""Intersample behaviour on data made outside morbench: scipy.signal.lsim (FOH: a smooth input,
linear between samples) and cont2discrete + dlsim (ZOH: a staircase command), of known models
at 50 Hz with 30 dB SNR.  Under ``intersample="auto"``: the true model's SER is within 0.1 dB of
its exact-simulation SER, the right hold is picked, delays and lags come out within 2 % with no
half-sample bias, and the clean data flag nothing."""

import json

import numpy as np
import pytest
from scipy import signal

from morbench.core.score import ser_db
from morbench.diagnosis import compare, diagnose, from_arrays

pytestmark = pytest.mark.filterwarnings("ignore::scipy.signal.BadCoefficients")

DT, N = 0.02, 2000
NUM, DEN = [-1.5358, -0.2435], [1.0, 0.5095, 0.3579]  # F-18 q/delta_h (Shen app. A)
MODEL = {"num": NUM, "den": DEN}


def _input(hold, rng):
    if hold == "foh":  # a sampled smooth signal
        b, a = signal.butter(4, 8.0 * DT / np.pi)
        u = signal.lfilter(b, a, rng.standard_normal(N + 200))[200:]
    else:  # a digital command: random levels held for 4 samples
        u = np.repeat(rng.standard_normal(N // 4 + 1), 4)[:N]
    return u / np.std(u)


def _data(hold, tau=0.0, lag=None, seed=5):
    rng = np.random.default_rng(seed)
    u = _input(hold, rng)
    num, den = np.array(NUM), np.array(DEN)
    if lag is not None:
        num, den = num * lag, np.polymul(den, [1.0, lag])
    d = int(round(tau / DT))
    assert abs(d * DT - tau) < 1e-12
    ud = np.r_[np.zeros(d), u[: N - d]]
    if hold == "foh":
        _, y0, _ = signal.lsim(signal.lti(num, den), ud, np.arange(N) * DT)
    else:
        _, y0 = signal.dlsim(signal.cont2discrete((num, den), DT, "zoh"), ud)
        y0 = y0[:, 0]
    y = y0 + 10 ** (-30 / 20) * np.std(y0) * rng.standard_normal(N)
    return from_arrays(u, y, dt=DT), y, y0


@pytest.mark.parametrize("hold", ["foh", "zoh"])
def test_true_model_scores_its_exact_ser_and_auto_picks_the_hold(hold):
    data, y, y0 = _data(hold)
    s = compare(data, MODEL).summary
    assert s["intersample"]["chosen"] == hold
    assert set(s["intersample"]["ser_db"]) == {"zoh", "foh"}
    exact = ser_db(y, y - y0)
    assert abs(s["ser_db"] - exact) < 0.1, (s["ser_db"], exact)
    other = "zoh" if hold == "foh" else "foh"
    assert s["intersample"]["ser_db"][other] < exact - 0.5  # the wrong hold costs visibly
    forced = compare(data, MODEL, intersample=other).summary
    assert forced["intersample"]["chosen"] == other
    assert forced["ser_db"] == pytest.approx(s["intersample"]["ser_db"][other], abs=1e-9)


@pytest.fixture(scope="module")
def runs():
    out = {}
    for hold in ("foh", "zoh"):
        for name, kw in (("delay", {"tau": 0.08}), ("lag", {"lag": 6.0}), ("clean", {})):
            data, _, _ = _data(hold, **kw)
            out[hold, name] = diagnose(data, MODEL)
    data, _, _ = _data("foh", tau=0.30)
    out["foh", "delay0.3"] = diagnose(data, MODEL)
    return out


@pytest.mark.parametrize("hold,name,kind,param,truth", [
    ("foh", "delay", "delay", "tau", 0.08),
    ("foh", "delay0.3", "delay", "tau", 0.30),
    ("zoh", "delay", "delay", "tau", 0.08),
    ("foh", "lag", "lag", "pole", 6.0),
    ("zoh", "lag", "lag", "pole", 6.0),
])
def test_effect_found_under_the_right_hold_without_half_sample_bias(runs, hold, name, kind,
                                                                    param, truth):
    r = runs[hold, name]
    assert r["intersample"]["chosen"] == hold, r["intersample"]
    top = r["candidates"][0]
    assert top["kind"] == kind and top["significant"], r["verdict"]
    got = top["params"][param]
    assert abs(got - truth) < 0.02 * truth, got
    if kind == "delay":
        assert abs(got - truth) < DT / 4, got  # the old ZOH-on-FOH error was DT / 2
    assert r["verdict"].startswith(f"Best explanation: {kind}")


@pytest.mark.parametrize("hold", ["foh", "zoh"])
def test_clean_data_flag_nothing(runs, hold):
    r = runs[hold, "clean"]
    assert r["intersample"]["chosen"] == hold
    assert not any(c.get("significant") for c in r["candidates"]), r["verdict"]
    assert r["verdict"].startswith("no missing effect detected")


def test_bad_intersample_is_one_line_exit_2(cli, tmp_path):
    data, _, _ = _data("foh")
    p = tmp_path / "d.csv"
    np.savetxt(p, np.column_stack([data.t, data.u[:, 0], data.y[:, 0]]), delimiter=",",
               header="t,u,y", comments="")
    for cmd in ("compare", "diagnose"):
        code, out, err = cli([cmd, str(p), "--model", '{"num": [1], "den": [1, 1]}',
                              "--intersample", "bl"])
        assert code == 2, err
        assert err.count("\n") == 1 and "--intersample 'bl'" in err and "zoh" in err


def test_named_effect_preferred_to_an_anonymous_extra_pole():
    """Significance rule: fewer parameters and as good a fit as the
    one-order-higher refit is significant; clearly worse than it, or too close to the
    same-order refit, is not.  On a white residual (n_eff = N) it is the plain BIC rule; on
    fewer effective samples (a correlated residual) the same RSS ratio is weaker."""
    from morbench.diagnosis.diagnose import beats_linear

    N, ln = 2000, np.log(2000)
    refit = {"rss": 2.0, "n_params": 7}
    up = {"rss": 1.0, "n_params": 9}
    assert beats_linear(0.99, 8, refit, up, N)  # lower BIC than the higher order
    # N ln(RSS/RSS_up) = 8.98: the higher order's BIC is lower (> ln N) but by < 10, fewer params
    assert N * np.log(1.0045) > ln and beats_linear(1.0045, 8, refit, up, N)
    assert not beats_linear(1.006, 8, refit, up, N)  # N ln = 12 >= 10
    assert not beats_linear(1.0045, 9, refit, up, N)  # not fewer parameters
    r5, r15 = 2.0 / np.exp((5 + ln) / N), 2.0 / np.exp((15 + ln) / N)  # BIC 5 / 15 below
    assert not beats_linear(r5, 8, refit, None, N)  # 5 below the refit only
    assert beats_linear(r15, 8, refit, None, N)
    # plain BIC 12.5 below the refit on 2000 samples; on 100 effective samples 1.0 - ln 100
    assert beats_linear(1.98, 8, refit, None, N)
    assert not beats_linear(1.98, 8, refit, None, 100.0)


def test_declared_intersample_in_csv(cli, tmp_path):
    data, _, _ = _data("foh")
    for line, want in (("# intersample: foh\n", "foh"), ("# InterSample = zoh\n", "zoh"),
                       ("", "foh")):
        p = tmp_path / "d.csv"
        rows = "".join(f"{float(t)!r},{float(a)!r},{float(b)!r}\n" for t, a, b in
                       zip(data.t, data.u[:, 0], data.y[:, 0], strict=True))
        p.write_text(line + "t,u,y\n" + rows)
        code, out, err = cli(["compare", str(p), "--model", json.dumps(MODEL), "--json"])
        assert code == 0, err
        b = json.loads(out)["intersample"]
        assert b["chosen"] == want
        assert b["requested"] == ("auto" if not line else want)
    p.write_text("# intersample: linear\nt,u,y\n" + rows)
    code, out, err = cli(["compare", str(p), "--model", json.dumps(MODEL)])
    assert code == 2 and err.count("\n") == 1 and "intersample 'linear'" in err
