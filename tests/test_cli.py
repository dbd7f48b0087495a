import json

import pytest
from clirun import morbench_subprocess, run

SCORE_FIELDS = {"case", "model", "band", "ser_f_db", "ser_t_db", "hinf_error", "stable"}
RUN_FIELDS = {
    "case",
    "reducer",
    "order",
    "band",
    "band_name",
    "ser_f_db",
    "ser_t_db",
    "hinf_error",
    "hankel_bound",
    "stable",
    "time_s",
    "num",
    "den",
}


def test_cases_json(capsys):
    code, out, _ = run(capsys, "cases", "--json")
    assert code == 0
    data = json.loads(out)
    assert [c["name"] for c in data if c.get("kind") != "matrix"] == [
        "H1", "H2", "H3", "H4", "H5", "H6"]
    assert [c["name"] for c in data if c.get("kind") == "matrix"] == [
        "building", "pde", "cdplayer", "heat", "iss", "beam", "mna1", "mna5"]
    h1 = data[0]
    assert set(h1["bands"]) == {"low", "high", "full"} and h1["default_band"] == "low"
    assert {m["eq"] for m in h1["published"]} == {"3.4", "3.5", "3.6", "3.7", "3.8"}
    assert h1["awls"]["low"]["M"] == 80


def test_score_published_model(capsys):
    code, out, _ = run(
        capsys, "score", "--case", "H2", "--model", "published:BR", "--band", "0.01:1000", "--json"
    )
    assert code == 0
    row = json.loads(out)
    assert SCORE_FIELDS <= set(row)
    assert row["band"] == [0.01, 1000.0]
    assert row["ser_f_db"] == pytest.approx(15.92, abs=0.01)


def test_score_inline_json_and_file(capsys, tmp_path):
    spec = '{"num": [1], "den": [1, 1]}'
    code, out, _ = run(capsys, "score", "--case", "H3", "--model", spec, "--json")
    assert code == 0 and json.loads(out)["band_name"] == "default"
    f = tmp_path / "m.json"
    f.write_text(spec)
    code, out, _ = run(
        capsys, "score", "--case", "H3", "--model", str(f), "--band", "full", "--json"
    )
    assert code == 0 and json.loads(out)["band_name"] == "full"
    code, out, _ = run(capsys, "score", "--case", "H5", "--model", "published:BR:printed", "--json")
    assert code == 0 and json.loads(out)["dc_gain_error"] > 5


def test_identical_model_scores_null_ser_in_json(capsys):
    from morbench.core.systems import coefficients
    from morbench.reduction import cases

    num, den = coefficients(cases.get("H3").plant)
    spec = json.dumps({"num": num.tolist(), "den": den.tolist()})
    code, out, _ = run(capsys, "score", "--case", "H3", "--model", spec, "--json")
    row = json.loads(out)  # strict JSON: no Infinity
    assert code == 0 and row["ser_f_db"] is None and row["ser_t_db"] is None
    assert row["hinf_error"] == pytest.approx(0.0, abs=1e-9)


def test_run_rows(capsys):
    code, out, _ = run(capsys, "run", "--case", "H3", "--reducer", "bt-matchdc", "--band",
                       "default", "--json")
    assert code == 0
    rows = json.loads(out)
    assert len(rows) == 1 and RUN_FIELDS <= set(rows[0])
    assert {"seed", "options", "settings", "versions"} <= set(rows[0])
    assert "control" in rows[0]["versions"]
    code, out, _ = run(capsys, "run", "--case", "H3", "--reducer", "bt-matchdc", "--json")
    assert [r["band_name"] for r in json.loads(out)] == ["default", "full"]  # every band
    assert rows[0]["order"] == 3 and rows[0]["stable"] is True
    code, out, _ = run(
        capsys, "run", "--case", "H1", "--reducer", "bt", "--band", "all", "--order", "2", "--json"
    )
    rows = json.loads(out)
    assert [r["band_name"] for r in rows] == ["low", "high", "full"]
    assert all(r["order"] == 2 for r in rows)


def test_text_output(capsys):
    code, out, _ = run(capsys, "run", "--case", "H4", "--reducer", "bt")
    assert code == 0 and "SER_f" in out
    code, out, _ = run(capsys, "reducers")
    assert code == 0 and "bt-matchdc" in out


@pytest.mark.parametrize(
    "argv, fragment",
    [
        (["score", "--case", "H9", "--model", "published:BR"], "unknown case 'H9'"),
        (["score", "--case", "H2", "--model", "published:XX"], "no published model 'XX'"),
        (["score", "--case", "H2", "--model", "published:BR", "--band", "1:0.1"], "0 < w1 < w2"),
        (["score", "--case", "H2", "--model", "published:BR", "--band", "a:b"], "malformed band"),
        (["score", "--case", "H2", "--model", "published:BR", "--band", "mid"], "no band 'mid'"),
        (["score", "--case", "H2", "--model", '{"num": [1], '], "not valid JSON"),
        (["score", "--case", "H2", "--model", '{"num": [1]}'], "needs 'den'"),
        (["score", "--case", "H2", "--model", "missing.json"], "neither"),
        (["run", "--case", "H3", "--reducer", "nope"], "unknown reducer 'nope'"),
        (["run", "--case", "H3", "--reducer", "bt", "--order", "6"], "between 1 and 5"),
        (["run", "--case", "H3", "--reducer", "bt", "--order", "0"], "between 1 and 5"),
        (["run", "--case", "H3", "--reducer", "bt", "-o", "x=1"], "takes no option"),
        (["score", "--case", "H2"], "required"),
        (["frobnicate"], "invalid choice"),
    ],
)
def test_bad_requests_exit_2_with_one_line(capsys, argv, fragment):
    code, out, err = run(capsys, *argv)
    assert code == 2
    assert out == ""
    assert len(err.strip().splitlines()) == 1
    assert fragment in err


def test_bad_model_file_contents(capsys, tmp_path):
    f = tmp_path / "bad.json"
    f.write_text("")
    code, _, err = run(capsys, "score", "--case", "H2", "--model", str(f))
    assert code == 2 and "not valid JSON" in err


def test_console_script_prints_no_traceback():
    proc = morbench_subprocess(None, "run", "--case", "H3", "--reducer", "bt", "--order", "9")
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert proc.stderr.strip().splitlines() == [
        "morbench: error: --order must be between 1 and 5 for case H3, got 9"
    ]
