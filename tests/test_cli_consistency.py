"""The same request is handled the same way by every command (found by a UX review).

Output files are never replaced without --force, unavailable reducers are refused up front,
messages name the option as typed, usage errors point to the command's own --help, every
option has a help line, repeated values are refused, and ``reducers`` lists each one's -o options.
"""

import argparse
import hashlib
import json
from pathlib import Path

import pytest
from clirun import refused, run

import morbench.cli as cli
import morbench.reduction.sweep as sweep_mod
from morbench.cli import build_parser
from morbench.core.limits import available_cores
from morbench.core.plugins import ReducerBase, get_reducer, is_available

DEMOS = Path(cli.__file__).resolve().parents[1] / "cases" / "demos"
DATA = DEMOS / "f18_actuator.csv"
SWEEP = ["sweep", "--case", "H3", "--reducer", "bt", "--seeds", "1", "--quiet", "--workers", "1"]



def digest(p):
    return hashlib.sha256(Path(p).read_bytes()).hexdigest()


# --- 1. output files: refuse to replace one without --force ---------------------------------
def test_sweep_out_refuses_an_existing_file_without_force(capsys, tmp_path):
    out = tmp_path / "sweep.csv"
    out.write_text("precious\n")
    refused(capsys, *SWEEP, "--out", out, fragment="--force")
    assert out.read_text() == "precious\n"
    code, stdout, err = run(capsys, *SWEEP, "--out", out, "--force")
    assert code == 0, err
    assert out.read_text().startswith("case,model,")
    assert f"wrote {out}" in stdout


def test_sweep_out_to_a_new_file_needs_no_force(capsys, tmp_path):
    out = tmp_path / "new.csv"
    code, _, err = run(capsys, *SWEEP, "--out", out)
    assert code == 0, err
    assert out.read_text().startswith("case,model,")


def test_sweep_force_without_out_is_refused(capsys):
    refused(capsys, *SWEEP, "--force", fragment="--force applies only with --out")


def test_results_out_refuses_a_file_and_a_missing_parent(capsys, tmp_path):
    f = tmp_path / "results.txt"
    f.write_text("keep")
    before = digest(f)
    refused(capsys, "results", "--out", f, "--no-figures", "--no-readme", fragment="is a file")
    assert digest(f) == before
    refused(capsys, "results", "--out", tmp_path / "a" / "b", "--no-readme",
            fragment="does not exist")
    assert not (tmp_path / "a").exists()


def test_results_passes_its_executor_options(capsys, monkeypatch, tmp_path):
    import morbench.report.results as report

    seen = {}

    def fake_write_results(out, **kw):
        seen.update(kw, out=out)
        return []

    monkeypatch.setattr(report, "write_results", fake_write_results)
    cores = available_cores()  # --workers above the cores is refused (morbench.core.limits)
    code, _, err = run(capsys, "results", "--out", tmp_path, "--workers", cores, "--no-readme",
                       "--quiet")
    assert code == 0, err
    assert (seen["workers"], seen["dask"], seen["quiet"], seen["readme"]) == (cores, None, True,
                                                                              None)
    assert Path(seen["out"]) == tmp_path  # an existing folder is regenerated, as before


# --- 2. unavailable reducers are refused up front; failed rows are no reference -------------
class _Unavailable(ReducerBase):
    name = "fake-missing"
    description = "needs a package that is not installed"
    available = False
    unavailable_reason = "fakepkg is not installed: pip install fakepkg"


def _with_fake(monkeypatch, fake):
    from morbench.reduction import sweep

    real = cli.get_reducer
    for mod in (cli, sweep):  # `run` loads reducers in the CLI, `sweep` in morbench.reduction.sweep
        monkeypatch.setattr(mod, "get_reducer", lambda n: fake if n == fake.name else real(n))


