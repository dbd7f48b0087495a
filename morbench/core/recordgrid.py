"""The resolving frequency and modulating index of a synthesized record (Shen §3.2).

A record of ``n_samples`` samples at ``fs`` Hz, modulated up to the bandwidth ``wb`` rad/s,
resolves ``w0 = 2 pi fs / N`` and reaches the modulating index ``M = floor(wB / w0)``: the
quantities a reduction case's ``[awls.<band>]`` settings
(:class:`morbench.reduction.cases.RecordSettings`) and the MFT methods' own settings
(:class:`morbench.core.mft.reduction.MFTSettings`) both derive.
"""

from __future__ import annotations

import math

__all__ = ["RecordGrid"]


class RecordGrid:
    """The derived quantities of a record with fields ``fs``, ``n_samples`` and ``wb`` (a
    mixin of the frozen dataclasses that hold them)."""

    fs: float
    n_samples: int
    wb: float

    @property
    def w0(self) -> float:
        """Resolving frequency w0 = 2*pi*Fs/N (rad/s)."""
        return 2.0 * math.pi * self.fs / self.n_samples

    @property
    def M(self) -> int:
        """Maximum modulating index M = floor(wB / w0)."""
        return int(math.floor(self.wb / self.w0 + 1e-9))
