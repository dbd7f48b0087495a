"""The edges at the CLI boundary: sweep sizes refused above a limit the user can
raise, file-system failures as one line with nothing half-written, and every unexpected
exception one line (exit 2) instead of a traceback."""

from __future__ import annotations

import os
import stat
import time
from pathlib import Path

import numpy as np
import pytest
from clirun import refused, run

from morbench import cli
from morbench.core.errors import MorbenchError
from morbench.core.paths import atomic_output, atomic_write_text
from morbench.reduction.sweep import check_sweep_size


def test_a_billion_seeds_is_refused_at_once_with_the_limit_to_raise(capsys):
    t0 = time.perf_counter()
    err = refused(capsys, "sweep", "--case", "H3", "--reducer", "bt", "--seeds", "1000000000",
                  "--quiet", fragment="1,000,000,000 runs")
    # beyond the ceiling of --max-runs (morbench.core.limits) the limit cannot be raised that far
    assert "ask for fewer (at most 1,000,000 runs in one command)" in err
    assert time.perf_counter() - t0 < 5  # no list of a billion seeds was built
    refused(capsys, "sweep", "--case", "H3", "--reducer", "bt", "--seeds", "5:1000000000",
            "--nsr", "0,1", "--quiet", fragment="1,999,999,990 runs")
    refused(capsys, "sweep", "--study", "shen-ch2", "--runs", "100000", "--quiet",
            fragment="1,500,000 runs (100,000 runs per level x 5 noise levels x 3 methods)")


def test_the_user_raises_the_limit(capsys):
    refused(capsys, "sweep", "--case", "H3", "--reducer", "bt", "--seeds", "3",
            "--max-runs", "2", "--quiet", fragment="raise the limit with --max-runs 3")
    code, out, err = run(capsys, "sweep", "--case", "H3", "--reducer", "bt", "--seeds", "3",
                         "--max-runs", "3", "--workers", "1", "--quiet", "--json")
    assert code == 0, err
    refused(capsys, "sweep", "--case", "H3", "--reducer", "bt", "--max-runs", "0",
            fragment="--max-runs")


def test_check_sweep_size_counts_without_building():
    assert check_sweep_size({"a": 3, "b": 4}) == 12
    assert check_sweep_size({"seeds": 10**12}, max_runs=10**12) == 10**12
    with pytest.raises(MorbenchError, match="24 runs .*--max-runs 24"):
        check_sweep_size({"a": 3, "b": 8}, max_runs=23)


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="no /dev/full on this system")
def test_sweep_out_to_a_full_device_is_one_line(capsys):
    refused(capsys, "sweep", "--case", "H3", "--reducer", "bt", "--seeds", "2", "--out",
            "/dev/full", "--force", "--workers", "1", "--quiet",
            fragment="--out /dev/full: cannot write it (No space left on device)")
    assert stat.S_ISCHR(os.stat("/dev/full").st_mode)  # the device is still a device


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="no /proc on this system")
def test_results_into_proc_is_one_line(capsys):
    refused(capsys, "results", "--out", "/proc/x", "--no-readme", "--no-figures", "--quiet",
            fragment="/proc/x")


def test_atomic_output_leaves_nothing_half_written(tmp_path):
    target = tmp_path / "table.csv"
    target.write_text("old\n")
    os.chmod(target, 0o640)
    with pytest.raises(RuntimeError), atomic_output(target) as tmp:
        tmp.write_text("half")
        raise RuntimeError("the writer failed")
    assert target.read_text() == "old\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["table.csv"]  # no .part left
    atomic_write_text(target, "new\n")
    assert target.read_text() == "new\n"
    assert stat.S_IMODE(target.stat().st_mode) == 0o640  # the replaced file's mode is kept
    with pytest.raises(MorbenchError, match="cannot write it"):
        atomic_write_text(tmp_path / "missing" / "x.txt", "x")


@pytest.mark.parametrize("exc, fragment", [
    (OverflowError("(34, 'Numerical result out of range')"), "numerical failure (OverflowError"),
    (np.linalg.LinAlgError("SVD did not converge"), "numerical failure (LinAlgError"),
    (ValueError("array must not contain infs or NaNs"), "non-finite numbers appeared"),
    (FileNotFoundError(2, "No such file or directory", "/nowhere/x"), "/nowhere/x"),
    (OSError(28, "No space left on device"), "No space left on device"),
    (MemoryError(), "out of memory"),
    (KeyError("oops"), "internal error (KeyError"),
])
def test_any_exception_reaching_main_is_one_line(capsys, monkeypatch, exc, fragment):
    def boom(args):
        raise exc

    monkeypatch.setattr(cli, "_cmd_cases", boom)
    monkeypatch.delenv("MORBENCH_DEBUG", raising=False)
    refused(capsys, "cases", fragment=fragment)


def test_morbench_debug_shows_the_traceback(capsys, monkeypatch):
    def boom(args):
        raise OverflowError("x")

    monkeypatch.setattr(cli, "_cmd_cases", boom)
    monkeypatch.setenv("MORBENCH_DEBUG", "1")
    with pytest.raises(OverflowError):
        cli.main(["cases"])


def test_lapack_lines_do_not_reach_stdout(tmp_path, capfd):
    # t steps of 1e9 s and y near 1e299: LAPACK's DLASCL prints "illegal value" lines on file
    # descriptor 1 before numpy raises; the refusal must still be one line and no stdout
    rng = np.random.default_rng(1)
    n = 300
    t, u = np.arange(n) * 1e9, rng.standard_normal(n)
    y = (np.convolve(np.r_[u, 0.0], np.exp(-np.arange(20) / 5.0))[:n]
         + 0.01 * rng.standard_normal(n)) * 1e299
    path = tmp_path / "huge.csv"
    path.write_text("t,u,y\n" + "\n".join(f"{a!r},{b!r},{c!r}" for a, b, c in
                                         zip(t.tolist(), u.tolist(), y.tolist(), strict=True)))
    capfd.readouterr()
    code = cli.main(["fit", str(path), "--order", "1"])
    out, err = capfd.readouterr()
    assert code == 2 and out == "", out
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err, err


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="no /dev/full on this system")
def test_diagnose_save_to_a_full_device_is_one_line(capsys, tmp_path):
    demo = Path(__file__).resolve().parents[1] / "cases" / "demos"
    refused(capsys, "diagnose", demo / "f18_delay.csv", "--model", demo / "f18_delay.model.json",
            "--add", "delay", "--save", "/dev/full", "--force",
            fragment="--save /dev/full: cannot write it (No space left on device)")
    assert stat.S_ISCHR(os.stat("/dev/full").st_mode)