@pytest.mark.parametrize("command", [
    ["sweep", "--case", "H3", "--seeds", "2", "--quiet", "--reducer"],
    ["sweep", "--case", "H3", "--seeds", "2", "--quiet", "--reducer", "bt,"],  # in a list
    ["run", "--case", "H3", "--reducer"],
])
def test_unavailable_reducer_is_refused_before_any_work(capsys, monkeypatch, command):
    _with_fake(monkeypatch, _Unavailable())
    argv = command[:-1] + [command[-1] + "fake-missing"] if command[-1].endswith(",") \
        else command + ["fake-missing"]
    err = refused(capsys, *argv, fragment="reducer 'fake-missing' is unavailable")
    assert "pip install fakepkg" in err


@pytest.mark.skipif(is_available(get_reducer("irka")), reason="pyMOR is installed")
def test_sweep_refuses_irka_without_pymor(capsys):
    refused(capsys, "sweep", "--case", "H3", "--reducer", "irka", "--seeds", "2", "--quiet",
            fragment="pip install 'morbench[peers]'")


def test_failed_deterministic_row_is_not_called_a_reference(monkeypatch):
    def failed_rows(case, reducer, bands, options):
        return [{"case": case.name, "model": reducer, "note": "failed: boom"}]

    monkeypatch.setattr(sweep_mod, "computed_rows", failed_rows)
    row = sweep_mod._reduction_task(("H3", None, "bt", (0.1, 10.0, "default"), 0.0, 0))
    assert row["note"] == "failed: boom"

    monkeypatch.setattr(sweep_mod, "computed_rows",
                        lambda case, reducer, bands, options: [{"note": ""}])
    row = sweep_mod._reduction_task(("H3", None, "bt", (0.1, 10.0, "default"), 0.0, 0))
    assert "(reference)" in row["note"]


# --- 4. messages name the option as typed ---------------------------------------------------
@pytest.mark.parametrize("args, fragment", [
    (["--runs", "0"], "--runs must be at least 2"),
    (["--runs", "1"], "--runs must be at least 2"),
    (["--seed", "-1"], "--seed must be >= 0"),
])
def test_study_messages_name_the_cli_option(capsys, args, fragment):
    err = refused(capsys, "sweep", "--study", "shen-ch2", *args, fragment=fragment)
    assert "n_runs" not in err


@pytest.mark.parametrize("args, fragment, internal", [
    (["--order", "0"], "--order must be >= 1", "order must"),
    (["--order", "2", "--wb", "-1"], "--wb must be a positive", "wb must"),
    (["--order", "2", "--wb", "nan"], "--wb must be a positive", "wb must"),
    (["--order", "2", "--fb", "0"], "--fb must be a positive", "fb must"),
    (["--order", "2", "--M", "-3"], "--M must be >= 0", "M must"),
    (["--order", "2", "--num-degree", "5"], "--num-degree must be between 0 and --order",
     "num_degree"),
    (["--order", "2", "--num-degree", "-1"], "--num-degree must be between", "num_degree"),
])
def test_fit_messages_name_the_cli_option(capsys, args, fragment, internal):
    err = refused(capsys, "fit", DATA, *args, fragment=fragment)
    assert f"error: {internal}" not in err


# --- 5. usage errors point to the command's own help ----------------------------------------
@pytest.mark.parametrize("argv, helpline", [
    (["run", "--bogus"], "see morbench run --help"),
    (["sweep", "--case", "H3", "--bogus", "1"], "see morbench sweep --help"),
    (["reducers", "extra"], "see morbench reducers --help"),
    (["diagnose", "--bogus"], "see morbench diagnose --help"),
    (["--bogus"], "see morbench --help"),
    (["nosuchcommand"], "see morbench --help"),
    (["score", "--model", "published:BR"], "see morbench score --help"),
])
def test_usage_errors_name_the_commands_help(capsys, argv, helpline):
    err = refused(capsys, *argv, fragment=helpline)
    assert "unrecognized" in err or "invalid choice" in err or "required" in err


# --- 6. every option has a help line --------------------------------------------------------
def _commands():
    p = build_parser()
    sub = next(a for a in p._actions if isinstance(a, argparse._SubParsersAction))
    return sub.choices


