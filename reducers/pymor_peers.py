"""Peer methods from pyMOR (optional extra ``pip install 'morbench[peers]'``).

* ``irka`` — H2-optimal reduction by IRKA (Gugercin, Antoulas and Beattie 2008),
  :class:`pymor.reductors.h2.IRKAReductor`, started from the balanced truncation of the same
  order (deterministic; option ``init="random"`` uses pyMOR's seeded random start).  Band-blind.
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
``reduce`` raises :class:`morbench.errors.MorbenchError` naming the install command.
"""

from __future__ import annotations

import importlib
import importlib.util
from typing import Any, ClassVar

import control as ct
import numpy as np

from morbench.bands import Band, resolve_band
from morbench.errors import MorbenchError
from morbench.plugins import Option, ReducerBase
from morbench.score import frequency_grid, frequency_response
from morbench.systems import as_ss, check_plant, system_order

__all__ = ["IRKAReducer", "LoewnerReducer", "VectorFittingReducer", "PYMOR_AVAILABLE"]

INSTALL_HINT = "pip install 'morbench[peers]'"


def _find_pymor() -> tuple[bool, str]:
    try:
        found = importlib.util.find_spec("pymor") is not None
    except (ImportError, ValueError):  # pragma: no cover - broken installs
        found = False
    return (True, "") if found else (False, f"pyMOR is not installed: {INSTALL_HINT}")


PYMOR_AVAILABLE, _REASON = _find_pymor()


def _pymor(module: str, attr: str, reducer: str) -> Any:
    """Import ``pymor.<module>.<attr>`` or raise the plugin's 'unavailable' error."""
    try:
        mod = importlib.import_module(f"pymor.{module}")
    except ImportError as e:
        raise MorbenchError(
            f"reducer '{reducer}' is unavailable (pyMOR could not be imported: {e}): {INSTALL_HINT}"
        ) from None
    if not hasattr(mod, attr):
        raise MorbenchError(
            f"reducer '{reducer}' is unavailable: the installed pyMOR has no {module}.{attr}; "
            "upgrade with pip install -U pymor"
        )
    try:  # keep pyMOR's INFO logging out of the benchmark's output
        from pymor.core.logger import set_log_levels

        set_log_levels({"pymor": "WARNING"})
    except ImportError:  # pragma: no cover
        pass
    return getattr(mod, attr)


def _check(plant: ct.LTI, order: int) -> int:
    check_plant(plant)
    n = system_order(plant)
    if not isinstance(order, int | np.integer) or not 1 <= order < n:
        raise MorbenchError(
            f"order must be an integer between 1 and {n - 1} for this {n}-state plant, got {order}"
        )
    return n


def _to_ct(rom: Any) -> ct.StateSpace:
    """A pyMOR LTIModel as a python-control StateSpace (descriptor E folded into A, B)."""
    a, b, c, d, e = rom.to_abcde_matrices(format="dense")
    a, b, c = (np.real_if_close(np.asarray(m)) for m in (a, b, c))
    d = np.zeros((c.shape[0], b.shape[1])) if d is None else np.real_if_close(np.asarray(d))
    if e is not None:
        e = np.real_if_close(np.asarray(e))
        try:
            a, b = np.linalg.solve(e, a), np.linalg.solve(e, b)
        except np.linalg.LinAlgError:
            raise MorbenchError(
                "the reduced descriptor model has a singular E (an improper part); try a lower "
                "order"
            ) from None
    if any(np.iscomplexobj(m) for m in (a, b, c, d)):
        raise MorbenchError("pyMOR returned a complex model; this plugin needs a real one")
    return ct.ss(np.asarray(a, float), np.asarray(b, float), np.asarray(c, float),
                 np.asarray(d, float))


def _band_samples(
    plant: ct.LTI, band: Band | None, case: Any, name: str, n_points: int, spacing: str
) -> tuple[np.ndarray, np.ndarray]:
    b = resolve_band(band, case, name)
    w = frequency_grid(b, n_points, spacing)
    return 1j * w, frequency_response(plant, w)


