"""Helpers for the F-18 tests."""

import numpy as np


def relerr(a, b):
    """max |a - b| / max |b|."""
    a, b = np.asarray(a, complex), np.asarray(b, complex)
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))
