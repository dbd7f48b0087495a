"""Excitation signals and exact simulation (the data the AWLS/MFT reducers synthesize).

Shen §3.2: to reduce a known plant with an identification method, drive it with "a rich
persistent signal, typically a Gaussian distributed random sequence" and simulate the output
(MATLAB ``lsim``); for a plant known only by its Bode diagram, drive it with "frequencies
coinciding with the modulating function frequencies ... randomizing the corresponding phases",
or with low-crest-factor ("low-noise noise") phases.
"""

from __future__ import annotations

import math
from typing import Literal

import control as ct
import numpy as np

from morbench.core.errors import MorbenchError
from morbench.core.systems import as_ss

__all__ = [
    "discrete_recursion",
    "energy_bandwidth",
    "gaussian",
    "multisine",
    "multisine_phases",
    "periodic_multisine",
    "periodic_response",
    "simulate",
    "time_vector",
]

Phases = Literal["random", "schroeder"]


def time_vector(fs: float, n_samples: int) -> np.ndarray:
    """``n_samples + 1`` uniform samples covering exactly [0, N/Fs].

    The thesis' resolving frequency is w0 = 2 pi Fs / N, i.e. the modulating window is
    T = N / Fs; the record therefore includes both ends of that window.
    """
    if not (fs > 0 and math.isfinite(fs)):
        raise MorbenchError(f"the sampling frequency must be positive, got {fs}")
    if int(n_samples) < 4:
        raise MorbenchError(f"need at least 4 samples, got {n_samples}")
    return np.arange(int(n_samples) + 1) / float(fs)


def add_output_noise(y: np.ndarray, nsr_percent: float, seed: int | None = 0) -> np.ndarray:
    """``y`` plus white Gaussian noise of RMS ``nsr_percent`` % of ``y``'s RMS (a new array).

    The noise stream is ``SeedSequence([seed, 1])``, independent of the excitation's.
    """
    if not (np.isfinite(nsr_percent) and nsr_percent >= 0):
        raise MorbenchError(f"the noise level must be a percentage >= 0, got {nsr_percent}")
    y = np.asarray(y, dtype=float)
    if nsr_percent == 0:
        return y.copy()
    rng = np.random.default_rng(np.random.SeedSequence([0 if seed is None else seed, 1]))
    rms = float(np.sqrt(np.mean(y**2)))
    return y + nsr_percent / 100.0 * rms * rng.standard_normal(y.shape)


def gaussian(n: int, seed: int | None = 0, std: float = 1.0) -> np.ndarray:
    """A seeded white Gaussian random sequence (numpy's PCG64 generator)."""
    return std * np.random.default_rng(seed).standard_normal(int(n))


def multisine(
    t: np.ndarray,
    w0: float,
    lines: np.ndarray | int,
    *,
    phases: Phases = "random",
    seed: int | None = 0,
) -> np.ndarray:
    """A multisine with unit-amplitude lines at ``k * w0`` (rad/s), normalized to unit RMS.

    Parameters
    ----------
    lines : int or array of int
        The harmonic indices k (an int K means k = 1..K).
    phases : {"random", "schroeder"}
        Uniform random phases (seeded), or Schroeder's phases
        ``phi_k = -pi k (k - 1) / K``, a closed-form low crest factor (the "low-noise noise" of
        Shen §3.2 minimizes the fourth moment instead; Schroeder's rule gets close without an
        optimization).
    """
    k = np.arange(1, int(lines) + 1) if np.isscalar(lines) else np.asarray(lines, dtype=float)
    ph = multisine_phases(k.size, phases, seed)
    u = np.cos(np.outer(np.asarray(t, dtype=float), k * w0) + ph).sum(axis=1)
    return u / np.sqrt(k.size / 2.0)


def multisine_phases(n_lines: int, phases: Phases = "random", seed: int | None = 0) -> np.ndarray:
    """Seeded uniform random phases, or Schroeder's ``-pi k (k-1) / K``."""
    if n_lines < 1:
        raise MorbenchError("a multisine needs at least one line")
    if phases == "random":
        return np.random.default_rng(seed).uniform(0.0, 2 * np.pi, n_lines)
    if phases == "schroeder":
        return -np.pi * np.arange(1, n_lines + 1) * np.arange(n_lines) / n_lines
    raise MorbenchError(f"phases must be 'random' or 'schroeder', got '{phases}'")


