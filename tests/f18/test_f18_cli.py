"""The MIMO CSV path through `morbench fit` and morbench.fit, and its one-line refusals."""

import json

import numpy as np
import pytest
from clirun import refused, run

import morbench
from morbench.core.errors import MorbenchError


@pytest.fixture()
def csv_lateral(tmp_path, lateral):
    c, df = lateral
    f = tmp_path / "lat.csv"
    out = df[["t", *c.inputs, *c.outputs]].copy()
    out.columns = ["t", "u1", "u2", "y1", "y2", "y3", "y4"]
    out.to_csv(f, index=False, float_format="%.12e")
    return c, f


def test_fit_mimo_csv(capsys, csv_lateral):
    c, f = csv_lateral
    code, out, err = run(capsys, "fit", f, "--order", 4, "--M", 10, "--nu", "1", "--json")
    assert code == 0, err
    d = json.loads(out)
    assert d["outputs"] == ["y1", "y2", "y3", "y4"] and d["inputs"] == ["u1", "u2"]
    assert np.max(np.abs(np.array(d["den"]) - c.published_den())) < 1e-4
    assert np.max(np.abs(np.array(d["num"]) - c.published_num())) < 1e-4 * 3.4
    assert min(d["ser_db"].values()) > 60  # noise-free data


def test_fit_simo_csv_text(capsys, tmp_path, longitudinal):
    c, df = longitudinal
    f = tmp_path / "lon.csv"
    cols = {"delta_h": "u", "alpha": "y1", "q": "y2"}
    df[["t", *cols]].rename(columns=cols).to_csv(f, index=False)
    code, out, err = run(capsys, "fit", f, "--order", 2, "--M", 9, "--nu", "0.1")
    assert code == 0, err
    assert "den [1 0.5095 0.3579]" in out and "SER y2" in out


def test_api_dispatch(lateral):
    c, df = lateral
    H = morbench.fit(df.t.to_numpy(), df[c.inputs].to_numpy(), df[c.outputs].to_numpy(), 4, M=10)
    assert (H.noutputs, H.ninputs) == (4, 2)
    assert H.ser_db.shape == (4,)
    with pytest.raises(MorbenchError, match="no constrained multi-output form"):
        morbench.fit(df.t, df[c.inputs], df[c.outputs], 4, "wls", M=10)
    with pytest.raises(MorbenchError, match="Algorithm 3"):
        morbench.fit(df.t, df[c.inputs], df[c.outputs], 4, M=10, stable=True)
    with pytest.raises(MorbenchError, match="different lengths"):
        morbench.fit(df.t, df[c.inputs].to_numpy()[:-3], df[c.outputs].to_numpy(), 4, M=10)
    with pytest.raises(MorbenchError, match="given twice"):
        morbench.identification.mimo_fit.fit_mimo(df.t, df[c.inputs], df[c.outputs], 4, M=10,
                                   output_names=["beta", "p", "p", "phi"])


def test_refusals(capsys, tmp_path, csv_lateral):
    c, f = csv_lateral
    refused(capsys, "fit", f, "--order", 4, "--M", 10, "--nu", "-1", fragment="--nu must be >= 0")
    refused(capsys, "fit", f, "--order", 4, "--M", 10, "--nu", "1,2,3,4,5",
            fragment="nu must be one number")
    refused(capsys, "fit", f, "--order", 4, "--M", 10, "--stable", fragment="--stable")
    refused(capsys, "fit", f, "--order", 4, "--M", 10, "--method", "ls",
            fragment="no constrained")
    lines = f.read_text().splitlines()
    short = tmp_path / "short.csv"
    short.write_text("\n".join(lines[:50] + [lines[50].rsplit(",", 1)[0]] + lines[51:]) + "\n")
    refused(capsys, "fit", short, "--order", 4, "--M", 10, fragment="fields")
    twice = tmp_path / "twice.csv"
    twice.write_text("\n".join(["t,u1,u2,y1,y1,y3,y4"] + lines[1:]) + "\n")
    refused(capsys, "fit", twice, "--order", 4, "--M", 10, fragment="repeats a column")
