"""On every shipped demo the hidden effect ranks first and adding it pays; clean flags nothing."""

import json

import pytest

from morbench.diagnosis import demo_names, diagnose, load_demo

NAMES = demo_names()


def test_at_least_five_demos_small():
    from morbench.diagnosis.diagnose import demo_dir

    assert len(NAMES) >= 5
    total = sum(p.stat().st_size for p in demo_dir().iterdir() if p.is_file())
    assert total < 2_000_000
    for n in NAMES:
        d, _, _ = load_demo(n)
        assert d.n <= 4000


@pytest.fixture(scope="module")
def results():
    out = {}
    for hold in ("zoh", "foh"):
        for n in NAMES:
            d, m, meta = load_demo(n, hold)
            assert d.intersample == hold
            add = [meta["hidden"]] if meta["hidden"] else None
            out[n, hold] = (meta, diagnose(d, m, add=add))
    return out


@pytest.mark.parametrize("hold", ["zoh", "foh"])
@pytest.mark.parametrize("name", [n for n in NAMES if n != "clean"])
def test_hidden_effect_ranked_first_and_pays(results, name, hold):
    meta, r = results[name, hold]
    assert r["intersample"]["chosen"] == hold
    top = r["candidates"][0]
    assert top["kind"] == meta["hidden"]
    assert top["significant"]
    assert r["verdict"].startswith(f"Best explanation: {meta['hidden']}")
    gain = r["after"]["ser_db"] - r["baseline"]["ser_db"]
    ceiling = r["after"]["noise_ceiling_db"]
    assert gain >= 6.0 or r["after"]["ser_db"] >= ceiling - 2.0
    assert r["model"]["effects"][0]["kind"] == meta["hidden"]
    for k, v in meta["truth"].items():
        got = r["model"]["effects"][0]["params"].get(k)
        if k == "input":
            continue  # the offset is estimated as an output bias (equivalent with free x0)
        assert got == pytest.approx(v, rel=0.1)
        if k == "tau":  # no half-sample bias under the declared hold
            assert abs(got - v) < r["data"]["dt"] / 4


@pytest.mark.parametrize("hold", ["zoh", "foh"])
def test_clean_flags_nothing(results, hold):
    _, r = results["clean", hold]
    assert not any(c.get("significant") for c in r["candidates"])
    assert r["verdict"].startswith("no missing effect detected")
    assert r["baseline"]["whiteness"]["white"]


def test_candidate_fields(results):
    _, r = results[NAMES[0], "zoh"]
    c = r["candidates"][0]
    for k in ("kind", "params", "uncertainty", "ser_db", "gain_db", "bands", "bic",
              "significant", "evidence"):
        assert k in c
    assert isinstance(c["evidence"], str) and len(c["evidence"]) > 10
    json.dumps(r, allow_nan=True)
