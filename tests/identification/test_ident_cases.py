"""Identification case files: the loader's checks and the experiment they describe."""

import numpy as np
import pytest
from scipy import signal

from morbench.core.errors import MorbenchError
from morbench.identification import cases
from morbench.identification.experiment import Experiment, crlb

BASE = {
    "name": "t1", "model": {"den": [1, 3, 8], "num": [5], "num_degree": 0},
    "input": {"law": "quadratic_chirp", "rate": 0.2},
    "sampling": {"fs": 25.6, "n_samples": 256},
    "noise": {"nsr": [12.7]}, "monte_carlo": {"runs": 10, "seed": 0},
}


def with_(**kw):
    d = {k: (dict(v) if isinstance(v, dict) else v) for k, v in BASE.items()}
    for k, v in kw.items():
        sec, _, key = k.partition("__")
        if key:
            d[sec][key] = v
        else:
            d[sec] = v
    return d


def test_builtin_shen_cases_load_with_their_printed_tables():
    assert {"shen24-x0zero", "shen24-x0random"} <= set(cases.names())
    c = cases.get("shen24-x0zero")
    assert c.param_names == ["a0", "a1", "b0"]
    np.testing.assert_array_equal(c.theta, [8, 3, 5])
    assert c.record_length == pytest.approx(10.0)  # T = N dt
    assert len(c.printed) == 20 and {p.table for p in c.printed} == {"2.2", "2.3", "2.4", "2.5"}
    r = cases.get("shen24-x0random")
    assert r.initial_state.random and {p.table for p in r.printed} >= {"2.6", "2.9"}


def test_y_norm_is_the_printed_one_to_0_1_percent():
    # printed ||y||_2 = 6.472 (256 samples of the X0 = 0 response; ours 6.466)
    e = Experiment(cases.get("shen24-x0zero"))
    assert np.linalg.norm(e.y0) == pytest.approx(6.472, rel=1e-3)


def test_exact_simulation_agrees_with_lsim_foh():
    # another way: scipy lsim (FOH) of the samples, 10x finer grid, against solve_ivp
    c = cases.from_dict(with_(sampling={"fs": 256.0, "n_samples": 2560}))
    e = Experiment(c)
    _, y, _ = signal.lsim(([5.0], [1.0, 3.0, 8.0]), e.u[:, 0], e.t, interp=True)
    # FOH interpolation error O(h^2 u''): measured 1.1e-5 of the peak at 256 Hz
    assert np.max(np.abs(e.y0[:, 0] - y)) < 3e-5 * np.max(np.abs(y))


def test_crlb_agrees_with_the_sensitivity_ode_bound():
    # the bound of morbench.studies.mft_montecarlo (sensitivity ODEs, 257 samples) vs ours
    # (central differences of the simulator) on the same 257-sample record
    from morbench.studies.mft_montecarlo import crlb as crlb_ode
    from morbench.studies.mft_montecarlo import make_experiment

    c = cases.from_dict(with_(sampling={"fs": 25.6, "n_samples": 257}))
    ours = np.diag(crlb(Experiment(c), 0))  # a0, a1, b0
    ex = make_experiment()
    ref = np.diag(crlb_ode(ex, 12.7 / 100 * np.linalg.norm(Experiment(c).y0) / np.sqrt(257)))
    np.testing.assert_allclose(ours, ref[[1, 0, 2]], rtol=1e-5)


def test_a_random_initial_state_raises_the_bound_and_is_drawn_per_run():
    c0 = cases.get("shen24-x0zero")
    c1 = cases.get("shen24-x0random")
    b0, b1 = np.diag(crlb(Experiment(c0), 0)), np.diag(crlb(Experiment(c1), 0))
    assert np.all(b1 >= b0)
    e = Experiment(c1)
    x1 = e.draw_x0(np.random.default_rng(1))
    x2 = e.draw_x0(np.random.default_rng(2))
    assert x1.shape == (2,) and not np.allclose(x1, x2)


def _bound_by_solve_ivp(e, x0, level=0, h=1e-5):
    """The per-run bound made another way: central differences of the solve_ivp simulation
    from x0 (theta and x0 both perturbed), the x0 columns projected out by least squares."""
    th = e.case.theta

    def y(theta, x):
        return e.simulate(theta, x).ravel(order="F")

    S = np.column_stack([(y(th + h * d, x0) - y(th - h * d, x0)) / (2 * h)
                         for d in np.eye(th.size)])
    X = np.column_stack([(y(th, x0 + h * d) - y(th, x0 - h * d)) / (2 * h)
                         for d in np.eye(x0.size)])
    P = S - X @ np.linalg.lstsq(X, S, rcond=None)[0]  # S with the span of X removed
    return np.linalg.inv(P.T @ P) * e.sigma(level)[0] ** 2


