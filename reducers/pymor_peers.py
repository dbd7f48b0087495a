"""Peer methods from pyMOR (optional extra ``pip install 'morbench[peers]'``).

* ``irka`` — H2-optimal reduction by IRKA (Gugercin, Antoulas and Beattie 2008),
  :class:`pymor.reductors.h2.IRKAReductor`, started from the balanced truncation of the same
  order (deterministic; option ``init="random"`` uses pyMOR's seeded random start).  Band-blind.
  Takes a stable p x m plant too (``mimo = True``): pyMOR's IRKA interpolates tangentially, the
  directions ``b_i``, ``c_i`` being the residue directions of the current model's poles, so the
  start (the balanced truncation) fixes the first directions.
* ``vf`` — vector fitting (Gustavsen and Semlyen 1999, the barycentric form of Drmac, Gugercin
  and Beattie 2015), :class:`pymor.reductors.h2.VectorFittingReductor`, on the band's
  ``frequency_grid`` samples (and their conjugates).  Band-aware.  pyMOR's VF flips unstable
  poles into the left half plane at every iteration and fits no feedthrough (strictly proper).
* ``loewner`` — the Loewner framework (Mayo and Antoulas 2007),
  :class:`pymor.reductors.loewner.LoewnerReductor`, on the same samples, truncated to order
  ``r``; its descriptor realization is converted to a standard one.  Band-aware; no stability
  guarantee.

pyMOR is imported only inside ``reduce``, so this module always imports.  ``available`` and
``unavailable_reason`` (class attributes) say whether pyMOR can be found; when it cannot,
``reduce`` raises :class:`morbench.core.errors.MorbenchError` naming the install command.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, ClassVar

import control as ct
import numpy as np

from morbench.core.bands import Band, resolve_band
from morbench.core.errors import MorbenchError
from morbench.core.mimo_score import check_mimo_plant, is_mimo
from morbench.core.plants import is_large
from morbench.core.plugins import Option, ReducerBase
from morbench.core.reduction_result import ReductionResult
from morbench.core.score import frequency_grid, frequency_response
from morbench.core.systems import as_ss, check_plant, system_order
from morbench.reduction.pymor_bridge import (
    PYMOR_AVAILABLE,
    PYMOR_REASON,
    irka_convergence,
    pymor_attr,
    pymor_model,
    pymor_warnings,
    to_statespace,
)

__all__ = ["IRKAReducer", "LoewnerReducer", "VectorFittingReducer", "PYMOR_AVAILABLE"]


def _check(plant: ct.LTI, order: int, mimo: bool = False) -> int:
    """The plant's order after the plant and ``order`` checks (a p x m plant where ``mimo``)."""
    if mimo and is_mimo(plant):
        check_mimo_plant(plant)
    else:
        check_plant(plant)
    n = system_order(plant)
    if not isinstance(order, int | np.integer) or not 1 <= order < n:
        raise MorbenchError(
            f"order must be an integer between 1 and {n - 1} for this {n}-state plant, got {order}"
        )
    return n


def _band_samples(
    plant: ct.LTI, band: Band | None, name: str, n_points: int, spacing: str
) -> tuple[np.ndarray, np.ndarray]:
    b = resolve_band(band, None, name)
    w = frequency_grid(b, n_points, spacing)
    return 1j * w, frequency_response(plant, w)


class _PyMORPeer(ReducerBase):
    needs = "plant"
    #: False when pyMOR cannot be found; ``reduce`` then raises MorbenchError.
    available: ClassVar[bool] = PYMOR_AVAILABLE
    unavailable_reason: ClassVar[str] = PYMOR_REASON