class _PyMORPeer(ReducerBase):
    needs = "plant"
    #: False when pyMOR cannot be found; ``reduce`` then raises MorbenchError.
    available: ClassVar[bool] = PYMOR_AVAILABLE
    unavailable_reason: ClassVar[str] = _REASON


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

    def reduce(
        self,
        plant: ct.LTI,
        order: int,
        *,
        band: Band | None = None,
        case: Any = None,
        tol: float = 1e-6,
        maxit: int = 100,
        init: str = "bt",
        **options: Any,
    ) -> ct.StateSpace:
        self.reject_options(options)
        _check(plant, order)
        if init not in ("bt", "random"):
            raise MorbenchError(f"init must be 'bt' or 'random', got {init!r}")
        irka = _pymor("reductors.h2", "IRKAReductor", self.name)
        lti = _pymor("models.iosys", "LTIModel", self.name)
        s = as_ss(plant)
        fom = lti.from_matrices(np.asarray(s.A), np.asarray(s.B), np.asarray(s.C),
                                np.asarray(s.D))
        if init == "bt":
            r0 = ct.balred(s, order, method="truncate")
            rom0: Any = lti.from_matrices(np.asarray(r0.A), np.asarray(r0.B), np.asarray(r0.C))
        else:
            rom0 = int(order)
        try:
            rom = irka(fom).reduce(rom0, tol=tol, maxit=int(maxit))
        except Exception as e:  # pyMOR's own failures must not end a benchmark run
            raise MorbenchError(f"pyMOR's IRKA failed: {e}; try init='random'") from None
        out = _to_ct(rom)
        # IRKA interpolates the strictly proper part; keep the plant's feedthrough
        return ct.ss(out.A, out.B, out.C, np.asarray(s.D))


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
        *,
        band: Band | None = None,
        case: Any = None,
        n_points: int = 100,
        spacing: str = "log",
        maxit: int = 50,
        **options: Any,
    ) -> ct.StateSpace:
        self.reject_options(options)
        _check(plant, order)
        if not isinstance(maxit, int) or maxit < 1:
            raise MorbenchError(f"maxit must be a positive integer, got {maxit!r}")
        vf = _pymor("reductors.h2", "VectorFittingReductor", self.name)
        s, h = _band_samples(plant, band, case, self.name, n_points, spacing)
        w = s.imag
        beta = np.geomspace(w[0], w[-1], max(order // 2, 1))
        lam = _conjugate_closed(-beta / 100.0 + 1j * beta, order, w[-1])
        best: tuple[float, ct.StateSpace] | None = None
        for _ in range(maxit):
            try:
                rom = _to_ct(vf(s, h, conjugate=True).reduce(lambdas=lam, maxit=1, tol=0.0))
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
        *,
        band: Band | None = None,
        case: Any = None,
        n_points: int = 100,
        spacing: str = "log",
        partitioning: str = "even-odd",
        **options: Any,
    ) -> ct.StateSpace:
        self.reject_options(options)
        _check(plant, order)
        if partitioning not in ("even-odd", "half-half"):
            raise MorbenchError(
                f"partitioning must be 'even-odd' or 'half-half', got {partitioning!r}"
            )
        lw = _pymor("reductors.loewner", "LoewnerReductor", self.name)
        s, h = _band_samples(plant, band, case, self.name, n_points, spacing)
        try:
            rom = lw(s, h, partitioning=partitioning, conjugate=True).reduce(r=int(order))
        except Exception as e:  # pyMOR's own failures must not end a benchmark run
            raise MorbenchError(
                f"pyMOR's Loewner reduction failed: {e}; try partitioning='half-half'"
            ) from None
        out = _to_ct(rom)
        if out.nstates != order:
            raise MorbenchError(
                f"the Loewner matrices have numerical rank {out.nstates} < {order} in this band; "
                "lower the order or widen the band"
            )
        return out
