"""pyMOR's log warnings (its loggers do not propagate) become MorbenchWarnings on the result and
the results row.  Needs the ``peers`` extra; CI's second venv runs these."""

from __future__ import annotations

import logging
import warnings

import pytest

pytest.importorskip("pymor")

from morbench_cases.scale import heat_rod  # noqa: E402
from pymor.core.defaults import set_defaults  # noqa: E402
from pymor.core.logger import getLogger  # noqa: E402

import morbench  # noqa: E402
from morbench.core.errors import MorbenchWarning  # noqa: E402
from morbench.core.plants import SparsePlant  # noqa: E402
from morbench.reduction import cases  # noqa: E402
from morbench.reduction.harness import computed_rows  # noqa: E402
from morbench.reduction.pymor_bridge import pymor_warnings  # noqa: E402
from morbench.studies.scale_results import ScalePlant, scale_rows  # noqa: E402

ADI_MAXITER = "pymor.solvers.matrix_equations.adi.ADILyapunovSolver.adi_maxiter"


@pytest.fixture
def short_adi():
    """pyMOR's low-rank ADI stopped after 10 steps (its default is 500), restored after."""
    set_defaults({ADI_MAXITER: 10})
    yield
    set_defaults({ADI_MAXITER: 500})


def _rod() -> SparsePlant:  # 1,200 states: above pyMOR's dense-solver size (1,000), so ADI
    return SparsePlant(*heat_rod(1200), max_dense_mb=1.0)


def test_irka_stopped_at_maxit_1_says_so_on_the_result_and_the_row():
    h3 = cases.get("H3")
    with pytest.warns(MorbenchWarning, match="did not converge in 1 iteration"):
        res = morbench.reduce(h3.plant, 3, "irka", maxit=1, return_result=True)
    assert res.converged is False and res.iterations == 1
    assert any("did not converge in 1 iteration" in w for w in res.warnings)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", MorbenchWarning)
        row, = computed_rows(h3, "irka", [h3.band("default")], options={"maxit": 1})
    assert "warning: irka: pyMOR's IRKA did not converge in 1 iteration" in row["note"]
    assert row["ser_f_db"] == row["ser_f_db"]  # scored (not NaN): a warning, not a failure


def test_irka_converged_carries_no_warning():
    h3 = cases.get("H3")
    with warnings.catch_warnings():
        warnings.simplefilter("error", MorbenchWarning)
        res = morbench.reduce(h3.plant, 3, "irka", return_result=True)
    assert res.converged is True and res.warnings == []


def test_adi_non_convergence_reaches_the_bt_result(short_adi):
    with pytest.warns(MorbenchWarning, match="ADI steps"):
        res = morbench.reduce(_rod(), 6, "bt", return_result=True)
    adi = [w for w in res.warnings if "ADILyapunovSolver" in w]
    assert adi and all(w.startswith("bt: pyMOR ") and "after 10 ADI steps" in w for w in adi)


def test_adi_non_convergence_reaches_the_scale_peer_rows(short_adi):
    member = ScalePlant("rod-1200", "heat rod", _rod, 6, morbench.core.bands.Band(0.01, 1.0,
                                                                                  "band"))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", MorbenchWarning)
        rows, _ = scale_rows([member], [], peers=True)
    by = {r["model"]: r for r in rows}
    bt_note = by["pyMOR BTReductor"]["note"]
    assert bt_note.startswith("warning: pymor-bt: pyMOR solvers.matrix_equations.adi")
    assert "after 10 ADI steps" in bt_note


def test_the_capture_is_scoped_to_the_call():
    """Inside: records at WARNING and above (also of loggers made inside the block, which
    pyMOR's getLogger resets) become MorbenchWarnings, INFO is dropped, pyMOR prints nothing.
    After: every pyMOR logger has its own handlers back and levels are untouched."""
    before = {n: (list(lg.handlers), lg.level) for n, lg in logging.root.manager.loggerDict.items()
              if n.startswith("pymor") and isinstance(lg, logging.Logger)}
    with pytest.warns(MorbenchWarning) as seen:
        with pymor_warnings("probe") as said:
            getLogger("pymor.morbench_probe.made_inside").warning("made  inside\nthe block")
            getLogger("pymor.morbench_probe.made_inside").info("chatter")
            getLogger("pymor.morbench_probe.made_inside").error("an error")
    assert said == ["probe: pyMOR morbench_probe.made_inside: made inside the block",
                    "probe: pyMOR morbench_probe.made_inside: an error"]
    assert [str(w.message) for w in seen if issubclass(w.category, MorbenchWarning)] == said
    after = {n: (list(lg.handlers), lg.level) for n, lg in logging.root.manager.loggerDict.items()
             if n in before}
    assert after == before
    made = logging.getLogger("pymor.morbench_probe.made_inside")
    assert made.handlers and all(type(h).__name__ != "_Collect" for h in made.handlers)
    with warnings.catch_warnings():  # outside a block pyMOR's records are pyMOR's business
        warnings.simplefilter("error", MorbenchWarning)
        made.handlers = [logging.NullHandler()]
        made.warning("outside")
