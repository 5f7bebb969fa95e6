"""The tensors of the composite laws: contracted forms equal the paper's index definitions.

Each reference below is written index by index from eq:N_composite / eq:M_composite and their
definitions (subsection "Inextensional limit"), independently of the production code.
"""

import numpy as np
import pytest

from activeshell.model import constitutive as law

I = np.eye(2)


@pytest.fixture
def curvature():
    rng = np.random.default_rng(7)
    b = rng.standard_normal((20, 2, 2))
    b = b + np.swapaxes(b, -1, -2)
    H, G = law.invariants(b)
    return b, H, G


def _delta(*pairs):
    """Product of Kronecker deltas over the given index pairs as a (2,2,2,2) array."""
    out = np.zeros((2, 2, 2, 2))
    for idx in np.ndindex(2, 2, 2, 2):
        out[idx] = np.prod([I[idx[i], idx[j]] for i, j in pairs])
    return out


def test_tensor_A_definition():
    A = 0.25 * (_delta((0, 2), (1, 3)) + _delta((0, 3), (1, 2))) + 0.5 * _delta((0, 1), (2, 3))
    assert np.allclose(law.tensor_A(), A, atol=1e-15)


def test_tensor_C_B_Ds_Db_definitions(curvature):
    b, H, G = curvature
    a = np.broadcast_to(I, b.shape)
    e = np.einsum
    sym = (e("...am,...bd->...abmd", a, b) + e("...ad,...bm->...abmd", a, b)
           + e("...bm,...ad->...abmd", a, b) + e("...bd,...am->...abmd", a, b))
    C = (8 * H[:, None, None, None, None] * law.tensor_A() - e("...ab,...md->...abmd", a, b)
         - 5 * e("...ab,...md->...abmd", b, a) - 1.5 * sym)
    assert np.allclose(law.tensor_C(b, H), C, atol=1e-13)
    B = (2 * (G - H**2)[:, None, None] * I + 6 * H[:, None, None] * b
         + 10 * e("...am,...bm->...ab", b, b))
    assert np.allclose(law.tensor_B(b, H, G), B, atol=1e-13)
    q = law.Q_TANGENT
    Ds = (G[:, None, None, None, None] * _delta((0, 2), (1, 3))
          - 4 * H[:, None, None, None, None] * e("...am,bd->...abmd", b, I)
          - e("...am,...bd->...abmd", b, b) - 3 * e("am,...dg,...bg->...abmd", I, b, b))
    assert np.allclose(law.Ds_contract_Q(b, H, G), e("...abmd,md->...ab", Ds, q), atol=1e-13)
    Db = (H[:, None, None, None, None] * (_delta((0, 2), (1, 3)) + _delta((1, 2), (0, 3)))
          + e("...ab,...md->...abmd", a, b) - 0.75 * sym)
    assert np.allclose(law.Db_contract_Q(b, H), e("...abmd,md->...ab", Db, q), atol=1e-13)


def test_nematic_tension_is_half_the_metric():
    # Q = diag(1/6, 1/6, -1/3) -> 𝒬 = Q_tangent - a Q_33 = ½ a (DESIGN.md)
    assert np.allclose(law.nematic_Q(), 0.5 * I)
