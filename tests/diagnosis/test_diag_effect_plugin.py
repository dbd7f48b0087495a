"""An effect from a separately installed package, found through the ``morbench.effects`` entry
point: it is a diagnose candidate, ranked first on data where it is the only hidden effect (data
made by scipy's cont2discrete/dlsim under ZOH), and a model spec may hold it."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from clirun import install_fixture, morbench_subprocess
from scipy import signal

FIXTURE = Path(__file__).resolve().parents[1] / "fixtures" / "thirdparty_effect"
MODEL = {"num": [2.0], "den": [1.0, 0.8, 4.0]}


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    return install_fixture(FIXTURE, tmp_path_factory.mktemp("site"))


def _record(path):
    dt, n = 0.05, 3000
    rng = np.random.default_rng(11)
    u = signal.lfilter([0.3], [1, -0.7], rng.standard_normal(n))
    v = u + 0.5 * u**3
    sysd = signal.cont2discrete(signal.tf2ss(MODEL["num"], MODEL["den"]), dt, method="zoh")
    _, y, _ = signal.dlsim(sysd, v)
    y = y[:, 0] + 0.01 * np.std(y) * rng.standard_normal(n)
    t = np.arange(n) * dt
    with open(path, "w") as f:
        f.write("# intersample: zoh\nt,u,y\n")
        f.writelines(f"{a:.10g},{b:.12g},{c:.12g}\n" for a, b, c in zip(t, u, y, strict=True))
    return str(path)


def test_plugin_effect_is_found_and_fitted(installed, tmp_path):
    path = _record(tmp_path / "d.csv")
    proc = morbench_subprocess(installed, "diagnose", path, "--model", json.dumps(MODEL),
                               "--add", "input_cubic", "--json")
    assert proc.returncode == 0, proc.stderr
    r = json.loads(proc.stdout)
    best = r["candidates"][0]
    assert best["kind"] == "input_cubic" and best["significant"]
    assert best["params"]["c3"] == pytest.approx(0.5, rel=0.05)
    eff = {e["kind"]: e["params"] for e in r["model"]["effects"]}
    assert eff["input_cubic"]["c3"] == pytest.approx(0.5, rel=0.05)


def test_without_the_package_the_kind_is_unknown(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "morbench.cli", "diagnose", _record(
        tmp_path / "d.csv"), "--model", json.dumps(MODEL), "--add", "input_cubic"],
        capture_output=True, text=True, check=False)
    assert proc.returncode == 2
    assert "unknown effect kind" in proc.stderr
