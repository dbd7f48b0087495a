"""Fitting several outputs (and inputs) with one common denominator: the front end of
Algorithms 6 and 7 (:mod:`morbench.core.mft.constrained`) for :func:`morbench.fit` and
``morbench fit`` on CSV data with columns ``t,u1,u2,...,y1,y2,...``.

:func:`fit_mimo` returns a p x m ``control.TransferFunction`` (one denominator in every entry)
with ``.info`` the :class:`~morbench.core.mft.constrained.ConstrainedResult` and ``.ser_db`` the
per-output S/E (eq. 5.1) of the model simulated from rest with the measured inputs.
"""

from __future__ import annotations

import argparse
import json
import math
from typing import Any

import control as ct
import numpy as np

from morbench.core.errors import MorbenchError
from morbench.core.mft.constrained import constrained_awls, ser_db
from morbench.core.mft.modulation import modulation_grid
from morbench.core.signals import energy_bandwidth
from morbench.core.threads import single_threaded_blas
from morbench.core.validate import check_record

__all__ = ["fit_mimo", "is_multichannel", "add_fit_arguments", "run_fit_cli"]

#: same share of the summed outputs' power as :data:`morbench.fit.ENERGY_FRACTION`
ENERGY_FRACTION = 0.995
_OPTIONS = {"mod_order", "exact_weights", "max_iter", "tol", "inner_sweeps", "start",
            "quadrature", "whitening"}


def is_multichannel(u: Any, y: Any) -> bool:
    """True when ``u`` is (N, m>1) or ``y`` is (N, p>1): Algorithm 6/7 territory."""
    ua, ya = np.asarray(u), np.asarray(y)
    return (ua.ndim == 2 and ua.shape[1] > 1) or (ya.ndim == 2 and ya.shape[1] > 1)


def _default_M(t: np.ndarray, U: np.ndarray, Y: np.ndarray, order: int, nb: int) -> int:
    """The 99.5 % energy bandwidth of the summed outputs, at least enough lines for the
    parameters of one output (4 per parameter), at most the Nyquist index."""
    h = float(t[1] - t[0])
    grid = modulation_grid(t.size, h)
    kmax = (grid.L - 1) // 2 - order
    floor_m = 2 * (order + U.shape[1] * (nb + 1))
    wb = energy_bandwidth(Y.sum(axis=1), h, ENERGY_FRACTION)
    M = floor_m if not math.isfinite(wb) else max(floor_m, int(math.ceil(wb / grid.w0)))
    return max(0, min(M, kmax))


def fit_mimo(t: Any, u: Any, y: Any, order: int, method: str = "awls", *,
             fb: float | None = None, wb: float | None = None, M: int | None = None,
             nu: Any = 1.0, num_degree: int | None = None, input_names: Any = None,
             output_names: Any = None, stable: bool = False, **options: Any
             ) -> ct.TransferFunction:
    """Algorithm 6 (one input) or 7 (several inputs): ``y`` (N, p), ``u`` (N,) or (N, m).

    Parameters as :func:`morbench.fit`, plus ``nu`` (the channel weights of eq. 5.6 / 5.18) and
    the options of :func:`morbench.core.mft.constrained.constrained_awls`.  Only ``method="awls"``
    exists for constrained models.  ``input_names`` / ``output_names`` must not repeat a name.
    """
    if method != "awls":
        raise MorbenchError(f"method {method!r} has no constrained multi-output form; use "
                            "method='awls' (Algorithms 6-7) or fit each output separately.")
    if stable:
        raise MorbenchError("stable=True (Algorithm 3) has no constrained multi-output form; "
                            "drop it, or check the common denominator's poles afterwards.")
    unknown = sorted(set(options) - _OPTIONS)
    if unknown:
        raise MorbenchError(f"unknown option(s) {', '.join(unknown)} for several outputs; the "
                            f"options: {', '.join(sorted(_OPTIONS))}.")
    for what, names in (("input", input_names), ("output", output_names)):
        if names is not None:
            names = list(names)
            dup = sorted({n for n in names if names.count(n) > 1})
            if dup:
                raise MorbenchError(f"{what} name(s) {', '.join(dup)} given twice; name every "
                                    f"{what} channel once.")
    given = [k for k, v in (("fb", fb), ("wb", wb), ("M", M)) if v is not None]
    if len(given) > 1:
        raise MorbenchError(f"give at most one of fb, wb and M, got {', '.join(given)}")
    if fb is not None:
        if not (math.isfinite(fb) and fb > 0):
            raise MorbenchError(f"fb must be a positive frequency in Hz, got {fb}")
        wb = 2 * math.pi * fb
    tt = np.asarray(t, dtype=float)
    U = np.asarray(u, dtype=float)
    Y = np.asarray(y, dtype=float)
    U = U[:, None] if U.ndim == 1 else U
    Y = Y[:, None] if Y.ndim == 1 else Y
    if not (tt.ndim == 1 and U.ndim == 2 and Y.ndim == 2 and U.shape[0] == Y.shape[0] == tt.size):
        raise MorbenchError(f"t, u and y have different lengths ({tt.size}, {U.shape[0]}, "
                            f"{Y.shape[0]}); give every channel the same samples.")
    if wb is None and M is None:
        nb = order - 1 if num_degree is None else num_degree
        M = _default_M(tt, U, Y, int(order), int(nb))
    with single_threaded_blas():
        res = constrained_awls(tt, U, Y, order, M=M, wb=wb, nu=nu, num_degree=num_degree,
                               **options)
        model = res.to_tf()
        ser = ser_db(model, tt - tt[0], U, Y)
    model.info = res
    model.ser_db = ser
    return model


