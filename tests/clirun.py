"""Run the CLI in-process for tests: ``run`` returns (code, stdout, stderr); ``refused``
asserts the refusal contract (exit 2, nothing on stdout, one line on stderr, no traceback)."""

from morbench.cli import main


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def refused(capsys, *argv, fragment=""):
    code, out, err = run(capsys, *argv)
    assert code == 2, err
    assert out == ""
    assert len(err.strip().splitlines()) == 1, err
    assert "Traceback" not in err
    assert fragment in err, err
    return err


def install_fixture(package_dir, target):
    """pip-install a fixture package (a third-party plugin) into ``target``; return the
    environment that finds it (PYTHONPATH), or fail the test with pip's message."""
    import os
    import subprocess
    import sys

    import pytest

    proc = subprocess.run(
        [sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--no-build-isolation",
         "--target", str(target), str(package_dir)],
        capture_output=True, text=True, check=False,
    )
    if proc.returncode != 0:
        pytest.fail(f"could not install the fixture package: {proc.stderr[-2000:]}")
    return dict(os.environ, PYTHONPATH=str(target) + os.pathsep + os.environ.get("PYTHONPATH", ""))


def morbench_subprocess(env, *args, timeout=None):
    """``python -m morbench.cli ARGS`` in a fresh process (a CompletedProcess); ``env`` None
    is this process' environment."""
    import subprocess
    import sys

    return subprocess.run([sys.executable, "-m", "morbench.cli", *[str(a) for a in args]],
                          capture_output=True, text=True, check=False, env=env, timeout=timeout)
