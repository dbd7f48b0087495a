"""UX-review regressions: static/zero models, flat outputs, the noise ceiling on short records,
the headline when linear dynamics are missing, warning wording, the CSV loader, help texts."""

import json
from pathlib import Path

import numpy as np
import pytest

from morbench.core.errors import MorbenchError
from morbench.diagnosis import compare, diagnose, from_arrays, load_csv, load_demo
from morbench.diagnosis.compare import CEILING_MIN_SAMPLES
from morbench.diagnosis.diagnose import add_warning, demo_dir

CLEAN = str(demo_dir() / "clean.csv")
CLEAN_MODEL = str(demo_dir() / "clean.model.json")
FIRST_ORDER = '{"num": [2.0], "den": [1.0, 1.0]}'  # DC gain of the clean demo, one pole short


def _one_error_line(code, err):
    assert code == 2, err
    assert err.count("\n") == 1 and err.startswith("morbench: error:"), err
    assert "Traceback" not in err


# --- 1. static gain and zero models ---------------------------------------------------------
@pytest.mark.parametrize("spec", ['{"num":[2],"den":[1]}', '{"num":[0],"den":[1,1]}',
                                  '{"num":[0],"den":[1]}'])
def test_static_and_zero_models_compare(cli, spec):
    code, out, err = cli(["compare", CLEAN, "--model", spec, "--json"])
    assert code == 0, err
    r = json.loads(out)
    assert r["model"].startswith("order 0")
    assert r["x0"] == []


def test_static_gain_is_simulated_as_k_times_u():
    data, _, _ = load_demo("clean")
    res = compare(data, {"num": [2.0], "den": [1.0]})
    assert np.allclose(res.yhat[:, 0], 2.0 * data.u[:, 0])
    res0 = compare(data, {"num": [0.0], "den": [1.0, 1.0]})
    assert np.allclose(res0.yhat, 0.0)
    lagged = compare(data, {"num": [2.0], "den": [1.0],
                            "effects": [{"kind": "lag", "params": {"pole": 2.0}}]})
    assert np.all(np.isfinite(lagged.yhat))
    assert not np.allclose(lagged.yhat[:, 0], 2.0 * data.u[:, 0])


def test_static_gain_model_diagnose(cli):
    code, out, err = cli(["diagnose", CLEAN, "--model", '{"num":[2],"den":[1]}', "--json"])
    assert code == 0, err
    r = json.loads(out)
    assert r["linear_refit"]["order_plus_one"]["ser_db"] > r["baseline"]["ser_db"]


# --- 2. zero or constant output ---------------------------------------------------------------
@pytest.mark.parametrize("level,word", [(0.0, "zero"), (3.0, "constant"), (1e-300, "constant"),
                                        ("tiny", "rescale")])
@pytest.mark.parametrize("cmd", ["compare", "diagnose"])
def test_flat_output_refused_in_one_line(cli, tmp_path, level, word, cmd):
    n = 200
    rng = np.random.default_rng(0)
    t = np.arange(n) * 0.05
    u = np.sin(t) + rng.standard_normal(n)
    y = 1e-300 * rng.standard_normal(n) if level == "tiny" else np.full(n, level)
    p = tmp_path / "flat.csv"
    p.write_text("t,u,y\n" + "".join(f"{a!r},{b!r},{c!r}\n" for a, b, c in
                                    zip(t.tolist(), u.tolist(), y.tolist(), strict=True)))
    code, out, err = cli([cmd, str(p), "--model", CLEAN_MODEL])
    _one_error_line(code, err)
    assert word in err
    if word != "rescale":
        assert "nothing to compare" in err


# --- 3. the noise ceiling on short records ---------------------------------------------------
@pytest.mark.parametrize("n", [200, 300, 1000])
def test_true_model_does_not_beat_the_ceiling_on_short_records(n):
    data, model, _ = load_demo("clean")
    s = compare(data.head(n), model).summary
    ceiling = s["noise_ceiling_db"]
    # the ceiling is withheld, or within a few dB of what the true model reaches
    assert ceiling is None or s["ser_db"] - ceiling < 3.0, (s["ser_db"], ceiling)
    if ceiling is not None:
        assert abs(s["ser_db"] - ceiling) < 3.0
        assert not s["failing_bands"]  # the true model fails nowhere


def test_ceiling_withheld_below_minimum_samples(cli, tmp_path):
    data, model, _ = load_demo("clean")
    n = CEILING_MIN_SAMPLES - 28
    s = compare(data.head(n), model).summary
    assert s["noise_ceiling_db"] is None
    assert s["noise_ceiling_note"] == f"not estimable from {n} samples (need >= 128)"
    assert all(b["noise_ceiling_db"] is None and not b["failing"] for b in s["bands"])
    p = tmp_path / "short.csv"
    lines = [ln for ln in open(CLEAN, encoding="utf-8").read().splitlines()
             if not ln.startswith("#")][: n + 1]
    p.write_text("\n".join(lines) + "\n")
    code, out, err = cli(["compare", str(p), "--model", CLEAN_MODEL])
    assert code == 0, err
    assert f"noise ceiling: not estimable from {n} samples (need >= 128)" in out
    code, out, err = cli(["compare", str(p), "--model", CLEAN_MODEL, "--json"])
    assert json.loads(out)["noise_ceiling_db"] is None


