"""oracle (reducers/oracle.py): the band-limited optimum dominates every row in its band."""

import control as ct
import numpy as np
import pytest
from floor import SER_FLOOR_DB, ser_not_worse
from morbench_reducers.ffpade import FFPade
from morbench_reducers.oracle import DEFAULT_STARTS, Oracle

import morbench
from morbench.core.errors import MorbenchError
from morbench.core.floors import clamp_ser
from morbench.core.plugins import get_reducer
from morbench.core.score import ser_f
from morbench.core.systems import is_stable

OR = Oracle()
RUNS = [
    ("H1", "low"),
    ("H1", "high"),
    ("H2", "low"),
    ("H2", "high"),
    ("H3", None),
    ("H4", None),
    ("H5", None),
    ("H6", None),
]


@pytest.fixture(scope="module")
def oracle_runs():
    out = {}
    for name, band in RUNS:
        c = morbench.cases.get(name)
        b = c.band(band)
        out[(name, b.name)] = (
            c,
            b,
            OR.reduce(c.plant, c.order, band=b, case=c, starts=DEFAULT_STARTS),
        )
    return out


@pytest.mark.parametrize("run", RUNS, ids=[f"{n}-{b or 'default'}" for n, b in RUNS])
def test_oracle_dominates_every_row(oracle_runs, run):
    name, band = run
    c = morbench.cases.get(name)
    c, b, m = oracle_runs[(name, c.band(band).name)]
    best = ser_f(c.plant, m, b)
    assert is_stable(m) and m.info["stable"]
    rows = {f"published:{k}": p.system for k, p in c.published.items()}
    for r in ("bt", "bt-matchdc"):
        rows[r] = get_reducer(r).reduce(c.plant, c.order)
    rows["ffpade"] = FFPade().reduce(c.plant, c.order, band=b, case=c)
    for k, sys in rows.items():
        assert ser_not_worse(best, ser_f(c.plant, sys, b)), k
    # timefit (and every start) as scored inside the run
    starts = {r["start"]: r for r in m.info["starts"]}
    assert set(DEFAULT_STARTS) | {f"published:{k}" for k in c.published} <= set(starts)
    assert all(starts[s]["ok"] for s in DEFAULT_STARTS)
    for s in starts.values():
        if s["ok"] and s["start_model_ser_f_db"] == s["start_model_ser_f_db"]:
            assert ser_not_worse(best, s["start_model_ser_f_db"]), s["start"]


def test_info_counts_and_time(oracle_runs):
    for c, b, m in oracle_runs.values():
        info = m.info
        assert info["n_starts"] == 4 + len(c.published) + 12
        assert info["time_s"] > 0 and info["converged"]
        assert clamp_ser(info["ser_f_db"]) == pytest.approx(clamp_ser(ser_f(c.plant, m, b)))
    assert "reference, not a competitor" in OR.description
    assert OR.uses_band


def test_init_models_and_failing_starts_are_recorded():
    c = morbench.cases.get("H6")
    extra = ct.tf([1.0, -100.0], [1.0, 1.0, 50.0])
    m = OR.reduce(
        c.plant,
        2,
        band=c.band(),
        starts=["bt", "timefit"],
        init_models=[extra],
        n_random=2,
        published=False,
    )
    starts = {r["start"]: r for r in m.info["starts"]}
    assert starts["init_models[0]"]["ok"]
    assert not starts["timefit"]["ok"] and "horizon" in starts["timefit"]["note"]
    assert m.info["n_starts"] == 4


def test_errors():
    c = morbench.cases.get("H3")
    with pytest.raises(MorbenchError, match="unstable"):
        OR.reduce(ct.tf([1.0], [1.0, -1.0, 2.0, 1.0]), 2, band=(0.1, 10.0))
    with pytest.raises(MorbenchError, match="order"):
        OR.reduce(c.plant, 7, case=c)
    with pytest.raises(MorbenchError, match="num_degree"):
        OR.reduce(c.plant, 3, case=c, num_degree=5)
    with pytest.raises(MorbenchError, match="n_random"):
        OR.reduce(c.plant, 3, case=c, n_random=-1)
    with pytest.raises(MorbenchError, match="init_models"):
        OR.reduce(c.plant, 3, case=c, starts=[], init_models=["bt"])
    with pytest.raises(MorbenchError, match="no usable start"):
        OR.reduce(c.plant, 3, case=c, starts=[], n_random=0, published=False)
    with pytest.raises(MorbenchError, match="takes no option"):
        OR.reduce(c.plant, 3, case=c, nrandom=3)


def test_a_start_outside_the_pole_bounds_is_kept_as_given():
    # H3's poles lie far below [1e4, 1e6] rad/s, outside the search bounds [1e-3 w1, 1e3 w2]:
    # the bounded optimum from aaa's start falls short of aaa's own model (179.8 dB against
    # aaa's, which is at the rounding floor), so the oracle must return that start as given,
    # never a worse model.  Both SERs are above 250 dB (299 and 308 dB here, other digits on
    # another BLAS): the models are compared, not the noise.
    from morbench.core.bands import parse_band
    from morbench.core.score import frequency_grid, frequency_response

    h3 = morbench.cases.get("H3")
    b = parse_band("1e4:1e6")
    aaa = get_reducer("aaa").reduce(h3.plant, 3, band=b)
    o = get_reducer("oracle").reduce(h3.plant, 3, band=b, starts=("aaa",), n_random=0,
                                     published=False)
    assert o.info["best_start"] == "aaa (as given)"
    w = frequency_grid(b)
    g_aaa, g_o = frequency_response(aaa, w), frequency_response(o, w)
    assert np.max(np.abs(g_o - g_aaa)) <= 1e-10 * np.max(np.abs(g_aaa))  # measured 1e-15
    assert ser_not_worse(ser_f(h3.plant, o, b), ser_f(h3.plant, aaa, b))
    assert ser_f(h3.plant, aaa, b) > SER_FLOOR_DB  # so the first check is about the floor


def test_an_as_given_start_must_be_in_the_class_asked_for():
    s = ct.tf("s")
    plant = 6e12 * (s + 0.5) * (s + 0.7) / ((s + 1e4) * (s + 2e4) * (s + 3e4))
    start = 2e8 * (s + 0.5) * (s + 0.7) / ((s + 1e4) * (s + 2e4))  # degree-2 numerator
    o = get_reducer("oracle").reduce(plant, 2, band=morbench.core.bands.parse_band("0.1:1"),
                                     num_degree=0, init_models=[start], starts=(), n_random=2,
                                     published=False)
    num = o.num[0][0]
    assert len(np.trim_zeros(num, "f")) == 1  # a constant numerator, as asked
    assert not o.info["best_start"].endswith("(as given)")


def test_a_start_models_warning_names_the_start(monkeypatch):
    """A MorbenchWarning raised while a start model is built is re-raised naming that start (it
    is about the start, not the oracle's own model)."""
    import warnings

    from morbench_reducers import oracle as oracle_mod

    from morbench.core.errors import MorbenchWarning

    real = oracle_mod.reduce_with

    def noisy(name, *a, **k):
        warnings.warn("bt: something about this start", MorbenchWarning, stacklevel=2)
        return real(name, *a, **k)

    monkeypatch.setattr(oracle_mod, "reduce_with", noisy)
    c = morbench.cases.get("H6")
    with pytest.warns(MorbenchWarning, match=r"oracle: start model 'bt': bt: something"):
        OR.reduce(c.plant, 2, band=c.band(), starts=["bt"], n_random=0, published=False)
