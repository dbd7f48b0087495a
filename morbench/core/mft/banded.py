"""The modulation matrix ``C`` of Shen (1993) eq. 2.7 as a sparse banded matrix.

``C[m, m + i] = c_i`` (``i = 0..p``, ``c`` the binomial coefficients of the order-``p``
modulating functions) maps the ``K = M + p + 1`` Fourier integrals of a signal to its ``M + 1``
modulated values.  It has ``(M + 1)(p + 1)`` non-zeros; stored densely it is ``(M + 1) x K``
floats, 8.5 GB at ``M = 32,600`` (a 10^6-sample record's energy band), so it is kept sparse and
``C @ X`` costs ``O(M p)`` (a long record must not ask for a dense matrix).
"""

from __future__ import annotations

import numpy as np
from scipy import sparse

__all__ = ["modulation_matrix"]


def modulation_matrix(c: np.ndarray, rows: int) -> sparse.csr_array:
    """``C`` of shape ``(rows, rows + p)`` with ``C[m, m + i] = c[i]`` (eq. 2.7), sparse CSR.

    ``C @ X`` for a dense ``X`` of ``rows + p`` rows (real or complex) is a dense array, as
    with the dense matrix it replaces.
    """
    c = np.asarray(c, dtype=float)
    p = c.size - 1
    return sparse.diags_array(list(c), offsets=list(range(p + 1)), shape=(rows, rows + p),
                              format="csr")
