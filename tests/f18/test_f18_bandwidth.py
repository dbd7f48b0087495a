"""Table 5.4 in kind at a small count: AWLS with the stability constraint is always stable and
its S/E varies less over Fb than plain LS's (the thesis' claim), on two bandwidths."""

import numpy as np

from morbench.identification.f18 import bandwidth


def test_awls_less_sensitive_than_ls(monkeypatch):
    monkeypatch.setattr(bandwidth, "FB_HZ", (0.3, 1.0))
    tab = bandwidth.bandwidth_table(runs=3)
    aw = tab[tab.method == "AWLS constrained"]
    ls = tab[tab.method == "LS"]
    assert (aw["stable share"] == 1.0).all()
    assert aw["median S/E [dB]"].min() > ls["median S/E [dB]"].min()
    assert np.ptp(aw["median S/E [dB]"]) < 10
    assert set(tab["thesis"]) <= {"stable", "unstable"} and len(tab) == 8
