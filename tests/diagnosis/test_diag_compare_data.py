import math

import numpy as np
import pytest

from morbench.core.errors import MorbenchError
from morbench.diagnosis import compare, from_arrays, load_csv, load_model, model_from_spec
from morbench.diagnosis.effects import parse_add

SPEC = {"num": [-1.5358, -0.2435], "den": [1, 0.5095, 0.3579]}


def _data(n=1000, noise=0.0, seed=1, spec=SPEC, x0=None):
    rng = np.random.default_rng(seed)
    u = rng.standard_normal(n)
    m = model_from_spec(spec)
    y, Ob = m.simulate(u, 0.05)
    y = y[:, 0] + (Ob @ np.asarray(x0) if x0 is not None else 0)
    y = y + noise * np.std(y) * rng.standard_normal(n)
    return from_arrays(u, y, dt=0.05), u, y


def test_exact_model_recovers_x0_and_scores_inf_like():
    d, _, _ = _data(x0=[0.3, -0.2])
    r = compare(d, SPEC)
    assert r["x0"] == pytest.approx([0.3, -0.2], abs=1e-8)
    assert r["ser_db"] > 150
    assert r["fit_percent"] > 99.99


def test_compare_fields_and_noise():
    d, _, _ = _data(noise=0.05)
    r = compare(d, SPEC, windows=3).summary
    for k in ("ser_db", "fit_percent", "bands", "windows", "whiteness", "independence", "x0"):
        assert k in r
    assert len(r["windows"]) == 3
    assert 20 < r["ser_db"] < 32
    assert r["whiteness"]["white"] and r["independence"]["independent"]
    assert all(set(b) >= {"band", "ser_db", "failing"} for b in r["bands"])


def test_wrong_model_fails_bands():
    d, _, _ = _data(noise=0.02)
    r = compare(d, {"num": [-1.5358, -0.2435], "den": [1, 0.5095, 0.3579],
                    "effects": [{"kind": "delay", "params": {"tau": 0.3}}]})
    assert any(b["failing"] for b in r["bands"])
    assert not r["whiteness"]["white"]


def test_input_not_modified_and_bands_option():
    d, u, y = _data(noise=0.01)
    u0, y0 = u.copy(), y.copy()
    r = compare(d, SPEC, bands="0.1:1,1:10")
    assert [b["band"] for b in r["bands"]] == [[0.1, 1.0], [1.0, 10.0]]
    assert np.array_equal(u, u0) and np.array_equal(y, y0)


def test_csv_roundtrip_and_bad_files(tmp_path):
    d, u, y = _data(n=200)
    p = tmp_path / "d.csv"
    np.savetxt(p, np.column_stack([d.t, u, y]), delimiter=",", header="t,u,y", comments="")
    assert load_csv(p).n == 200
    q = tmp_path / "nodt.csv"
    np.savetxt(q, np.column_stack([u, y]), delimiter=",", header="u,y", comments="")
    with pytest.raises(MorbenchError, match="--dt"):
        load_csv(q)
    assert math.isclose(load_csv(q, dt=0.1).dt, 0.1)
    bad = tmp_path / "nan.csv"
    bad.write_text("t,u,y\n" + "".join(f"{k},1,{'nan' if k == 70 else k}\n" for k in range(100)))
    with pytest.raises(MorbenchError, match="NaN"):
        load_csv(bad)
    nonuni = tmp_path / "nonuni.csv"
    nonuni.write_text("t,u,y\n" + "".join(f"{k + (0.5 if k == 50 else 0)},{k % 3},1\n"
                                          for k in range(100)))
    with pytest.raises(MorbenchError, match="uniform"):
        load_csv(nonuni)
    short = tmp_path / "short.csv"
    short.write_text("t,u,y\n0,1,2\n1,2,3\n")
    with pytest.raises(MorbenchError, match="at least"):
        load_csv(short)
    with pytest.raises(MorbenchError, match="does not exist"):
        load_csv(tmp_path / "missing.csv")


def test_bad_specs():
    for spec, msg in [({"num": [1]}, "den"),
                      ({**SPEC, "effects": [{"kind": "warp"}]}, "unknown effect"),
                      ({**SPEC, "effects": [{"kind": "delay", "params": {"tau": -1}}]}, ">= 0"),
                      ({**SPEC, "effects": [{"kind": "cubic_stiffness", "params": {"k3": 1}}]},
                       "second-order mechanical")]:
        with pytest.raises(MorbenchError, match=msg):
            model_from_spec(spec)
    with pytest.raises(MorbenchError):
        parse_add("lag=pole")
    assert parse_add("lag=pole:3") == ("lag", {"pole": 3.0})


def test_case_model_and_saved_spec_roundtrip(tmp_path):
    m = load_model("H2:published:BR")
    assert m.order == 3
    spec = {**SPEC, "effects": [{"kind": "lag", "params": {"pole": 4.0}}]}
    p = tmp_path / "m.json"
    import json

    p.write_text(json.dumps(spec))
    assert load_model(str(p)).to_spec() == model_from_spec(spec).to_spec()


def test_every_octave_band_gets_its_own_noise_floor():
    # bands narrower than the default Welch resolution once borrowed the nearest bin, so the
    # lowest two octaves reported the same floor; now each is resolved with longer segments
    from morbench.diagnosis import compare, load_demo

    data, model, _ = load_demo("f18_actuator")
    bands = compare(data, model).summary["bands"]
    floors = [b["noise_ceiling_db"] for b in bands if b["noise_ceiling_db"] is not None]
    assert len(floors) == len(bands)
    assert len(set(round(f, 9) for f in floors)) == len(floors)
