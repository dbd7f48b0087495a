"""What a new user hit running the loop as commands (docs/new-user-loop.md): each fix with
its test.  Records by ``scipy.signal.lsim`` (FOH), not by morbench."""

import json
import os
from pathlib import Path

import numpy as np
import pytest
from clirun import refused
from scipy import signal

DT, N = 0.05, 600


def _xy(seed):
    rng = np.random.default_rng(seed)
    t = np.arange(N) * DT
    u = signal.lfilter([0.3], [1, -0.7], rng.standard_normal(N))
    y = signal.lsim(([2.0], [1.0, 0.8, 4.0]), u, t)[1] + 0.2  # a hidden output offset
    return t, u, y + 0.01 * np.std(y) * rng.standard_normal(N)


def _write(path, cols, with_t):
    t, u, y = cols
    head, rows = ("t,u,y", zip(t, u, y, strict=True)) if with_t else ("u,y", zip(u, y,
                                                                                strict=True))
    path.write_text(head + "\n" + "\n".join(",".join(f"{v:.12g}" for v in r) for r in rows))
    return str(path)


MODEL = json.dumps({"num": [2.0], "den": [1.0, 0.8, 4.0]})


def test_validate_with_its_own_time_column_beside_dt(cli, tmp_path):
    """Estimation ``u,y`` (so ``--dt``), validation ``t,u,y``: was refused ("the data has a
    time column and --dt was given"), now the validation keeps its own time column."""
    est = _write(tmp_path / "est.csv", _xy(1), with_t=False)
    val = _write(tmp_path / "val.csv", _xy(2), with_t=True)
    code, out, err = cli(["diagnose", est, "--dt", str(DT), "--model", MODEL, "--iterate",
                          "--max-steps", "1", "--validate", val, "--json"])
    assert code == 0, err
    r = json.loads(out)
    assert r["validation"]["n_samples"] == N
    assert r["start"]["validation"]["ser_db"] is not None
    assert all("validation" in s for s in r["steps"])


def test_validate_at_another_interval_is_refused(cli, capsys, tmp_path):
    est = _write(tmp_path / "est.csv", _xy(1), with_t=False)
    t, u, y = _xy(2)
    val = _write(tmp_path / "val.csv", (2 * t, u, y), with_t=True)
    refused(capsys, "diagnose", est, "--dt", DT, "--model", MODEL, "--iterate", "--validate",
            val, fragment="sampling interval")


def _unwritable_folder() -> Path:
    p = Path("/proc")  # a virtual file system: no new files, even for root
    if not p.is_dir() or os.access(p / "self", os.F_OK) is False:
        pytest.skip("no /proc on this system")
    try:
        (p / "morbench-probe").write_text("")
    except OSError:
        return p
    pytest.skip("/proc takes files here")


@pytest.mark.parametrize("extra", [["--iterate"], ["--add", "offset"]])
def test_save_into_an_unwritable_folder_is_refused_before_fitting(capsys, tmp_path, extra,
                                                                     monkeypatch):
    folder = _unwritable_folder()
    est = _write(tmp_path / "est.csv", _xy(1), with_t=False)
    import sys

    def no_fit(*a, **k):  # the refusal comes before any fit
        raise AssertionError("fitted before refusing --save")

    for name in ("rank", "refit"):  # the diagnosis modules that fit (oefit.fit)
        monkeypatch.setattr(sys.modules[f"morbench.diagnosis.{name}"], "fit", no_fit)
    refused(capsys, "diagnose", est, "--dt", DT, "--model", MODEL, *extra, "--save",
            folder / "m.json", fragment=f"--save {folder / 'm.json'}: cannot write into")
