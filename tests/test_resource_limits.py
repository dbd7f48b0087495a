"""The requests that grew past 4 GB before anything refused them are refused first, with the
limits of :mod:`morbench.core.limits` (the same numbers and words for ``sweep``, ``identify``, the
case files and ``results``).

The five probes run in one fresh process under an address-space limit (``RLIMIT_AS``, 3 GB:
a regression fails with "out of memory" instead of taking the machine), each CLI call traced
by ``tracemalloc``: exit 2, one line naming the limit, and under 300 MB allocated by the call.
No timing is asserted (a generous subprocess timeout only); the driver reports the seconds.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

import morbench
from morbench.core.errors import MorbenchError, MorbenchWarning
from morbench.core.limits import (
    DEFAULT_MAX_RUNS,
    MAX_CASE_SAMPLES,
    MAX_RUNS_CEILING,
    check_max_runs,
    check_run_count,
    worker_count,
)

BASE = Path(morbench.__file__).resolve().parents[1] / "cases" / "ident" / "shen24-x0zero.toml"
ADDRESS_SPACE = 3 << 30
MB = 1 << 20

DRIVER = r"""
import contextlib, io, json, sys, time, tracemalloc
from morbench.cli import main
out = {}
for name, argv in json.loads(sys.argv[1]).items():
    err = io.StringIO()
    tracemalloc.start()
    t0 = time.perf_counter()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()) as so:
        code = main(argv)
    sec = time.perf_counter() - t0
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    out[name] = dict(code=code, err=err.getvalue(), out=so.getvalue(), peak=peak, seconds=sec)
print(json.dumps(out))
"""


def _case(tmp_path: Path, name: str, section: str, key: str, value: int) -> Path:
    text = BASE.read_text(encoding="utf-8")
    raw = tomllib.loads(text)
    assert key in raw[section]
    new = re.sub(rf"(?m)^{key} = .*$", f"{key} = {value}", text, count=1)
    path = tmp_path / f"{name}.toml"
    path.write_text(new.replace('name = "shen24-x0zero"', f'name = "{name}"'))
    return path


def _limit_as() -> None:  # pragma: no cover - runs in the child
    import resource

    resource.setrlimit(resource.RLIMIT_AS, (ADDRESS_SPACE, ADDRESS_SPACE))


@pytest.fixture(scope="module")
def probes(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("limits")
    argvs = {
        "identify runs = 1e9 in the case": [
            "identify", "--case", str(_case(tmp, "runs-huge", "monte_carlo", "runs", 10**9)),
            "--identifier", "ls"],
        "identify --runs 1e9": ["identify", "--case", "shen24-x0zero", "--identifier", "ls",
                                "--runs", "1000000000"],
        "a case of 1e10 samples": [
            "identify", "--case",
            str(_case(tmp, "samples-huge", "sampling", "n_samples", 10**10)),
            "--identifier", "ls", "--runs", "2"],
        "sweep --seeds 1e9 --max-runs 2e9": [
            "sweep", "--case", "H3", "--reducer", "bt", "--seeds", "1000000000",
            "--max-runs", "2000000000", "--quiet"],
        "results --workers 10000": ["results", "--workers", "10000", "--out", str(tmp / "r")],
    }
    env = dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", MPLBACKEND="Agg")
    proc = subprocess.run([sys.executable, "-c", DRIVER, json.dumps(argvs)],
                          capture_output=True, text=True, timeout=300, env=env,
                          preexec_fn=_limit_as, check=False)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return json.loads(proc.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("name, fragment", [
    ("identify runs = 1e9 in the case", "monte_carlo.runs must be a whole number >= 2 and <= "
                                        "1,000,000"),
    ("identify --runs 1e9", "(1,000,000,000 runs per level x 5 noise levels"),
    ("a case of 1e10 samples", "sampling.n_samples must be a whole number >= 16 and <= "
                               "1,000,000"),
    ("sweep --seeds 1e9 --max-runs 2e9", "--max-runs 2,000,000,000 is above the ceiling of "
                                         "1,000,000 runs"),
    ("results --workers 10000", "--workers 10000 is more than the"),
])
def test_a_runaway_request_is_refused_before_it_allocates(probes, name, fragment):
    p = probes[name]
    assert p["code"] == 2, p
    assert p["out"] == ""
    lines = p["err"].strip().splitlines()
    assert len(lines) == 1 and fragment in lines[0], p["err"]
    assert "Traceback" not in p["err"] and "internal error" not in p["err"]
    assert p["peak"] < 300 * MB, f"{name}: {p['peak'] / MB:.0f} MB allocated"


def test_the_limits_are_counted_not_built():
    assert check_run_count({"runs": 10, "levels": 5}) == 50
    with pytest.raises(MorbenchError, match=r"above the limit of 20,000; ask for fewer, or "
                                            r"raise the limit with --max-runs 25000"):
        check_run_count({"runs": 5000, "levels": 5})
    with pytest.raises(MorbenchError, match=r"at most 1,000,000 runs in one command"):
        check_run_count({"runs": 10**9, "levels": 5, "identifiers": 11}, 10**6)
    assert check_max_runs(None) == DEFAULT_MAX_RUNS
    assert check_max_runs(MAX_RUNS_CEILING) == MAX_RUNS_CEILING
    for bad in (0, MAX_RUNS_CEILING + 1, 2.5, True):
        with pytest.raises(MorbenchError, match="--max-runs"):
            check_max_runs(bad)
    assert MAX_CASE_SAMPLES >= 10**5  # the built-in cases have at most 1024 samples


def test_workers_above_the_cores_are_capped_in_the_api():
    from morbench.core.limits import available_cores

    cores = available_cores()
    assert worker_count(None) == cores
    with pytest.warns(MorbenchWarning, match=f"using {cores}"):
        assert worker_count(cores + 10) == cores
    with pytest.raises(MorbenchError, match="at least 1"):
        worker_count(0)
