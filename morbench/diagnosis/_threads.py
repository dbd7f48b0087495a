"""Compatibility import: the BLAS thread limit lives in :mod:`morbench.core.threads`."""

from morbench.core.threads import single_threaded_blas

__all__ = ["single_threaded_blas"]
