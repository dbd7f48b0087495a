"""The effects' standard errors cover the truth about as often as they claim.

A smaller version of the docs/intersample.md coverage table: 20 seeded noise realizations of
two demos on their first 2000 samples.  Bounds, looser than the table's (55-80 % and >= 96 %)
for 20 runs: +/-1 sigma covers 40-95 %, +/-3 sigma at least 90 %."""

import pytest

from morbench.diagnosis.coverage import coverage


@pytest.mark.parametrize("name", ["f18_delay", "f18_actuator"])
def test_one_and_three_sigma_cover_the_truth(name):
    c = coverage(name, runs=20, n=2000, seed=77)
    assert 0.40 <= c.within1 <= 0.95, c
    assert c.within3 >= 0.90, c
    assert c.rms_error < 3 * c.mean_sd, c
