"""The loop reaches the tanks' physics by itself once the catalogue is the tanks' own effects.

On the real cascaded tanks (../shared/data, skipped without it), ``iterate`` restricted to
``sqrt_outflow`` and ``overflow`` must add both, in that order, keep both in the backward check
and score better on the *validation* record than the loop's linear stand-in (the lag, 20.13 dB):
the stop at the estimated noise ceiling, a lower bound on a nonlinear record, needs one more
ranking that finds nothing significant (docs/realdata.md).  Measured: 20.49 / 19.56 dB, then
27.19 / 24.83 dB (estimation / validation); the tolerance below is 1.5 dB under the latter.
"""

from pathlib import Path

import pytest

from morbench.diagnosis.iterate import iterate
from morbench.diagnosis.realdata_study import linear_start, load_dataset

DATA = Path(__file__).resolve().parents[3] / "shared" / "data"


@pytest.mark.skipif(not (DATA / "cascaded-tanks.csv").is_file(),
                    reason="shared cascaded-tanks data not present")
@pytest.mark.slow  # the whole loop on the real tanks
def test_restricted_loop_names_the_square_root_outflow_then_the_overflow():
    est, val = load_dataset("cascaded-tanks", DATA)
    res = iterate(est, linear_start(est, 2), kinds=["sqrt_outflow", "overflow"],
                  intersample="zoh", validate=val)
    kinds = [s["kind"] for s in res["steps"]]
    assert kinds[:2] == ["sqrt_outflow", "overflow"], kinds
    assert {e["kind"] for e in res["model"]["effects"]} == {"sqrt_outflow", "overflow"}
    val_db = res["steps"][1]["validation"]["ser_db"]
    assert val_db > 23.3, val_db  # above the loop's lag (20.13) and the by-hand path (23.26)
