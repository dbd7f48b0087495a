"""Bad requests found in a user's review: one line on stderr, exit 2, inputs untouched."""

import hashlib
import shutil
from pathlib import Path

import pytest
from clirun import refused, run

import morbench

DEMOS = Path(morbench.__file__).resolve().parents[1] / "cases" / "demos"
DATA = DEMOS / "f18_actuator.csv"
MODEL = DEMOS / "f18_actuator.model.json"



def digest(p):
    return hashlib.sha256(Path(p).read_bytes()).hexdigest()


def test_save_never_replaces_an_input_or_an_existing_file(capsys, tmp_path):
    data, model = tmp_path / "d.csv", tmp_path / "m.json"
    shutil.copy(DATA, data)
    shutil.copy(MODEL, model)
    before = digest(data), digest(model)
    refused(capsys, "diagnose", data, "--model", model, "--add", "lag", "--save", data,
            fragment="inputs")
    refused(capsys, "diagnose", data, "--model", model, "--add", "lag", "--save", model,
            fragment="inputs")
    refused(capsys, "diagnose", data, "--model", model, "--add", "lag", "--save", tmp_path,
            fragment="folder")
    assert (digest(data), digest(model)) == before
    out = tmp_path / "after.json"
    out.write_text("{}")
    refused(capsys, "diagnose", data, "--model", model, "--add", "lag", "--save", out,
            fragment="--force")
    code, _, _ = run(capsys, "diagnose", data, "--model", model, "--add", "lag", "--save", out,
                     "--force", "--json")
    assert code == 0 and '"effects"' in out.read_text()


@pytest.mark.parametrize("spec, fragment", [
    ('{"num":[1],"den":[1,1],"efects":[]}', "'efects'"),
    ('{"num":[1],"den":[1,1],"effects":[{"kind":"lag","params":{"pole":4},"x":1}]}', "'x'"),
    ('{"num":[1],"den":[1,-1]}', "stable model"),
])
def test_compare_refuses_misspelled_and_unstable_models(capsys, spec, fragment):
    refused(capsys, "compare", DATA, "--model", spec, fragment=fragment)


@pytest.mark.parametrize("spec, fragment", [
    ('{"num":[1,2,3,4],"den":[1,2]}', "improper"),
    ('{"num":[1],"den":[1,2],"delay":0.5}', "'delay'"),
])
def test_score_refuses_improper_and_misspelled_models(capsys, spec, fragment):
    refused(capsys, "score", "--case", "H3", "--model", spec, fragment=fragment)


@pytest.mark.parametrize("option, fragment", [
    ("seed=x", "seed must be an integer"), ("seed=1.5", "seed must be an integer"),
    ("seed=-1", "seed must be an integer"), ("output_nsr=nan", "output_nsr"),
    ("fs=x", "fs must be a number"), ("n_samples=1.5", "n_samples must be an integer"),
    ("=3", "has no name"),
])
def test_reducer_options_are_checked(capsys, option, fragment):
    refused(capsys, "run", "--case", "H3", "--reducer", "awls", "--band", "default", "-o",
            option, fragment=fragment)


@pytest.mark.parametrize("args, fragment", [
    (["--seeds", "0"], "no valid seed"), (["--seeds", "5:2"], "no valid seed"),
    (["--nsr", "-5"], "percentages"), (["--nsr", "nan"], "percentages"),
])
def test_sweep_refuses_empty_or_invalid_selections(capsys, args, fragment):
    refused(capsys, "sweep", "--case", "H3", "--reducer", "bt", *args, fragment=fragment)


def test_sweep_checks_its_output_path_first(capsys, tmp_path):
    refused(capsys, "sweep", "--case", "H3", "--reducer", "bt", "--out", tmp_path,
            fragment="folder")
    refused(capsys, "sweep", "--case", "H3", "--reducer", "bt", "--out",
            tmp_path / "missing" / "x.csv", fragment="does not exist")
    assert not (tmp_path / "missing").exists()


def test_add_with_an_out_of_range_value(capsys):
    refused(capsys, "diagnose", DATA, "--model", MODEL, "--add", "lag=pole:-4", fragment="> 0")


def test_negative_band_edge_is_named(capsys):
    refused(capsys, "score", "--case", "H3", "--model", "published:BR", "--band", "-1:10",
            fragment="0 < w1 < w2")


def test_python_api_takes_paths():
    d = morbench.diagnose(str(DATA), str(MODEL))
    assert d["candidates"][0]["kind"] == "lag"
    assert morbench.compare(str(DATA), str(MODEL)).summary["ser_db"] > 10


@pytest.mark.parametrize("bands, fragment", [("0.001:0.01", "holds no frequency"),
                                             ("x", "W1:W2")])
def test_compare_bands_outside_the_data(capsys, bands, fragment):
    refused(capsys, "compare", DATA, "--model", MODEL, f"--bands={bands}", fragment=fragment)
