"""One ``--model`` loader (morbench.reduction.modelspec) for ``score``, ``compare`` and
``diagnose``."""

import json
from pathlib import Path

import numpy as np
import pytest
from clirun import refused, run

import morbench
from morbench.core.errors import MorbenchError
from morbench.core.systems import coefficients
from morbench.diagnosis import load_model
from morbench.reduction import cases
from morbench.reduction.modelspec import resolve_model

DEMOS = Path(morbench.__file__).resolve().parents[1] / "cases" / "demos"
DATA = DEMOS / "f18_actuator.csv"



def same(a, b):
    (na, da), (nb, db) = coefficients(a), coefficients(b)
    return np.allclose(np.trim_zeros(na, "f"), np.trim_zeros(nb, "f")) and np.allclose(da, db)


# --- the loader itself ----------------------------------------------------------------------
def test_every_form_resolves(tmp_path):
    h5 = cases.get("H5")
    assert same(resolve_model("published:BR", default_case="H5").system, h5.model("BR").system)
    assert same(resolve_model("published:BR:printed", default_case=h5).system,
                h5.model("BR").printed_system)
    assert same(resolve_model("H5:published:BR:printed").system, h5.model("BR").printed_system)
    src = resolve_model("H5:published:BR")
    assert src.eq == h5.model("BR").eq and src.label == "H5:published:BR"
    assert resolve_model('{"num": [1], "den": [1, 1]}').spec == {"num": [1], "den": [1, 1]}
    f = tmp_path / "m.json"
    f.write_text(json.dumps({"model": {"num": [2], "den": [1, 3]}, "verdict": "x"}))
    src = resolve_model(str(f))
    assert src.spec == {"num": [2], "den": [1, 3]} and src.path == f


@pytest.mark.parametrize("text, default, fragment", [
    ("published:BR", None, "write CASE:published:BR"),
    ("published:BR:typo", "H2", "only qualifier is ':printed'"),
    ("H2:published:BR:x:y", None, "only qualifier"),
    ("H9:published:BR", None, "unknown case 'H9'"),
    ("H2:published:XX", None, "no published model 'XX'"),
    ("nope.json", None, "neither"),
    ("nope.json", "H2", "published:NAME or CASE:published:NAME"),
    ("", None, "give a model"),
    ("{bad", None, "not valid JSON"),
])
def test_refusals_are_one_line(text, default, fragment):
    with pytest.raises(MorbenchError) as e:
        resolve_model(text, default_case=default)
    assert fragment in str(e.value) and "\n" not in str(e.value)


def test_folder_is_named(tmp_path):
    with pytest.raises(MorbenchError, match="is a folder"):
        resolve_model(str(tmp_path))


# --- score takes the diagnosis forms ----------------------------------------------------------
def test_score_takes_case_qualified_published_models(capsys):
    code, out, err = run(capsys, "score", "--case", "H5", "--model", "H5:published:BR:printed",
                         "--json")
    assert code == 0, err
    assert json.loads(out)["dc_gain_error"] > 5
    code, a, _ = run(capsys, "score", "--case", "H2", "--model", "H2:published:BR", "--json")
    code2, b, _ = run(capsys, "score", "--case", "H2", "--model", "published:BR", "--json")
    assert code == code2 == 0
    assert json.loads(a)["ser_f_db"] == json.loads(b)["ser_f_db"]


def test_score_reads_a_saved_diagnose_output(capsys, tmp_path):
    f = tmp_path / "diag.json"
    f.write_text(json.dumps({"model": {"num": [1], "den": [1, 1]}, "added": []}))
    code, out, err = run(capsys, "score", "--case", "H3", "--model", f, "--json")
    assert code == 0, err
    assert json.loads(out)["model"] == str(f)


def test_score_refusals(capsys, tmp_path):
    refused(capsys, "score", "--case", "H2", "--model", "published:BR:x", fragment=":printed")
    refused(capsys, "score", "--case", "H2", "--model", "missing.json", fragment="neither")
    refused(capsys, "score", "--case", "H2", "--model", tmp_path, fragment="is a folder")


# --- compare/diagnose take the score forms ----------------------------------------------------
def test_diagnosis_loader_takes_printed_models():
    m = load_model("H5:published:BR:printed")
    assert same(m.linear_system(), cases.get("H5").model("BR").printed_system)
    assert not same(m.linear_system(), cases.get("H5").model("BR").system)


def test_compare_names_the_fix_for_a_caseless_published_model(capsys):
    refused(capsys, "compare", DATA, "--model", "published:BR",
            fragment="write CASE:published:BR")
    refused(capsys, "compare", DATA, "--model", "nope.json", fragment="neither")


def test_score_names_the_fix_for_a_model_with_effects(capsys, tmp_path):
    import json


    p = tmp_path / "after.json"
    p.write_text(json.dumps({"num": [1.0], "den": [1.0, 1.0],
                             "effects": [{"kind": "lag", "params": {"pole": 4.0}}]}))
    err = refused(capsys, "score", "--case", "H3", "--model", p, fragment="has effects (lag)")
    assert "morbench compare" in err
