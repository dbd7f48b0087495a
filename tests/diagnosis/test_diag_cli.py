import json

from morbench.diagnosis.diagnose import demo_dir

DEMO = str(demo_dir() / "f18_actuator.csv")
MODEL = str(demo_dir() / "f18_actuator.model.json")


def test_compare_json_and_plots(cli, tmp_path):
    code, out, err = cli(["compare", DEMO, "--model", MODEL, "--json", "--plot", str(tmp_path)])
    assert code == 0, err
    r = json.loads(out)
    keys = {"ser_db", "fit_percent", "bands", "windows", "whiteness", "independence", "x0"}
    assert keys <= set(r)
    assert len(list(tmp_path.glob("*.png"))) == 5


def test_diagnose_add_save_loop(cli, tmp_path):
    out_json = tmp_path / "m.json"
    code, out, err = cli(["diagnose", DEMO, "--model", MODEL, "--add", "lag", "--save",
                          str(out_json), "--json"])
    assert code == 0, err
    r = json.loads(out)
    assert r["candidates"][0]["kind"] == "lag"
    assert r["after"]["ser_db"] > r["baseline"]["ser_db"] + 6
    assert any(row["band"] == "overall" for row in r["before_after"])
    code, out, err = cli(["compare", DEMO, "--model", str(out_json), "--json"])
    assert code == 0, err
    assert abs(json.loads(out)["ser_db"] - r["after"]["ser_db"]) < 0.01


def test_diagnose_default_demo(cli):
    code, out, err = cli(["diagnose", "--json"])
    assert code == 0, err
    assert json.loads(out)["candidates"][0]["kind"] == "lag"


def test_bad_requests_exit_2_one_line(cli, tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("t,u,y\n0,1\n")
    cases = [
        ["compare", str(tmp_path / "none.csv"), "--model", MODEL],
        ["compare", str(bad), "--model", MODEL],
        ["compare", DEMO, "--model", '{"num": [1]}'],
        ["compare", DEMO, "--model", "{not json"],
        ["compare", DEMO, "--model", MODEL, "--bands", "5:1"],
        ["diagnose", DEMO, "--model", MODEL, "--add", "warp"],
        ["diagnose", DEMO, "--model", MODEL, "--add", "cubic_stiffness"],
        ["diagnose", DEMO],
        ["diagnose", DEMO, "--model", MODEL, "--save", str(tmp_path / "x.json")],
        ["compare", DEMO, "--model", MODEL, "--dt", "0.1"],
    ]
    for argv in cases:
        code, out, err = cli(argv)
        assert code == 2, (argv, out, err)
        assert err.count("\n") == 1 and err.startswith("morbench"), (argv, err)
