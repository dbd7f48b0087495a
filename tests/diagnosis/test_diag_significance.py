"""Significance under correlated residuals: the BIC rule on an effective sample size
(morbench/diagnosis/significance.py), the validation record of ``--iterate`` and its stop.

The records are made by scipy (``lsim``), with seeded white or AR(1)-coloured noise.
"""

import json

import numpy as np
import pytest
from scipy import signal

from morbench.diagnosis import from_arrays, iterate
from morbench.diagnosis.iterate_cases import DT, delay_offset
from morbench.diagnosis.iterate_cli import iterate_text
from morbench.diagnosis.significance import effective_dbic, effective_samples, integrated_time

PLANT = {"num": [2.0], "den": [1.0, 0.8, 4.0]}


def _coloured_record(seed: int, n: int = 2000, pole: float = 0.97, snr: float = 0.3):
    """The plant's output plus AR(1) noise (pole ``pole``) of ``snr`` times its std."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) * DT
    u = signal.lfilter([0.2], [1, -0.8], rng.standard_normal(n))
    y = signal.lsim((PLANT["num"], PLANT["den"]), u, t)[1]
    w = signal.lfilter([1.0], [1.0, -pole], rng.standard_normal(n))
    return from_arrays(u, y + snr * np.std(y) * w / np.std(w), t=t, intersample="foh")


def test_integrated_time_white_coloured_narrowband():
    rng = np.random.default_rng(11)
    white = [integrated_time(rng.standard_normal(4000)) for _ in range(10)]
    assert max(white) < 1.3 and np.median(white) < 1.05, white  # white: the plain rule
    a = 0.8  # AR(1): tau = (1 + a) / (1 - a) = 9
    ar = [integrated_time(signal.lfilter([1], [1, -a], rng.standard_normal(20000)))
          for _ in range(5)]
    assert np.median(ar) == pytest.approx(9.0, rel=0.25), ar
    # a narrow-band residual (poles 0.98 exp(+-1j)): small spectrum at zero, yet correlated;
    # the sum of squared autocorrelations, (1 + r^4) / ((1 - r^2)(1 - 2 r^2 cos 2 + r^4)) ~ 25
    nb = integrated_time(signal.lfilter([1], [1, -2 * 0.98 * np.cos(1.0), 0.98**2],
                                        rng.standard_normal(20000)))
    assert 12 < nb < 40, nb
    assert effective_samples(rng.standard_normal(1000)) <= 1000


def test_effective_dbic_is_the_plain_difference_at_n():
    N, r1, r2 = 500, 2.0, 1.5
    plain = (N * np.log(r1 / N) + 3 * np.log(N)) - (N * np.log(r2 / N) + 4 * np.log(N))
    assert effective_dbic(r1, 3, r2, 4, N) == pytest.approx(plain, rel=1e-12)


@pytest.mark.parametrize("seed", [1])
def test_coloured_noise_flags_nothing_the_plain_rule_would(seed):
    """The true linear model plus strongly coloured noise (AR(1), pole 0.97): nothing is
    missing.  The plain BIC (N = 2000) calls some effect 'significant'; on the effective
    sample size nothing is."""
    data = _coloured_record(seed)
    res = iterate(data, PLANT, max_steps=1)
    assert res["steps"] == [], [(s["kind"], s["delta_bic"], s["n_eff"]) for s in res["steps"]]
    cands = [c for c in res.diagnoses[0]["candidates"] if c.get("applicable")]
    assert max(c["delta_bic"] for c in cands) >= 10  # what the white rule would have added
    assert all(c["n_eff"] < data.n / 5 for c in cands)


@pytest.fixture(scope="module")
def validated():
    """Estimation: delay + offset (seed 1); validation: the same plant and delay, another
    input (seed 5), without the offset: the offset does not carry over."""
    est, model, _ = delay_offset()
    val0, _, _ = delay_offset(seed=5)
    val = from_arrays(val0.u[:, 0], val0.y[:, 0] - 0.2, t=val0.t, intersample="foh",
                      source="validation")
    return est, model, val, iterate(est, model, validate=val)


def test_validation_stops_the_loop_and_undoes_the_step(validated):
    est, model, val, res = validated
    assert res["stopped"] == "validation stopped improving", res["stop_reason"]
    undone = res["validation"]["undone"]
    assert undone["kind"] == "offset"
    kinds = [s["kind"] for s in res["steps"]]
    assert "offset" not in kinds and "offset" not in [e["kind"] for e in
                                                      res["model"].get("effects", [])]
    # every kept step raised the validation SER; the undone one did not
    sers = [res["start"]["validation"]["ser_db"]] + [s["validation"]["ser_db"] for s in
                                                     res["steps"]]
    assert all(b > a for a, b in zip(sers, sers[1:], strict=False))
    assert undone["validation_ser_db"] <= sers[-1]
    assert "validation SER" in res["stop_reason"]


def test_cli_validate(cli, tmp_path, validated, csv_of):
    est, model, val, res = validated
    e, v = csv_of(tmp_path / "est.csv", est), csv_of(tmp_path / "val.csv", val)
    # the fixture's loop stops at step 1 (the offset undone): --max-steps 1 is the same run
    code, out, err = cli(["diagnose", e, "--model", json.dumps(model), "--iterate",
                          "--validate", v, "--max-steps", "1", "--json"])
    assert code == 0, err
    r = json.loads(out)
    assert r["stopped"] == "validation stopped improving"
    assert r["validation"]["undone"]["kind"] == res["validation"]["undone"]["kind"]
    text = iterate_text(res)
    assert "validation SER" in text and "validation record" in text


@pytest.mark.parametrize("extra, msg", [
    (["--validate", "VAL"], "add --iterate"),
    (["--iterate", "--validate", "TWO"], "same columns"),
])
def test_cli_validate_refusals(cli, tmp_path, extra, msg, validated, csv_of):
    est, model, val, _ = validated
    e = csv_of(tmp_path / "est.csv", est)
    v = csv_of(tmp_path / "val.csv", val)
    two = tmp_path / "two.csv"
    two.write_text("t,u1,u2,y\n" + "".join(f"{k * DT},{k % 3},{k % 5},{k % 7}\n"
                                            for k in range(200)))
    argv = [{"VAL": v, "TWO": str(two)}.get(a, a) for a in extra]
    code, out, err = cli(["diagnose", e, "--model", json.dumps(model)] + argv)
    assert code == 2, (out, err)
    assert err.count("\n") == 1 and msg in err, err
