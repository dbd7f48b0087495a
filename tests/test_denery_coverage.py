"""The combined algorithm's +/- (eq. 2.32, white output noise) covers the truth about as often
as it claims: Monte Carlo over 40 seeded C-8 records."""

import numpy as np

from morbench.identification.bench import C8_THETA, record
from morbench.identification.registry import get_identifier


def test_95_percent_intervals_cover_about_95_percent():
    hits = []
    for s in range(40):
        t, u, y, _ = record(3000 + s, 0.005)
        r = get_identifier("combined").identify(t, u, y, 2)
        hits.append(np.abs(r.params - C8_THETA) < 1.96 * r.std())
    cover = np.mean(hits, axis=0)
    # 40 runs: a 95 % interval's coverage has a binomial std of 3.4 %
    assert np.all(cover >= 0.85), cover
    assert 0.88 <= cover.mean() <= 1.0, cover
