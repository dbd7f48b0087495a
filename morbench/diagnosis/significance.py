"""Significance under correlated residuals: the BIC difference on an effective sample size.

``diagnose``'s rule (:data:`~morbench.diagnosis.rank.SIGNIFICANCE_RULE`) asks a BIC at
least 10 below the linear refit, ``BIC = N ln(RSS/N) + k ln N``.  That form is the Gaussian
likelihood of *independent* errors: ``N`` samples carry ``N`` pieces of information.  An
output-error residual on real data is coloured (slow unmodelled dynamics, drift, coloured
noise); neighbouring samples then repeat each other, and ``N`` overstates the information:
on the cascaded tanks (1024 samples, residual correlated over tens of samples) every further
effect lowered the BIC by more than 10 while the validation SER fell.

The correction used here scales the likelihood by an **effective sample size**
(Bayley and Hammersley, "The 'effective' number of independent observations in an
autocorrelated time series", *J. R. Stat. Soc. Suppl.* 8, 1946; Thiébaux and Zwiers, *J.
Climate Appl. Meteor.* 23, 1984)::

    N_eff = N / tau,   tau = 1 + 2 sum_{k=1}^{M} rho_k        (the integrated autocorrelation
                                                               time of the residual)
    dBIC_eff(a -> b) = N_eff ln(RSS_a / RSS_b) - (k_b - k_a) ln N_eff

with ``rho_k`` the residual's sample autocorrelation and the window ``M`` chosen by Sokal's
rule, the smallest ``M >= c tau(M)``, ``c = 5`` (A. Sokal, "Monte Carlo methods in statistical
mechanics", 1997, sec. 3; as ``emcee.autocorr.integrated_time``).

Why this ``tau``: adding a regressor ``psi`` lowers the RSS by about ``(psi' e)^2 / psi' psi``,
whose null variance grows, against white noise, by the residual's spectrum averaged over
``psi``'s spectrum.  Two cases bound it.  A smooth regressor (an offset, a slow map of the
input) lives at low frequency: the factor is the spectrum at zero over the variance, ``1 + 2
sum rho_k``.  A regressor shaped like the residual it explains (a resonance in an oscillating
residual) weighs the spectrum by itself: ``sum_k rho_k^2 = 1 + 2 sum_{k>0} rho_k^2``
(Bartlett's factor for the variance of a sample variance, *J. R. Stat. Soc. Suppl.* 8, 1946),
which also catches narrow-band residuals whose spectrum at zero is small.  ``tau`` is the
larger of the two, and 1 or more: an anti-correlated residual never makes the evidence
stronger than the white rule.  On a white residual ``tau`` is 1 (within ``10/N``) and the rule
is the plain BIC rule: the synthetic must-show records keep their effects.

Why not a prediction-error whitening of the residual (a Box-Jenkins noise model) before the
BIC: the candidates are output-error fits that minimize the unfiltered RSS; a whitened BIC of
them is the likelihood maximum of neither model, and it needs a noise model per candidate (an
order to choose, another fit).  The effective size keeps the fits, the form of the rule and its
white-noise behaviour, and costs one FFT per candidate.

The residual whose ``tau`` counts is the *larger* model's (the candidate's): if its effect is
real, what it leaves is the noise against which the improvement is judged.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["SOKAL_C", "effective_dbic", "effective_samples", "integrated_time"]

#: Sokal's window constant: the autocorrelation is summed up to the smallest M >= c tau(M)
SOKAL_C = 5.0


def integrated_time(e: np.ndarray, c: float = SOKAL_C) -> float:
    """The larger of ``1 + 2 sum_{k=1}^{M} rho_k`` and ``1 + 2 sum_{k=1}^{M} rho_k^2`` of ``e``
    (1-D), each with Sokal's automatic window; at least 1 (see the module docstring)."""
    x = np.asarray(e, dtype=float).ravel()
    n = x.size
    if n < 8:
        return 1.0
    x = x - x.mean()
    v = float(x @ x)
    if not v > 0:
        return 1.0
    nf = 1 << int(math.ceil(math.log2(2 * n)))
    f = np.fft.rfft(x, nf)
    rho = np.fft.irfft(np.abs(f) ** 2, nf)[:n] / v
    out = 1.0
    for r in (rho, rho**2):  # tau(M) = 1 + 2 sum_{k=1}^{M} r_k, M = 0, 1, ...
        taus = 2.0 * np.cumsum(r) - 1.0
        ok = np.nonzero(np.arange(n) >= c * taus)[0]
        out = max(out, float(taus[ok[0]] if ok.size else taus[-1]))
    return min(out, float(n))


def effective_samples(e: np.ndarray) -> float:
    """``N / tau`` of the residual ``e`` (:func:`integrated_time`): at most ``N``."""
    n = int(np.asarray(e).size)
    return n / integrated_time(e)


def effective_dbic(rss_a: float, k_a: int, rss_b: float, k_b: int, n_eff: float) -> float:
    """How much lower model ``b``'s BIC is than model ``a``'s on ``n_eff`` effective samples:
    ``n_eff ln(RSS_a / RSS_b) - (k_b - k_a) ln n_eff`` (positive: ``b`` preferred)."""
    n_eff = max(float(n_eff), 2.0)
    return n_eff * math.log(max(rss_a, 1e-300) / max(rss_b, 1e-300)) - (k_b - k_a) * \
        math.log(n_eff)
