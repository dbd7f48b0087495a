"""Gilbert's realization check (morbench.core.realization, §5.3.5) against python-control."""

import control as ct
import numpy as np
import pytest

from morbench.core.errors import MorbenchError
from morbench.core.mft.constrained import constrained_awls
from morbench.core.realization import gilbert_realization
from morbench.identification.f18.case import load_case

W = 1j * np.logspace(-2, 1.5, 40)


def _common_den_tf(sys):
    """H = C adj(sI - A) B / det(sI - A), every entry over det(sI - A) (no cancellation)."""
    A, B, C = (np.asarray(x) for x in (sys.A, sys.B, sys.C))
    den = np.poly(A)
    n = A.shape[0]
    p, m = C.shape[0], B.shape[1]
    # numerator coefficients by interpolation at n + 1 points (exact for degree <= n - 1)
    s = np.exp(2j * np.pi * np.arange(n + 1) / (n + 1)) * 2.0
    vals = np.array([C @ np.linalg.solve(si * np.eye(n) - A, B) * np.polyval(den, si) for si in s])
    V = np.vander(s, n + 1)
    coef = np.linalg.solve(V, vals.reshape(n + 1, -1)).real.reshape(n + 1, p, m)
    return ct.tf([[list(coef[:, k, j]) for j in range(m)] for k in range(p)],
                 [[list(den)] * m] * p)


def test_nasa_b1_residues_rank_one_and_four_states():
    sys = load_case("f18-lateral").state_space()
    H = _common_den_tf(sys)
    g = gilbert_realization(H)
    assert g.all_rank_one and g.order == 4
    err = np.max(np.abs(g.realization(W) - sys(W))) / np.max(np.abs(sys(W)))
    assert err < 1e-9
    assert np.allclose(np.sort_complex(g.realization.poles()), np.sort_complex(sys.poles()))


def test_printed_b2_is_rank_one_only_to_its_precision():
    # B.4-B.5 are rounded to 4 decimals: exactly, each residue has a second singular value
    # ~3e-5 (an 8-state realization); at the precision of the printed digits it is rank one
    H = load_case("f18-lateral").published_tf()
    exact = gilbert_realization(H, precision=1e-8)
    assert exact.order == 8
    g = gilbert_realization(H, precision=1e-4)
    assert g.all_rank_one and g.order == 4
    assert np.max(np.abs(g.realization(W) - H(W))) < 1e-4 * np.max(np.abs(H(W)))


def test_identified_b2_model_realizes_with_four_states(lateral):
    # the Algorithm 7 estimate from noise-free data: rank-one residues, a 4-state realization
    c, df = lateral
    r = constrained_awls(df.t, df[c.inputs], df[c.outputs], 4, M=10)
    g = gilbert_realization(r.to_tf(), precision=1e-4)
    assert g.all_rank_one and g.order == 4


def test_rank_two_residue_agrees_with_minreal():
    # H = R1/(s+1) + R2/(s+2) + R3/(s+3), R1 of rank 2: the minimal order is 2 + 1 + 1 = 4
    R = [np.array([[1.0, 0.0], [0.0, 2.0]]), np.outer([1, 2], [1, -1]), np.outer([0.5, 1], [2, 1])]
    poles = [-1.0, -2.0, -3.0]
    den = np.poly(poles)
    num = np.zeros((2, 2, 3))
    for Ri, pi in zip(R, poles, strict=True):
        num += Ri[:, :, None] * np.poly([q for q in poles if q != pi])[None, None, :]
    H = ct.tf([[list(num[k, j]) for j in range(2)] for k in range(2)], [[list(den)] * 2] * 2)
    g = gilbert_realization(H)
    assert g.ranks.tolist() == [1, 1, 2] or sorted(g.ranks.tolist()) == [1, 1, 2]
    assert g.order == ct.minreal(ct.ss(H), verbose=False).nstates == 4
    assert np.max(np.abs(g.realization(W) - H(W))) < 1e-10


def test_direct_term_kept():
    H = ct.tf([[[2.0, 3.0, 1.0]], [[1.0, 1.0]]], [[[1.0, 3.0, 2.0]], [[1.0, 3.0, 2.0]]])
    g = gilbert_realization(H)
    assert np.allclose(np.asarray(g.realization.D), [[2.0], [0.0]])
    assert np.max(np.abs(g.realization(W) - H(W))) < 1e-10


def test_refusals():
    different = ct.tf([[[1.0], [1.0]]], [[[1.0, 1.0], [1.0, 2.0]]])
    with pytest.raises(MorbenchError, match="common denominator"):
        gilbert_realization(different)
    repeated = ct.tf([[[1.0]]], [[[1.0, 2.0, 1.0]]])
    with pytest.raises(MorbenchError, match="repeated pole"):
        gilbert_realization(repeated)
    with pytest.raises(MorbenchError, match="precision must be"):
        gilbert_realization(ct.tf([1.0], [1.0, 1.0]), precision=-1)
