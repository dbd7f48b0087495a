"""Single-threaded BLAS for the many small dense solves of the estimators.

A multi-threaded OpenBLAS spends longer synchronizing its threads than computing on the small
matrices of an MFT regression or an output-error fit (measured 3x slower for the AWLS reducer
and ~30x for the diagnosis fits on this 2-core machine).  :func:`single_threaded_blas` limits
every BLAS library loaded in the process to one thread for the duration of a ``with`` block,
through threadpoolctl (scikit-learn's tool for this), and restores the previous setting.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from functools import cache

__all__ = ["single_threaded_blas"]


@cache
def _controller():  # inspecting the loaded libraries costs ~1 ms: do it once
    from threadpoolctl import ThreadpoolController

    return ThreadpoolController()


@contextlib.contextmanager
def single_threaded_blas() -> Iterator[None]:
    """``with single_threaded_blas(): ...`` runs the block with one BLAS thread."""
    with _controller().limit(limits=1, user_api="blas"):
        yield