OWN = ["cases", "score", "run", "reducers", "fit", "sweep", "results"]


@pytest.mark.parametrize("name", OWN)
def test_every_option_has_help(name):
    missing = [a.option_strings[0] for a in _commands()[name]._actions
               if a.option_strings and not (a.help or "").strip()]
    assert missing == [], f"morbench {name}: {missing} have no help"


def test_every_command_explains_json():
    commands = _commands()
    assert set(OWN) <= set(commands)
    for name, p in commands.items():
        (json_action,) = [a for a in p._actions if a.dest == "json"]
        assert "JSON" in json_action.help, name


def test_help_texts_show(capsys):
    for argv in (["score", "--help"], ["sweep", "--help"]):
        code, out, _ = run(capsys, *argv)
        assert code == 0
        assert "--json" in out and "print the result as JSON" in out
    code, out, _ = run(capsys, "score", "--help")
    assert "case name" in out


# --- 7. a value listed twice is refused -----------------------------------------------------
@pytest.mark.parametrize("args, fragment", [
    (["--reducer", "bt", "--seeds", "1,1"], "--seeds lists 1 more than once"),
    (["--reducer", "bt", "--seeds", "0,2,0"], "--seeds lists 0 more than once"),
    (["--reducer", "bt,bt", "--seeds", "1"], "--reducer lists bt more than once"),
    (["--reducer", "bt", "--seeds", "1", "--nsr", "5,5.0"], "--nsr lists 5 more than once"),
])
def test_sweep_refuses_repeated_values(capsys, args, fragment):
    refused(capsys, "sweep", "--case", "H3", *args, fragment=fragment)


def test_sweep_distinct_seeds_still_count(capsys):
    code, out, err = run(capsys, "sweep", "--case", "H3", "--reducer", "bt", "--seeds", "3,1",
                         "--json", "--quiet", "--workers", "1")
    assert code == 0, err
    assert json.loads(out)[0]["runs"] == 2


# --- 8. reducers lists the -o options of each -----------------------------------------------
class _WithOptions:  # a plugin object declaring its options directly
    name = "fake-opts"
    description = "takes two options"
    needs = "plant"
    option_names = ("alpha", "beta")

    def reduce(self, plant, order, *, band=None, case=None, **options):  # pragma: no cover
        raise NotImplementedError


class _NoOptions:  # a plain plugin object without the attribute (third-party style)
    name = "fake-plain"
    description = "predates option_names"
    needs = "plant"

    def reduce(self, plant, order, *, band=None, case=None, **options):  # pragma: no cover
        raise NotImplementedError


def _fake_registry(monkeypatch):
    fakes = {"fake-opts": _WithOptions(), "fake-plain": _NoOptions()}
    monkeypatch.setattr(cli, "available", lambda: dict.fromkeys(fakes))
    monkeypatch.setattr(cli, "get_reducer", lambda n: fakes[n])


def test_reducers_json_lists_options(capsys, monkeypatch):
    _fake_registry(monkeypatch)
    code, out, err = run(capsys, "reducers", "--json")
    assert code == 0, err
    rows = {r["name"]: r for r in json.loads(out)}
    assert rows["fake-opts"]["options"] == ["alpha", "beta"]
    assert rows["fake-plain"]["options"] == []


def test_reducers_text_lists_options(capsys, monkeypatch):
    _fake_registry(monkeypatch)
    code, out, err = run(capsys, "reducers")
    assert code == 0, err
    assert "-o options: alpha, beta" in out
    assert "-o options: none" in out


def test_real_reducers_report_their_options(capsys):
    code, out, err = run(capsys, "reducers", "--json")
    assert code == 0, err
    rows = json.loads(out)
    assert rows and all(isinstance(r["options"], list) for r in rows)
    for r in rows:
        if "reason" not in r or r["available"]:
            declared = getattr(get_reducer(r["name"]), "option_names", ())
            assert r["options"] == list(declared)