def test_ceiling_definition_is_reported():
    data, model, _ = load_demo("clean")
    s = compare(data, model).summary
    assert "noise ceiling" in s["noise_ceiling_definition"]
    assert abs(s["noise_ceiling_db"] - s["ser_db"]) < 1.5


# --- 4. headline when a model one order higher wins ------------------------------------------
def test_first_order_model_for_second_order_data_headline():
    data, _, _ = load_demo("clean")
    r = diagnose(data, FIRST_ORDER)
    up = r["linear_refit"]["order_plus_one"]
    assert r["linear_refit"]["same_order"]["bic"] - up["bic"] >= 10
    assert not any(c.get("significant") for c in r["candidates"])
    assert r["verdict"].startswith("missing linear dynamics: a model one order higher fits "
                                   "significantly better (BIC")
    assert "consistent with noise" not in r["verdict"]
    assert "order 2" in r["verdict"]


def test_right_model_headline_unchanged():
    data, model, _ = load_demo("clean")
    assert diagnose(data, model)["verdict"].startswith("no missing effect detected")


# --- 5. wording of a negative change ----------------------------------------------------------
def _fake(after_ser, after_bic, lin_ser=26.0, lin_bic=-1000.0):
    return {"after": {"significant": False, "ser_db": after_ser, "bic": after_bic},
            "added": ["delay"],
            "linear_refit": {"same_order": {"ser_db": lin_ser, "bic": lin_bic}}}


def test_add_warning_words_a_loss_as_worse():
    w = add_warning(_fake(8.22, 500.0))
    assert "made SER worse by 17.78 dB" in w
    assert "improved" not in w and "-17.78" not in w
    assert "improved SER by only 0.50 dB" in add_warning(_fake(26.5, -1005.0))
    assert "improved SER by 3.00 dB" in add_warning(_fake(29.0, -1100.0))


def test_add_that_hurts_warns_worse(cli):
    code, out, err = cli(["diagnose", CLEAN, "--model", CLEAN_MODEL, "--add", "delay=tau:100"])
    assert code == 0, err
    assert "made SER worse by" in err
    assert "by only -" not in err


# --- 6. the CSV loader -------------------------------------------------------------------------
def test_csv_with_byte_order_mark(tmp_path):
    p = tmp_path / "bom.csv"
    p.write_bytes(b"\xef\xbb\xbf" + open(CLEAN, "rb").read())
    d = load_csv(p)
    assert d.n == 3000 and d.input_names == ("u",)


def test_folder_is_called_a_folder(cli, tmp_path):
    with pytest.raises(MorbenchError, match="is a folder"):
        load_csv(tmp_path)
    code, out, err = cli(["fit", str(tmp_path), "--order", "2"])
    _one_error_line(code, err)
    assert "is a folder" in err and "does not exist" not in err


def test_too_few_samples_wording(cli, tmp_path):
    with pytest.raises(MorbenchError, match=r"only 1 sample; give at least 64 samples"):
        from_arrays([1.0], [2.0], dt=0.1)
    with pytest.raises(MorbenchError, match=r"only 2 samples;"):
        from_arrays([1.0, 2.0], [2.0, 3.0], dt=0.1)
    p = tmp_path / "one.csv"
    p.write_text("t,u,y\n0,1,2\n")
    for cmd in (["fit", str(p), "--order", "2"], ["compare", str(p), "--model", CLEAN_MODEL]):
        code, out, err = cli(cmd)
        _one_error_line(code, err)
        assert "only 1 sample;" in err
        assert "comparison" not in err  # shared by fit, compare and diagnose


# --- 7. help texts -------------------------------------------------------------------------------
def test_every_diagnosis_option_has_help():
    import argparse

    from morbench import cli as mcli
    from morbench.diagnosis.cli import register

    parser = mcli.build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    if "compare" not in sub.choices:
        register(sub)
    for name in ("compare", "diagnose"):
        for action in sub.choices[name]._actions:
            assert action.help, (name, action.dest)
    assert "time window" in sub.choices["diagnose"].format_help()


def test_plot_folder_needs_an_existing_parent(capsys, tmp_path):
    from morbench.cli import main

    demos = Path(__file__).resolve().parents[2] / "cases" / "demos"
    code = main(["compare", str(demos / "clean.csv"), "--model", str(demos / "clean.model.json"),
                 "--plot", str(tmp_path / "nodir" / "sub")])
    out, err = capsys.readouterr()
    assert code == 2 and "does not exist; create it first" in err
    assert not (tmp_path / "nodir").exists()
    code = main(["compare", str(demos / "clean.csv"), "--model", str(demos / "clean.model.json"),
                 "--plot", str(tmp_path / "figs")])
    capsys.readouterr()
    assert code == 0 and any((tmp_path / "figs").iterdir())