class IRKAReducer(_PyMORPeer):
    """H2-optimal reduction: pyMOR's IRKA, started from balanced truncation.

    Options: ``tol`` (1e-6), ``maxit`` (100), ``init`` ("bt" or "random").
    """

    name = "irka"
    option_spec = {
        "tol": Option("float", lo=0, lo_strict=True),
        "maxit": Option("int", lo=1, hi=10_000),
        "init": Option("str", choices=("bt", "random")),
    }
    description = "H2-optimal IRKA (pyMOR IRKAReductor; optional extra morbench[peers])"
    uses_band = False
    unstable_reason = "IRKA does not guarantee a stable reduced model"
    #: takes a stable p x m plant (tangential interpolation)
    mimo: ClassVar[bool] = True

    def reduce(
        self,
        plant: ct.LTI,
        order: int,
        band: Band | None = None,
        settings: Mapping[str, Any] | None = None,
    ) -> ct.StateSpace:
        s = settings or {}
        tol, maxit, init = float(s.get("tol", 1e-6)), int(s.get("maxit", 100)), s.get("init", "bt")
        _check(plant, order, mimo=True)
        with pymor_warnings(self.name):
            reductor, rom = self._irka(plant, order, tol, maxit, init)
        out = to_statespace(rom)
        # IRKA interpolates the strictly proper part; keep the plant's feedthrough (p x m)
        d = np.array([[plant.D]]) if is_large(plant) else np.asarray(as_ss(plant).D)
        converged, its, conv = irka_convergence(reductor, tol, self.name,
                                                "raise maxit or try init='random'")
        return ReductionResult(
            ct.ss(out.A, out.B, out.C, d), converged=converged, iterations=its,
            info={"conv_crit": [float(x) for x in conv]},
        )

    def _irka(self, plant: Any, order: int, tol: float, maxit: int, init: str
              ) -> tuple[Any, Any]:
        """pyMOR's IRKA reductor and reduced model (inside :func:`pymor_warnings`)."""
        irka = pymor_attr("reductors.h2", "IRKAReductor", self.name)
        lti = pymor_attr("models.iosys", "LTIModel", self.name)
        fom = pymor_model(plant, self.name)  # a sparse plant stays sparse
        if init == "bt" and is_large(plant):  # low-rank BT start (pyMOR's ADI Gramian factors)
            bt = pymor_attr("reductors.bt", "BTReductor", self.name)
            rom0: Any = bt(fom).reduce(int(order))
        elif init == "bt":
            r0 = ct.balred(as_ss(plant), order, method="truncate")
            rom0 = lti.from_matrices(np.asarray(r0.A), np.asarray(r0.B), np.asarray(r0.C))
        else:
            rom0 = int(order)
        try:
            reductor = irka(fom)
            rom = reductor.reduce(rom0, tol=tol, maxit=int(maxit))
        except Exception as e:  # pyMOR's own failures must not end a benchmark run
            raise MorbenchError(f"pyMOR's IRKA failed: {e}; try init='random'") from None
        return reductor, rom


