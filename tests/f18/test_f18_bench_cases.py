"""The F-18 experiments as identification-benchmark cases (cases/ident/f18-*.toml): they load
with the printed truths, the unstable lateral truth only because the case says so, they run
through the harness with the identifiers that take several channels, and bad case files are
refused in one line (exit 2) through ``morbench identify``."""

import numpy as np
import pytest
from clirun import refused, run
from scipy import signal

from morbench.core.errors import MorbenchError
from morbench.identification import cases
from morbench.identification.experiment import Experiment
from morbench.identification.runner import run_case

BENCH = cases._folders()[0]


@pytest.mark.parametrize("name, p, m, n", [("f18-longitudinal", 2, 1, 2),
                                           ("f18-lateral-2i4o", 4, 2, 4),
                                           ("f18-lateral-2i3o", 3, 2, 4)])
def test_cases_hold_the_printed_truth(name, p, m, n, longitudinal, lateral):
    c = cases.get(name)
    f18, _ = longitudinal if m == 1 else lateral
    outs = f18.outputs[:p]
    assert (c.n_outputs, c.n_inputs, c.order) == (p, m, n)
    np.testing.assert_allclose(c.den, f18.published_den())
    np.testing.assert_allclose(np.array([[np.pad(b, (n - b.size, 0)) for b in row]
                                         for row in c.num]),
                               f18.published_num(outs), atol=1e-12)


def test_lateral_truth_is_unstable_and_simulated_like_lsim(lateral):
    # the record from the stored inputs equals scipy lsim of the printed B.2 (FOH) to 1e-9
    c = cases.get("f18-lateral-2i4o")
    assert np.max(np.roots(c.den).real) == pytest.approx(0.0086, abs=2e-4)
    e = Experiment(c)
    f18, df = lateral
    U = df[f18.inputs].to_numpy()
    for i, row in enumerate(c.num):
        yi = sum(signal.lsim((np.trim_zeros(row[j], "f"), c.den), U[:, j], e.t)[1]
                 for j in range(2))
        assert np.max(np.abs(e.y0[:, i] - yi)) < 1e-9 * np.max(np.abs(yi)) + 1e-12


def test_unstable_truth_needs_the_case_to_say_so():
    raw = cases.tomllib.loads((BENCH / "f18-lateral-2i3o.toml").read_text())
    raw["model"].pop("unstable")
    with pytest.raises(MorbenchError, match="unstable = true"):
        cases.from_dict(raw, path=BENCH / "f18-lateral-2i3o.toml")


def test_harness_rows_on_the_longitudinal_case():
    # two noisy runs at NNSR 100 %: every MIMO identifier gives rows with MSE/CRLB and time;
    # awls-mimo and combined within 30x of the bound (measured 0.6-1.0 at this level)
    df = run_case("f18-longitudinal", ["awls-mimo", "combined"], runs=2,
                  levels=[cases.get("f18-longitudinal").noise.levels[1, 0]])
    assert set(df["param"]) == {"a0", "a1", "b0_y1u1", "b1_y1u1", "b0_y2u1", "b1_y2u1"}
    assert (df["failed"] == 0).all() and (df["ms_per_fit"] > 0).all()
    assert (df["mse_over_crlb"] < 30).all(), df[["identifier", "param", "mse_over_crlb"]]


def _bad_case(tmp_path, edit):
    raw = (BENCH / "f18-longitudinal.toml").read_text()
    raw = raw.replace('file = "../f18/f18_longitudinal.csv"',
                      f'file = "{BENCH.parent / "f18" / "f18_longitudinal.csv"}"')
    f = tmp_path / "bad.toml"
    f.write_text(edit(raw))
    return f


@pytest.mark.parametrize("edit, fragment", [
    # a denominator order below the number of distinct poles asked for
    (lambda s: s.replace("den = [1.0, 0.5095, 0.3579]",
                         "den = [1.0, 0.5095, 0.3579]\norder = 1"), "below the 2 distinct poles"),
    # more inputs than the case (its model) allows
    (lambda s: s.replace('[input]\nlaw = "csv"', '[[input]]\nlaw = "step"\n[[input]]\nlaw = "csv"'),
     "1 input(s) but 2 [[input]]"),
    # an input channel of another length than the record
    (lambda s: s.replace("n_samples = 900", "n_samples = 950"), "finite samples needed 950"),
    # a noise level per output that does not match the channel count
    (lambda s: s.replace("sigma = [[", "sigma = [[1e-3, ").replace("]]\n\n[monte", "]]\n\n[monte"),
     "values for 2 outputs"),
])
def test_bad_case_files_refused_through_the_cli(tmp_path, capsys, edit, fragment):
    refused(capsys, "identify", "--case", _bad_case(tmp_path, edit), "--identifier",
            "awls-mimo", "--runs", "2", fragment=fragment)


def test_siso_identifier_on_a_mimo_case_says_why(capsys):
    # a one-line refusal, or (h13-bench's harness) a row that says it does not apply
    code, out, err = run(capsys, "identify", "--case", "f18-lateral-2i3o", "--identifier",
                         "srivc", "--runs", "2", "--json", "--quiet")
    if code == 2:
        assert "SISO" in err and len(err.strip().splitlines()) == 1 and out == ""
    else:
        assert code == 0 and "SISO only" in out


def test_cli_json_rows(capsys):
    code, out, err = run(capsys, "identify", "--case", "f18-longitudinal", "--identifier",
                         "awls-mimo", "--runs", "2", "--json", "--quiet")
    assert code == 0, err
    assert '"mse_over_crlb"' in out