def add_fit_arguments(parser: argparse.ArgumentParser) -> None:
    """``morbench fit``'s multi-output option (hook in :mod:`morbench.cli`)."""
    parser.add_argument("--nu", default=None,
                        help="several outputs: channel weights of the joint cost (Shen eq. "
                             "5.6/5.18), one number or a comma list for outputs 2..p (default 1)")


def _parse_nu(text: str | None) -> Any:
    if text is None:
        return 1.0
    try:
        vals = [float(v) for v in str(text).split(",")]
    except ValueError:
        raise MorbenchError(f"--nu must be a number or a comma list, got '{text}'") from None
    if any(not math.isfinite(v) or v < 0 for v in vals):
        raise MorbenchError(f"--nu must be >= 0, got {text}; e.g. --nu 1")
    return vals[0] if len(vals) == 1 else vals


def run_fit_cli(args: argparse.Namespace, data: Any) -> int:
    """``morbench fit`` on data with several inputs or outputs (Algorithms 6-7)."""
    if args.stable:
        raise MorbenchError("--stable is not available with several outputs; drop it.")
    check_record(data.t, data.u, data.y)  # the same scale checks as the single-output fit
    model = fit_mimo(data.t, data.u, data.y, args.order, args.method, fb=args.fb, wb=args.wb,
                     M=args.M, nu=_parse_nu(getattr(args, "nu", None)),
                     num_degree=args.num_degree, input_names=data.input_names,
                     output_names=data.output_names)
    info = model.info
    stable = bool(np.all(np.real(np.roots(info.den)) < 0))
    out = {
        "data": args.data, "method": "awls (constrained, Shen Algorithm "
        + ("6" if data.u.shape[1] == 1 else "7") + ")",
        "order": args.order, "inputs": list(data.input_names),
        "outputs": list(data.output_names), "stable": stable,
        "den": info.den.tolist(), "num": info.num.tolist(), "nu": info.nu.tolist(),
        "iterations": info.iterations, "converged": info.converged, "M": info.M,
        "w0": info.w0, "wb": info.M * info.w0,
        "ser_db": dict(zip(data.output_names, [float(v) for v in model.ser_db], strict=True)),
        "note": "SER per output of the model simulated from rest with the measured inputs (FOH)",
    }
    if args.json:
        print(json.dumps(out, indent=2))
        return 0
    print(f"den [{' '.join(f'{v:.6g}' for v in out['den'])}]  {info.iterations} iterations  "
          f"M {info.M}" + ("" if info.converged else "  (did NOT converge)")
          + ("" if stable else "  (UNSTABLE)"))
    for k, yn in enumerate(data.output_names):
        for j, un in enumerate(data.input_names):
            print(f"  {yn}/{un}: num [{' '.join(f'{v:.6g}' for v in info.num[k, j])}]")
        print(f"  SER {yn} {out['ser_db'][yn]:.2f} dB")
    return 0