def periodic_multisine(
    n_per_period: int, periods: int, lines: np.ndarray, phases: np.ndarray
) -> np.ndarray:
    """``periods`` periods of a unit-RMS multisine, ``n_per_period`` samples each, plus one.

    Same signal as :func:`multisine` on the grid ``t = n T / n_per_period`` but built by one
    inverse real FFT of one period and tiled: O(N) memory instead of O(N x lines).
    """
    k = np.asarray(lines, dtype=int)
    n = int(n_per_period)
    if k.size == 0 or k.min() < 1 or k.max() >= n // 2:
        raise MorbenchError(f"multisine lines must lie in 1..{n // 2 - 1} for {n} samples/period")
    c = np.zeros(n // 2 + 1, dtype=complex)
    c[k] = np.exp(1j * np.asarray(phases, dtype=float))
    one = np.fft.irfft(c, n) * (n / 2.0) / np.sqrt(k.size / 2.0)
    return np.append(np.tile(one, int(periods)), one[0])


def simulate(
    sys: ct.LTI, t: np.ndarray, u: np.ndarray, *, method: str = "foh", x0: np.ndarray | None = None
) -> np.ndarray:
    """Output of ``sys`` for the sampled input ``u`` on the uniform grid ``t``, exactly.

    ``method="foh"`` treats ``u`` as piecewise linear between samples (first-order hold),
    ``"zoh"`` as piecewise constant; either way the discretization is exact (matrix
    exponential, python-control ``c2d``), not a numerical integrator.  FOH is the default
    because the MFT quadrature also treats the samples as a smooth (piecewise-polynomial)
    signal.
    """
    t = np.asarray(t, dtype=float)
    u = np.asarray(u, dtype=float)
    if t.shape != u.shape or t.ndim != 1:
        raise MorbenchError(f"t and u must be 1-D of equal length, got {t.shape} and {u.shape}")
    dt = float(t[1] - t[0])
    if method not in ("foh", "zoh"):
        raise MorbenchError(f"discretization must be 'foh' or 'zoh', got '{method}'")
    gain = 1.0
    if isinstance(sys, ct.TransferFunction) and sys.ninputs == sys.noutputs == 1:
        # the state-space conversion drops states whose coupling looks negligible in absolute
        # terms (a 1e-30 numerator simulated as zero): simulate the unit-scaled numerator
        num, den = np.asarray(sys.num[0][0], float), np.asarray(sys.den[0][0], float)
        g = float(np.max(np.abs(num))) if num.size else 0.0
        if g > 0 and math.isfinite(g) and x0 is None:
            gain, sys = g, ct.tf(num / g, den)
            w0 = _natural_scale(den)
            if w0 is not None and not 1e-3 <= w0 <= 1e3:
                scaled = _unit_time(num / g, den, 1.0 / w0)
                if scaled is not None:  # simulated on t w0: the output does not depend on it
                    # the time scaling multiplies the numerator by powers of 1/w0 (5e-25 at
                    # dt = 1e-12 s): unit-scale it again, or the realization drops it
                    b = np.asarray(scaled.num[0][0], float)
                    g2 = float(np.max(np.abs(b)))
                    gain *= g2
                    sys, dt = ct.tf(b / g2, scaled.den[0][0]), dt * w0
    d = ct.c2d(as_ss(sys), dt, method)
    n = d.nstates
    x0 = np.zeros(n) if x0 is None else np.asarray(x0, dtype=float).reshape(-1)
    if x0.size != n:
        raise MorbenchError(f"x0 must have {n} entries (one per state), got {x0.size}")
    return gain * discrete_recursion(d.A, d.B, d.C, d.D, u, x0)


def _natural_scale(den: np.ndarray) -> float | None:
    """The geometric mean of the pole magnitudes, ``|a_0 / a_n|^(1/n)`` (poles at the origin
    left out): the time unit in which the denominator's coefficients are balanced.

    Rescaling time by it (not by the sample interval) keeps a well-scaled high-order plant as
    it is (Shen's H6, order 12, at dt 7.9e-5 s: rescaling by dt spread its coefficients over 43
    decades and moved the simulated output by 1.3 % of its peak) and balances the dt = 1e6 s
    model (``s^2 + 1e-8 s + 1.4e-16`` becomes ``s^2 + 0.85 s + 1``).
    """
    d = np.trim_zeros(np.asarray(den, float), "f")
    d = np.trim_zeros(d, "b")
    n = d.size - 1
    if n < 1 or not np.all(np.isfinite(d)):
        return None
    with np.errstate(all="ignore"):
        w0 = math.exp((math.log(abs(d[-1])) - math.log(abs(d[0]))) / n)
    return w0 if math.isfinite(w0) and w0 > 0 else None


def _unit_time(num: np.ndarray, den: np.ndarray, dt: float) -> ct.TransferFunction | None:
    """``G(s / dt)`` normalized, the same system on the time axis ``t / dt`` (sample interval
    1), or None when ``dt`` is near 1 or the scaling over- or underflows.

    With ``dt = 1e6`` s a second-order model reads ``s^2 + 1e-8 s + 1.4e-16``; the state-space
    realization (SLICOT TD04AD) treats the 1e-16 as negligible and drops a state, so ``fit``
    scored a good model at -7.7 dB.  On the unit time axis it reads
    ``s^2 + 0.01 s + 1.4e-4``.  Coefficient ``i`` (descending) of a degree-``n`` denominator is
    multiplied by ``dt^i``, of a degree-``m`` numerator by ``dt^(n - m + j)``.
    """
    if not (math.isfinite(dt) and dt > 0) or dt == 1.0:
        return None
    den = np.trim_zeros(np.asarray(den, float), "f")
    num = np.trim_zeros(np.asarray(num, float), "f")
    n, m = den.size - 1, num.size - 1
    if n < 1 or m > n:
        return None
    with np.errstate(all="ignore"):
        ld = math.log(dt)
        d = den * np.exp(ld * np.arange(n + 1))
        b = num * np.exp(ld * (n - m + np.arange(m + 1)))
        lead = d[0]
        d, b = d / lead, b / lead
    if not (np.all(np.isfinite(d)) and np.all(np.isfinite(b))) or not np.any(b):
        return None
    return ct.tf(b, d)


def discrete_recursion(
    A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray, u: np.ndarray, x0: np.ndarray
) -> np.ndarray:
    """``x[k+1] = A x[k] + B u[k]``, ``y[k] = C x[k] + D u[k]`` for a SISO system, fast.

    Written here because scipy's ``dlsim`` (used by python-control) steps in a Python loop,
    ~5 us per sample, which dominated the AWLS reducers.  The complex Schur form
    ``A = Q T Q^H`` (unitary, so no conditioning is lost, and it exists for defective A, e.g.
    repeated poles) makes the recursion triangular: the last state is a first-order filter, and
    each state above it is a first-order filter driven by the input and the states below.  That
    is n calls of ``scipy.signal.lfilter`` (C loops), O(n^2 N) vector work, and the same result
    as the step-by-step loop to rounding (tested against python-control's forced_response).
    """
    from scipy.linalg import schur
    from scipy.signal import lfilter

    n = A.shape[0]
    u = np.asarray(u, dtype=float)
    d = float(np.asarray(D).reshape(-1)[0]) if np.size(D) else 0.0
    if n == 0:
        return d * u
    T, Q = schur(np.asarray(A, dtype=complex), output="complex")
    bz = (Q.conj().T @ np.asarray(B, dtype=complex)).reshape(-1)
    z0 = Q.conj().T @ x0.astype(complex)
    cz = (np.asarray(C, dtype=complex) @ Q).reshape(-1)
    z = np.empty((n, u.size), dtype=complex)
    for i in range(n - 1, -1, -1):
        drive = bz[i] * u
        if i < n - 1:
            drive = drive + T[i, i + 1 :] @ z[i + 1 :]
        # z_i[k+1] = T_ii z_i[k] + drive[k], z_i[0] = z0_i
        zi = lfilter([1.0], [1.0, -T[i, i]], drive[:-1], zi=[T[i, i] * z0[i]])[0]
        z[i, 0] = z0[i]
        z[i, 1:] = zi
    return np.real(cz @ z) + d * u


def periodic_response(
    response: np.ndarray, lines: np.ndarray, phases: np.ndarray, n_samples: int
) -> tuple[np.ndarray, np.ndarray]:
    """Steady-state input and output of a multisine from frequency-response samples alone.

    On the grid ``t_n = n T / N`` (n = 0..N, one period T = 2 pi / w0),
    ``u(t) = sum_k cos(k w0 t + phi_k)`` and ``y(t) = sum_k |H_k| cos(k w0 t + phi_k + arg H_k)``
    with ``H_k = H(j k w0)``: the exact periodic steady state with no simulation (the Bode-data
    path of Shen §3.4), synthesized by one inverse real FFT per signal.

    Parameters
    ----------
    response : complex array
        ``H(j k w0)`` at the lines.
    lines : int array
        Harmonic indices k, 1 <= k < N/2.
    phases : array
        Phase of each line (rad).
    n_samples : int
        N, samples per period; N + 1 samples are returned (both ends of the period).
    """
    k = np.asarray(lines, dtype=int)
    n = int(n_samples)
    if k.size == 0 or k.min() < 1 or k.max() >= n // 2:
        raise MorbenchError(f"multisine lines must lie in 1..{n // 2 - 1} for N = {n} samples")
    cu = np.zeros(n // 2 + 1, dtype=complex)
    cy = np.zeros(n // 2 + 1, dtype=complex)
    e = np.exp(1j * np.asarray(phases, dtype=float))
    cu[k] = e
    cy[k] = e * np.asarray(response, dtype=complex)
    scale = n / 2.0 / np.sqrt(k.size / 2.0)  # irfft divides by N; one cos per line
    u = np.fft.irfft(cu, n) * scale
    y = np.fft.irfft(cy, n) * scale
    return np.append(u, u[0]), np.append(y, y[0])


def energy_bandwidth(
    y: np.ndarray, dt: float, fraction: float = 0.99, u: np.ndarray | None = None
) -> float:
    """The frequency (rad/s) below which ``fraction`` of the signal's energy lies.

    Welch estimate (Hann segments of N/8 samples, at least 64; linear trend removed per
    segment, so a record's end-to-start jump does not spread energy to high frequency), DC
    bin excluded.  With the input ``u`` the spectrum is the *coherent* output power
    ``|S_uy|^2 / S_uu``, the part of ``y`` the input explains: output noise does not widen
    the band.  ``nan`` when there is no energy.
    """
    from scipy.signal import csd, welch

    y = np.asarray(y, dtype=float).reshape(-1)
    if not 0.0 < fraction <= 1.0:
        raise MorbenchError(f"fraction must be in (0, 1], got {fraction}")
    if y.size < 8:
        return math.nan
    seg = int(min(y.size, max(64, y.size // 8)))
    kw = {"fs": 1.0 / dt, "window": "hann", "nperseg": seg, "detrend": "linear"}
    f, power = welch(y, **kw)
    if u is not None:
        uu = np.asarray(u, dtype=float).reshape(-1)
        _, suu = welch(uu, **kw)
        _, suy = csd(uu, y, **kw)
        coherent = np.where(suu > 0, np.abs(suy) ** 2 / np.where(suu > 0, suu, 1.0), 0.0)
        # |S_uy|^2 of K averaged segments carries a noise bias S_nn / K (S_nn = the incoherent
        # output power); remove it so that output noise does not leak into the band
        k_avg = max(1, (y.size - seg) // (seg // 2) + 1)
        power = np.maximum(coherent - np.maximum(power - coherent, 0.0) / k_avg, 0.0)
    f, power = f[1:], power[1:]
    total = float(power.sum())
    scale = float(np.mean(y**2)) * dt  # a constant leaves only rounding after detrending
    if not np.isfinite(total) or total <= 1e-20 * scale:
        return math.nan
    k = int(np.searchsorted(np.cumsum(power), fraction * total))
    return float(2.0 * np.pi * f[min(k, f.size - 1)])
