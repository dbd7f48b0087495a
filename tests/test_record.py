"""``morbench.Record`` and its time rule; the CSV's ``# intersample:`` line."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import morbench
from morbench.core.errors import MorbenchError, MorbenchWarning
from morbench.core.record import Record, sample_interval
from morbench.diagnosis.data import load_csv

FS, T = 750, 30.0
N = int(FS * T)


def _t() -> np.ndarray:
    return np.arange(N) / FS


def _printed(t: np.ndarray, fmt: str = "%.10g") -> np.ndarray:
    return np.array([float(fmt % v) for v in t])


def test_a_750_hz_record_printed_with_10_digits_reads_dt_1_over_750():
    """1/750 has no finite decimal: printed by %.10g, the steps past 10 s differ from each
    other by 1e-8 s (7.5e-6 of the step); read silently, dt = 1/750 to 1e-12 s."""
    tp = _printed(_t())
    assert np.ptp(np.diff(tp)) > 5e-9  # the printed steps are not equal
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        dt = sample_interval(tp)
    assert abs(dt - 1 / FS) < 1e-12
    rec = Record(np.sin(tp), np.cos(tp), t=tp)
    assert abs(rec.dt - 1 / FS) < 1e-12 and np.max(np.abs(rec.t - _t())) < 1e-8


def test_steps_jittering_by_1e_4_are_read_with_a_warning_naming_the_jitter():
    rng = np.random.default_rng(23)
    tj = _t() + rng.uniform(-0.5, 0.5, N) * 1e-4 / FS
    with pytest.warns(MorbenchWarning, match=r"jitters by up to (9\.\de-05|0\.0001) of the sample "
                                             r"interval \(at sample \d+"):
        dt = sample_interval(tj)
    assert abs(dt - 1 / FS) < 1e-9


@pytest.mark.parametrize("kind", ["irregular", "dropped"])
def test_an_irregular_step_or_a_dropped_sample_is_refused_naming_the_sample(kind):
    t = _t()
    if kind == "irregular":
        t[5000:] += 0.01 / FS  # one step 1 % long
        frag = r"after sample 4999 \(t = 6\.665333333\) is .* 1 % off the median step"
    else:
        t = np.delete(t, 7000)
        frag = r"after sample 6999 .* \(a dropped sample: the step is 2 steps\)"
    with pytest.raises(MorbenchError, match=frag) as e:
        sample_interval(t)
    msg = str(e.value)
    assert "\n" not in msg and "--dt" in msg and "largest deviation" in msg


def test_dt_is_the_way_out_and_wins_over_t():
    t = np.delete(_t(), 7000)
    rec = Record(np.sin(t), np.cos(t), t=t, dt=1 / FS)
    assert rec.dt == 1 / FS and rec.t[0] == 0.0


def test_the_record_carries_holds_names_units_and_experiments():
    t = np.arange(100) * 0.1
    u = np.column_stack([np.sin(t), np.cos(t)])
    r = morbench.Record(u, np.sin(2 * t), dt=0.1, intersample=("zoh", "FOH"),
                        input_names=("de", "da"), input_units=("rad", "rad"),
                        output_names="q", output_units="rad/s")
    assert (r.ninputs, r.noutputs, r.intersample, r.hold) == (2, 1, ("zoh", "foh"), "auto")
    assert r.output_names == ("q",) and r.input_units == ("rad", "rad")
    assert r.with_hold("foh").hold == "foh"
    r2 = Record(u[:50], np.sin(2 * t[:50]), dt=0.1, input_names=("de", "da"),
                output_names="q")
    both = Record.merge(r, r2)
    assert both.nexperiments == 2 and both.experiment(1).n == 50
    with pytest.raises(MorbenchError, match="intersample 'bogus'"):
        Record(u, u, dt=0.1, intersample="bogus")
    with pytest.raises(MorbenchError, match="2 input"):
        Record(u, u, dt=0.1, intersample=("zoh",))
    with pytest.raises(MorbenchError, match="give t .* or dt"):
        Record(u, u)


def _csv(tmp_path, header_lines):
    t = np.arange(200) * 0.02
    body = "\n".join(f"{a:.10g},{b:.10g},{c:.10g}" for a, b, c in zip(t, np.sin(t), np.cos(t),
                                                                         strict=True))
    p = tmp_path / "d.csv"
    p.write_text("\n".join(header_lines) + "\nt,u,y\n" + body + "\n")
    return p


def test_the_hold_line_drops_its_comment(tmp_path):
    assert load_csv(_csv(tmp_path, ["# intersample: foh  # a comment"])).intersample == "foh"
    assert load_csv(_csv(tmp_path, ["#InterSample = zoh"])).intersample == "zoh"


@pytest.mark.parametrize("lines,frag", [
    (["# inter-sample: foh"], r"line 1: '# inter-sample:' is not read .* write it "
                              r"'# intersample: zoh\|foh\|auto'"),
    (["# intersample: foh", "# intersample: zoh"], r"gives '# intersample:' 2 times "
                                                   r"\(lines 1, 2\); keep one"),
    (["# intersample: fohh"], r"line 1: intersample 'fohh': choose zoh"),
])
def test_a_misspelled_or_repeated_hold_line_is_refused_in_one_line(tmp_path, lines, frag):
    with pytest.raises(MorbenchError, match=frag) as e:
        load_csv(_csv(tmp_path, lines))
    assert "\n" not in str(e.value)


def test_the_csv_reader_takes_a_printed_750_hz_time_column(tmp_path):
    t = _t()[:12000]  # 16 s: past 10 s, where %.10g rounds the steps
    p = tmp_path / "r.csv"
    p.write_text("t,u,y\n" + "\n".join(f"{a:.10g},{np.sin(a):.10g},{np.cos(a):.10g}"
                                      for a in t) + "\n")
    d = load_csv(p)
    assert abs(d.dt - 1 / FS) < 1e-12
    assert isinstance(d.to_record(), Record)
