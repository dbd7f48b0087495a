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