class VectorFittingReducer(_PyMORPeer):
    """Vector fitting of the band samples: pyMOR's VectorFittingReductor, one step at a time.

    pyMOR's VF (no relaxation, no feedthrough term) does not settle at orders below the
    plant's: over 100 iterations its poles wander (on H3 one reaches -8.7e12) or land on the
    imaginary axis, where pyMOR's next least-squares solve fails on infinities.  So the plugin
    calls ``reduce(lambdas=..., maxit=1)`` ``maxit`` times, feeding each model's poles back in,
    and returns the iterate with the least in-band residual (stopping early when pyMOR fails).
    Initial poles: Gustavsen's recipe, complex pairs ``-b/100 +- j b`` with ``b``
    log-spaced over the band (one real pole ``-w2`` added for odd orders).

    Options: ``n_points`` (100), ``spacing`` ("log"), ``maxit`` (50).
    """

    name = "vf"
    option_spec = {
        "n_points": Option("int", lo=2, hi=100_000, help="frequency samples in the band"),
        "spacing": Option("str", choices=("log", "linear")),
        "maxit": Option("int", lo=1, hi=10_000),
    }
    description = "vector fitting of the band samples (pyMOR VectorFittingReductor; peers extra)"
    uses_band = True

    def reduce(
        self,
        plant: ct.LTI,
        order: int,
        band: Band | None = None,
        settings: Mapping[str, Any] | None = None,
    ) -> ct.StateSpace:
        opts = settings or {}
        n_points, spacing = int(opts.get("n_points", 100)), opts.get("spacing", "log")
        maxit = int(opts.get("maxit", 50))
        _check(plant, order)
        vf = pymor_attr("reductors.h2", "VectorFittingReductor", self.name)
        s, h = _band_samples(plant, band, self.name, n_points, spacing)
        w = s.imag
        beta = np.geomspace(w[0], w[-1], max(order // 2, 1))
        lam = _conjugate_closed(-beta / 100.0 + 1j * beta, order, w[-1])
        best: tuple[float, ct.StateSpace] | None = None
        for _ in range(maxit):
            try:
                with pymor_warnings(self.name):
                    rom = to_statespace(vf(s, h, conjugate=True).reduce(lambdas=lam, maxit=1,
                                                                        tol=0.0))
            except Exception:  # pyMOR's VF fails on poles that reach the imaginary axis
                break
            fit = np.asarray(rom(s), dtype=complex).reshape(-1)
            err = float(np.linalg.norm(h - fit))
            if not np.isfinite(err):
                break
            if best is None or err < best[0]:
                best = (err, rom)
            lam = np.linalg.eigvals(rom.A)
        if best is None:
            raise MorbenchError(
                "pyMOR's vector fitting failed at its first step in this band; widen the band "
                "or use another reducer (aaa)"
            )
        return best[1]


def _conjugate_closed(lam: np.ndarray, order: int, w_real: float) -> np.ndarray:
    """``order`` initial poles closed under conjugation: pairs, plus a real ``-w_real`` if odd."""
    out: list[complex] = []
    for p in lam:
        if len(out) + 2 <= order:
            out += [complex(p), complex(p).conjugate()]
    while len(out) < order:
        out.append(complex(-w_real * (1 + len(out))))
    return np.array(out)


class LoewnerReducer(_PyMORPeer):
    """Loewner-framework interpolation of the band samples, truncated to order r.

    Options: ``n_points`` (100), ``spacing`` ("log"), ``partitioning`` ("even-odd" or
    "half-half").
    """

    name = "loewner"
    option_spec = {
        "n_points": Option("int", lo=2, hi=100_000, help="frequency samples in the band"),
        "spacing": Option("str", choices=("log", "linear")),
        "partitioning": Option("str", choices=("even-odd", "half-half")),
    }
    description = "Loewner framework on the band samples (pyMOR LoewnerReductor; morbench[peers])"
    uses_band = True
    unstable_reason = "Loewner interpolation of band samples does not constrain the poles"

    def reduce(
        self,
        plant: ct.LTI,
        order: int,
        band: Band | None = None,
        settings: Mapping[str, Any] | None = None,
    ) -> ct.StateSpace:
        opts = settings or {}
        n_points, spacing = int(opts.get("n_points", 100)), opts.get("spacing", "log")
        partitioning = opts.get("partitioning", "even-odd")
        _check(plant, order)
        lw = pymor_attr("reductors.loewner", "LoewnerReductor", self.name)
        s, h = _band_samples(plant, band, self.name, n_points, spacing)
        try:
            with pymor_warnings(self.name):
                rom = lw(s, h, partitioning=partitioning, conjugate=True).reduce(r=int(order))
        except Exception as e:  # pyMOR's own failures must not end a benchmark run
            raise MorbenchError(
                f"pyMOR's Loewner reduction failed: {e}; try partitioning='half-half'"
            ) from None
        out = to_statespace(rom)
        if out.nstates != order:
            raise MorbenchError(
                f"the Loewner matrices have numerical rank {out.nstates} < {order} in this band; "
                "lower the order or widen the band"
            )
        return out
