"""an offset that trades off against the initial state, or is implausible
against the data's range, is not significant (real data: DaISy ball and beam, dt 0.1 s); and
the "refit with order n+1" advice is a command that works."""

import json
from pathlib import Path

import numpy as np
import pytest
from scipy import signal

from morbench.diagnosis import diagnose, from_arrays, load_csv
from morbench.diagnosis.diagnose import refit_command
from morbench.diagnosis.iterate_cases import DT, _input
from morbench.identification.fit import fit as mft

BB = Path(__file__).resolve().parents[3] / "shared" / "data" / "daisy-ball-and-beam.csv"


@pytest.mark.skipif(not BB.exists(), reason="../shared/data is absent")
def test_ball_and_beam_offset_is_not_significant():
    data = load_csv(BB, dt=0.1)
    t, (u, y) = data.t, data.siso()
    m = mft(t, u, y, 3, "awls", stable=True)  # what `morbench fit --order 3 --stable` gives
    d = diagnose(data, m, kinds=["offset", "lag"])
    off = next(c for c in d["candidates"] if c["kind"] == "offset")
    assert abs(y).max() < 0.2 and abs(off["params"]["output"]) > 10  # the cancelling offset
    assert off["significant"] is False
    assert "trades off against the initial state" in off["evidence"]
    assert "implausible" in off["evidence"]
    assert not d["verdict"].startswith("Best explanation: offset")
    # the plain order-3 fit is unstable, so the advice for order 3 carries --stable
    assert refit_command(data, 3).endswith("--stable")


def _lead_lag():
    """2 (s + 0.5) / ((s^2 + 0.8 s + 4)(s + 2)) by lsim (FOH), 1 % noise: a pole-zero pair no
    catalogue effect holds, so the one-order-higher linear model is the finding."""
    n = 3000
    u = _input(n, 4)
    t = np.arange(n) * DT
    y = signal.lsim((np.polymul([2.0], [1.0, 0.5]), np.polymul([1, 0.8, 4], [1.0, 2.0])),
                    u, t)[1]
    y = y + 0.01 * np.std(y) * np.random.default_rng(5).standard_normal(n)
    return from_arrays(u, y, t=t, intersample="foh"), {"num": [0.5], "den": [1, 0.8, 4]}


def test_refit_advice_is_a_command_that_works(cli, tmp_path):
    data, model = _lead_lag()
    path = tmp_path / "d.csv"
    with open(path, "w") as f:
        f.write("# intersample: foh\nt,u,y\n")
        f.writelines(f"{a:.10g},{b:.12g},{c:.12g}\n"
                     for a, b, c in zip(data.t, data.u[:, 0], data.y[:, 0], strict=True))
    code, out, err = cli(["diagnose", str(path), "--model", json.dumps(model), "--json"])
    assert code == 0, err
    r = json.loads(out)
    assert r["advice"].startswith(f"morbench fit {path} --order 3"), r["advice"]
    assert r["advice"] in r["verdict"]
    code, out, err = cli(r["advice"].split()[1:] + ["--json"])
    assert code == 0, err
    fitted = json.loads(out)
    assert np.all(np.real(np.roots(fitted["den"])) < 0)