def test_random_x0_bound_is_the_mean_of_the_runs_bounds():
    # d y / d theta depends on the run's X0 (first order), so the bound of a run does too;
    # the harness averages the runs' bounds.  Checked against solve_ivp from each X0 to 1e-6.
    e = Experiment(cases.get("shen24-x0random"))
    x0s = np.array([[0.1, -0.05], [-0.2, 0.15]])
    want = [_bound_by_solve_ivp(e, x) for x in x0s]
    for x, w in zip(x0s, want, strict=True):
        np.testing.assert_allclose(crlb(e, 0, x[None]), w, rtol=1e-6)
    np.testing.assert_allclose(crlb(e, 0, x0s), np.mean(want, axis=0), rtol=1e-6)
    # 1000 draws of the case's law: the mean bound is 3-8 % below the X0 = 0 bound
    rng = np.random.default_rng(5)
    ratio = np.diag(crlb(e, 0, np.array([e.draw_x0(rng) for _ in range(1000)]))) / np.diag(
        crlb(e, 0))
    assert np.all((ratio > 0.90) & (ratio < 0.99)), ratio


def test_noise_scale_is_fixed_by_the_x0_zero_output():
    e = Experiment(cases.get("shen24-x0random"))
    rng = np.random.default_rng(0)
    k = [np.std(y - yc) for yc, y in (e.record(0, rng) for _ in range(40))]
    # sigma = 0.127 * 6.466 / 16 = 0.0513 whatever X0; the average std of 40 records of 256
    # samples has a relative se of 0.7 %
    assert np.mean(k) == pytest.approx(0.127 * np.linalg.norm(e.y0) / 16, rel=0.025)


def test_mimo_state_space_case_has_common_denominator_parameters():
    A = [[-1.0, 0.5], [0.0, -2.0]]
    d = with_(model={"A": A, "B": [[1.0, 0.0], [0.0, 1.0]], "C": [[1.0, 0.0], [0.0, 1.0]],
                     "num_degree": 1},
              input=[{"law": "quadratic_chirp"}, {"law": "multisine", "freqs": [0.3, 1.1]}],
              initial_state={"law": "normal", "std": 0.1, "realization": "given"})
    c = cases.from_dict(d)
    assert (c.n_inputs, c.n_outputs) == (2, 2)
    assert c.param_names[:2] == ["a0", "a1"] and "b1_y2u1" in c.param_names
    np.testing.assert_allclose(c.den, [1, 3, 2])
    e = Experiment(c)
    _, y, _ = signal.lsim((np.array(A), np.eye(2), np.eye(2), np.zeros((2, 2))), e.u, e.t,
                          interp=True)
    # FOH of a 1.1 Hz sine at 25.6 Hz: measured 1.8e-3 of the peak (h^2 u'' / 8 ~ 9e-3 of u)
    assert np.max(np.abs(e.y0 - y)) < 4e-3 * np.max(np.abs(y))
    assert crlb(e, 0).shape == (len(c.param_names),) * 2


@pytest.mark.parametrize("mutate, fragment", [
    (dict(model={"den": [1, -3, 8], "num": [5]}), "unstable"),
    (dict(model={"den": [1, 3, 8], "num": [5], "order": 3}), "order"),
    (dict(input={"law": "sawtooth"}), "unknown input law"),
    (dict(noise={"nsr": [12.7], "sigma": [0.1]}), "exactly one"),
    (dict(noise={"nsr": [-1.0]}), ">= 0"),
    (dict(noise={"nsr": [5000.0]}), "percent"),
    (dict(monte_carlo={"runs": 0}), "runs"),
    (dict(sampling={"fs": 25.6}), "n_samples"),
    (dict(input={"law": "prbs"}), "analytic"),
    (dict(bogus=1), "unknown key"),
])
def test_bad_case_files_are_refused_naming_the_key(mutate, fragment):
    d = {**{k: (dict(v) if isinstance(v, dict) else v) for k, v in BASE.items()}, **mutate}
    with pytest.raises(MorbenchError, match=fragment):
        cases.from_dict(d)


def test_unknown_case_name_lists_the_cases():
    with pytest.raises(MorbenchError, match="unknown identification case 'nope'.*shen24"):
        cases.get("nope")


def test_coloured_noise_bound_equals_the_dense_covariance_bound():
    # whitening by the inverse filter against S^T Sigma^-1 S with Sigma built densely from the
    # filter's impulse response (n = k L e / g, Sigma = k^2 L L^T / g^2)
    from scipy.linalg import toeplitz

    d = with_(noise={"kind": "coloured", "nsr": [20.0], "filter": {"num": [1.0, 0.5],
                                                                   "den": [1.0, -0.7]}})
    c = cases.from_dict(d)
    e = Experiment(c)
    N = e.t.size
    h = signal.lfilter([1.0, 0.5], [1.0, -0.7], np.r_[1.0, np.zeros(N - 1)])
    L = np.tril(toeplitz(h))
    k = e.sigma(0)[0]
    Sigma = (k / e.noise_gain) ** 2 * L @ L.T
    S = e.sensitivities()
    dense = np.linalg.inv(S.T @ np.linalg.solve(Sigma, S))
    np.testing.assert_allclose(crlb(e, 0), dense, rtol=1e-8)
    # and the drawn noise has the case's per-sample std (stationary part, 40 records)
    rng = np.random.default_rng(0)
    sd = np.mean([np.std((y - yc)[50:]) for yc, y in (e.record(0, rng) for _ in range(40))])
    assert sd == pytest.approx(k, rel=0.05)
