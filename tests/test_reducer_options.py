"""Reducer ``-o`` options are declared, checked before a run, and listed."""

import inspect

import numpy as np
import pytest
from clirun import refused

import morbench
from morbench.core.errors import MorbenchError
from morbench.core.plugins import Option, available, check_options, get_reducer
from morbench.reduction import cases

BUILT_IN = sorted(available())


@pytest.mark.parametrize("name", BUILT_IN)
def test_every_reducer_declares_its_keyword_options(name):
    r = get_reducer(name)
    assert r.option_names == tuple(sorted(r.option_spec))
    sig = inspect.signature(type(r).reduce)
    keywords = {p.name for p in sig.parameters.values()
                if p.kind is p.KEYWORD_ONLY and p.name not in ("band", "case")}
    assert keywords <= set(r.option_spec), keywords - set(r.option_spec)


@pytest.mark.parametrize("kind, kw, value, expect", [
    ("int", {"lo": 1}, 2.0, 2),
    ("int", {"lo": 1}, 3, 3),
    ("float", {"lo": 0, "lo_strict": True}, 2, 2.0),
    ("bool", {}, False, False),
    ("str", {"choices": ("a", "b")}, "b", "b"),
    ("int", {"nullable": True}, None, None),
    ("int", {"lo": 1}, np.int64(50), 50),
    ("float", {}, np.float32(0.5), 0.5),
    ("bool", {}, np.False_, False),
])
def test_option_accepts_and_coerces(kind, kw, value, expect):
    got = Option(kind, **kw).check("x", value)
    assert got == expect and type(got) is type(expect)


@pytest.mark.parametrize("kind, kw, value, match", [
    ("int", {"lo": 1}, 2.7, "option x must be an integer >= 1, got 2.7"),
    ("int", {"lo": 1}, True, "an integer"),
    ("int", {"lo": 1}, "abc", "an integer >= 1, got 'abc'"),
    ("int", {"lo": 1, "hi": 10}, 11, "<= 10"),
    ("float", {"lo": 0, "lo_strict": True}, -1.0, "a number > 0"),
    ("float", {}, float("nan"), "a number"),
    ("bool", {}, "maybe", "true or false"),
    ("str", {"choices": ("a", "b")}, "c", "one of 'a', 'b'"),
    ("int", {}, None, "an integer"),
])
def test_option_refuses_with_the_name_and_what_to_give(kind, kw, value, match):
    with pytest.raises(MorbenchError, match=match):
        Option(kind, **kw).check("x", value)


def test_check_options_lists_the_known_ones_and_leaves_the_input_alone():
    opts = {"records": 3.0}
    assert check_options(get_reducer("mffm"), opts) == {"records": 3}
    assert opts == {"records": 3.0}
    with pytest.raises(MorbenchError, match=r"takes no option\(s\) fb; its options: .*records"):
        check_options(get_reducer("mffm"), {"fb": 1})


def test_the_api_checks_options_before_reducing():
    h3 = cases.get("H3")
    with pytest.raises(MorbenchError, match="option stable must be true or false"):
        morbench.reduce(h3.plant, 3, "awls", case=h3, stable="maybe")


def test_memory_guards():
    h3 = cases.get("H3")
    mffm = get_reducer("mffm")
    with pytest.raises(MorbenchError, match="multisine needs .* record periods .* to settle"):
        mffm.reduce(h3.plant, 3, band=morbench.core.bands.parse_band("1e4:1e6"), case=h3)
    with pytest.raises(MorbenchError, match="above the record's Nyquist frequency"):
        mffm.reduce(h3.plant, 3, band=h3.band(), case=h3, wb=1e9)
    with pytest.raises(MorbenchError, match="option n_samples must be an integer > 3 and <= "):
        morbench.reduce(h3.plant, 3, "awls", case=h3, n_samples=10**8)
    with pytest.raises(MorbenchError, match="option n_points must be an integer >= 2 and <= "):
        morbench.reduce(h3.plant, 3, "aaa", case=h3, band="default", n_points=10**8)


@pytest.mark.parametrize("args, match", [
    (["--reducer", "mffm", "-o", "records=2.7"], "option records must be an integer"),
    (["--reducer", "mffm", "-o", "iterations=abc"], "option iterations must be an integer"),
    (["--reducer", "aaa", "-o", "rtol=-1"], "option rtol must be a number > 0"),
    (["--reducer", "aaa", "-o", "feedthrough=foo"], "option feedthrough must be true or false"),
    (["--reducer", "awls", "-o", "exact_weights=abc"], "option exact_weights must be true or"),
    (["--reducer", "awls", "-o", "fb=0.4"], "its options: discretization"),
])
def test_cli_refuses_bad_option_values_in_one_line(capsys, args, match):
    err = refused(capsys, "run", "--case", "H3", *args, fragment=match)
    assert match in err.strip().splitlines()[0]


def test_pooled_mffm_records_are_capped():
    h3 = cases.get("H3")
    with pytest.raises(MorbenchError, match="records of .* samples exceed"):
        get_reducer("mffm").reduce(h3.plant, 3, band=h3.band(), case=h3, records=1000,
                                   n_samples=1_000_000)


def test_oracle_start_options_are_checked():
    h3 = cases.get("H3")
    oracle = get_reducer("oracle")
    with pytest.raises(MorbenchError, match="starts must be a reducer name or a list"):
        oracle.reduce(h3.plant, 3, band=h3.band(), case=h3, starts=5)
    with pytest.raises(MorbenchError, match="init_models must be a python-control system"):
        oracle.reduce(h3.plant, 3, band=h3.band(), case=h3, init_models=5)
    one = oracle.reduce(h3.plant, 3, band=h3.band(), case=h3, starts="bt", n_random=0,
                        published=False)
    assert [r["start"] for r in one.info["starts"]] == ["bt"]  # a name, not its letters
