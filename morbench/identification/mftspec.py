"""The declared options the built-in identifiers share: the modulating-function ones
(``ls``, ``wls``, ``awls``: one table, so that the three check the same names the same way)
and the inter-sample assumption of the simulation-based ones (``oe``, ``srivc``)."""

from __future__ import annotations

from morbench.core.plugins import Option

__all__ = ["INTERSAMPLE", "MFT_HOLD_NOTE", "MFT_OPTIONS"]

#: Why the modulating-function identifiers estimate under FOH only.
MFT_HOLD_NOTE = ("the modulating-function integrals read the sampled input as a smooth "
                 "signal (Gregory quadrature): nearest to foh, exact under neither hold")

MFT_OPTIONS: dict[str, Option] = {
    "fb": Option("float", lo=0.0, lo_strict=True, nullable=True,
                 help="modulating bandwidth in Hz (M = floor(2 pi fb N dt / 2 pi))"),
    "wb": Option("float", lo=0.0, lo_strict=True, nullable=True,
                 help="modulating bandwidth in rad/s"),
    "M": Option("int", lo=0, hi=100000, nullable=True, help="highest modulating index"),
    "stable": Option("bool", help="Algorithm 3: mirror unstable poles"),
    "exact_weights": Option("bool", help="Lemma 4's exact weights (default true; false: the "
                                         "thesis' W_R = W_I of eq. 2.46)"),
    "bandwidth": Option("str", choices=("covariance", "energy"),
                        help="default-M rule without fb/wb/M: energy, or a covariance scan"),
    "mod_order": Option("int", lo=1, hi=50, nullable=True, help="modulating order p >= n"),
    "w0": Option("float", lo=0.0, lo_strict=True, nullable=True,
                 help="resolving frequency (rad/s); default 2 pi / T"),
    "quadrature": Option("str", choices=("gregory", "trapezoid", "periodic")),
    "max_iter": Option("int", lo=1, hi=10000, help="AWLS iteration limit"),
    "tol": Option("float", lo=0.0, lo_strict=True, help="AWLS stopping tolerance"),
    "noise_var": Option("float", lo=0.0, lo_strict=True, nullable=True,
                        help="known per-sample output-noise variance (chi-square cost)"),
}

#: ``intersample``: how the input behaves between samples (``oe``, ``srivc``); ``auto`` is
#: decided by the one rule (:mod:`morbench.core.hold`,
# :func:`morbench.identification.registry.identify_under_hold`)
INTERSAMPLE = Option("any", help="the input between samples: zoh (held), foh (linear) or auto "
                                  "(checked by morbench.hold.check_hold)")
