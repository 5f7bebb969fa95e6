"""Composite constitutive laws of the thin viscous active shell, one function per term.

All tensors are components in the local orthonormal frame of each quadrature point, so the metric
is ``a = I`` and index placement is immaterial. Shapes: scalars ``(ne, nq)``, second-order tensors
``(ne, nq, 2, 2)``, fourth-order ``(ne, nq, 2, 2, 2, 2)``. The nematic active tensor is
``Q = diag(1/6, 1/6, -1/3)`` (section "Numerical illustration"), hence ``𝒬 = ½ a``.
"""

from __future__ import annotations

import numpy as np

I2 = np.eye(2)
Q_TANGENT = I2 / 6.0      # Q_{αβ}
Q_NORMAL = -1.0 / 3.0     # Q_33


def invariants(b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mean and Gaussian curvature ``H = ½ tr b``, ``G = det b`` (sphere: H = -1/R, G = 1/R²)."""
    H = 0.5 * (b[..., 0, 0] + b[..., 1, 1])
    G = b[..., 0, 0] * b[..., 1, 1] - b[..., 0, 1] * b[..., 1, 0]
    return H, G


def tensor_A() -> np.ndarray:
    """``𝒜^{αβμδ} = ¼(a^{αμ}a^{βδ} + a^{αδ}a^{βμ}) + ½ a^{αβ}a^{μδ}`` (after eq:Nab_membrane)."""
    d = I2
    return (0.25 * (np.einsum("am,bd->abmd", d, d) + np.einsum("ad,bm->abmd", d, d))
            + 0.5 * np.einsum("ab,md->abmd", d, d))


def _outer(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a^{αβ} b^{μδ}`` as a (…,2,2,2,2) array."""
    return a[..., :, :, None, None] * b[..., None, None, :, :]


def _sym4(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a^{αμ}b^{βδ} + a^{αδ}b^{βμ} + a^{βμ}b^{αδ} + a^{βδ}b^{αμ}`` for (…,2,2) tensors."""
    t = a[..., :, None, :, None] * b[..., None, :, None, :]   # a^{αμ} b^{βδ} at [α, β, μ, δ]
    t = t + np.swapaxes(t, -1, -2)                             # + a^{αδ} b^{βμ}
    return t + np.swapaxes(t, -3, -4)                          # + the same with α <-> β


def tensor_C(b: np.ndarray, H: np.ndarray) -> np.ndarray:
    """``C = 8H𝒜 - a⊗b - 5 b⊗a - 3/2 (a b + a b + a b + a b)`` ("Inextensional limit")."""
    a = np.broadcast_to(I2, b.shape)
    return (8.0 * H[..., None, None, None, None] * tensor_A()
            - _outer(a, b) - 5.0 * _outer(b, a) - 1.5 * _sym4(a, b))


def tensor_B(b: np.ndarray, H: np.ndarray, G: np.ndarray) -> np.ndarray:
    """``B^{αβ} = 2(G - H²) a^{αβ} + 6H b^{αβ} + 10 b^α_μ b^{βμ}``."""
    bb = np.matmul(b, np.swapaxes(b, -1, -2))
    return 2.0 * (G - H**2)[..., None, None] * I2 + 6.0 * H[..., None, None] * b + 10.0 * bb


def Ds_contract_Q(b: np.ndarray, H: np.ndarray, G: np.ndarray) -> np.ndarray:
    """``D_s^{αβμδ} Q_{μδ}`` with ``D_s = G a^{αμ}a^{βδ} - 4H b^{αμ}a^{βδ} - b^{αμ}b^{βδ}
    - 3 a^{αμ} b^{δγ} b^β_γ``, i.e. ``G Q - 4H bQ - b Q bᵀ - 3 Q b bᵀ``."""
    q = Q_TANGENT
    bt = np.swapaxes(b, -1, -2)
    return (G[..., None, None] * q - 4.0 * H[..., None, None] * np.matmul(b, q)
            - np.matmul(np.matmul(b, q), bt) - 3.0 * np.matmul(q, np.matmul(b, bt)))


def Db_contract_Q(b: np.ndarray, H: np.ndarray) -> np.ndarray:
    """``D_b^{αβμδ} Q_{μδ}`` with ``D_b = H(a^{αμ}a^{βδ} + a^{βμ}a^{αδ}) + a^{αβ}b^{μδ}
    - ¾(a^{αμ}b^{βδ} + a^{αδ}b^{βμ} + a^{βμ}b^{αδ} + a^{βδ}b^{αμ})``, i.e.
    ``H(Q + Qᵀ) + (b:Q) a - ¾(Q bᵀ + Qᵀ bᵀ + b Qᵀ + b Q)``."""
    q = Q_TANGENT
    bt = np.swapaxes(b, -1, -2)
    bq = np.einsum("...md,md->...", b, q)
    return (H[..., None, None] * (q + q.T) + bq[..., None, None] * I2
            - 0.75 * (np.matmul(q, bt) + np.matmul(q.T, bt) + np.matmul(b, q.T)
                      + np.matmul(b, q)))


def nematic_Q() -> np.ndarray:
    """``𝒬^{αβ} = a^{αμ}a^{βδ}Q_{μδ} - a^{αβ} Q_33`` (= ½ a for the isotropic nematic Q)."""
    return Q_TANGENT - Q_NORMAL * I2


# --- passive moduli --------------------------------------------------------------------------

def stretching_modulus(mu: float, T: np.ndarray) -> np.ndarray:
    """N = 4 μ T 𝒜:Δ (eq:N_composite): returns the fourth-order modulus."""
    return 4.0 * mu * T[..., None, None, None, None] * tensor_A()


def bending_modulus(mu: float, T: np.ndarray) -> np.ndarray:
    """M = μ T³/3 𝒜:Ω (eq:M_composite)."""
    return mu * T[..., None, None, None, None] ** 3 / 3.0 * tensor_A()


def cross_modulus(mu: float, T: np.ndarray, b: np.ndarray, H: np.ndarray) -> np.ndarray:
    """N ∋ μ T³/12 C:Ω (eq:N_composite)."""
    return mu * T[..., None, None, None, None] ** 3 / 12.0 * tensor_C(b, H)


def max_principal_curvature(H: np.ndarray, G: np.ndarray) -> np.ndarray:
    """``κ_max = |H| + sqrt(H² - G)``: the largest principal curvature in magnitude."""
    return np.abs(H) + np.sqrt(np.maximum(H * H - G, 0.0))


def curvature_limit_factor(T: np.ndarray, H: np.ndarray, G: np.ndarray, limit: float
                           ) -> np.ndarray:
    """``min(1, limit / (T κ_max))``: the factor that brings ``T κ_max`` down to ``limit``."""
    kappa = max_principal_curvature(H, G)
    with np.errstate(divide="ignore"):
        return np.minimum(1.0, np.where(kappa > 0, limit / (T * kappa), 1.0))


# --- active and turnover resultants ----------------------------------------------------------

def turnover_rate(T: np.ndarray, k_d: float, v_p: float) -> np.ndarray:
    """``k_d - v_p/T``: positive when the cortex is thicker than the flat steady state."""
    return k_d - v_p / T


def turnover_tension(mu, T, k_d, v_p) -> np.ndarray:
    """N ∋ 2 μ T a (k_d - v_p/T) (eq:Nab_membrane, eq:N_composite)."""
    return (2.0 * mu * T * turnover_rate(T, k_d, v_p))[..., None, None] * I2


def contractile_tension(T, zeta) -> np.ndarray:
    """N ∋ T 𝒬 ζ (eq:N_composite)."""
    return (T * zeta)[..., None, None] * nematic_Q()


def turnover_curvature_tension(mu, T, k_d, v_p, b, H, G) -> np.ndarray:
    """N ∋ μ T³/12 B (k_d - v_p/T) (eq:N_composite)."""
    return (mu * T**3 / 12.0 * turnover_rate(T, k_d, v_p))[..., None, None] * tensor_B(b, H, G)


def active_curvature_tension(T, zeta, b, H, G) -> np.ndarray:
    """N ∋ T³/12 ζ D_s:Q (eq:N_composite)."""
    return (T**3 / 12.0 * zeta)[..., None, None] * Ds_contract_Q(b, H, G)


def turnover_moment(mu, T, k_d, v_p, b, H) -> np.ndarray:
    """M ∋ μ T³/12 (6H a + 4b)(k_d - v_p/T) (eq:M_composite)."""
    coef = (mu * T**3 / 12.0 * turnover_rate(T, k_d, v_p))[..., None, None]
    return coef * (6.0 * H[..., None, None] * I2 + 4.0 * b)


def active_moment(T, zeta, b, H) -> np.ndarray:
    """M ∋ T³/12 ζ D_b:Q (eq:M_composite)."""
    return (T**3 / 12.0 * zeta)[..., None, None] * Db_contract_Q(b, H)


# --- elastic bending (Helfrich, zero spontaneous curvature; not in the paper) ----------------

def elastic_bending_energy_density(k_b: float, H: np.ndarray) -> np.ndarray:
    """``W = k_b/2 (2H)²`` per unit area: the energy ``E = ∫ W dA`` (docs/model.md §8)."""
    return 0.5 * k_b * (2.0 * H) ** 2


def elastic_bending_tension(k_b: float, b: np.ndarray, H: np.ndarray) -> np.ndarray:
    """N ∋ k_b [(2H)²/2 a - 2(2H) b] = 2 ∂W/∂a_αβ + W a^αβ (docs/model.md §8)."""
    two_h = (2.0 * H)[..., None, None]
    return k_b * (0.5 * two_h**2 * I2 - 2.0 * two_h * b)


def elastic_bending_moment(k_b: float, H: np.ndarray) -> np.ndarray:
    """M ∋ k_b (2H) a = ∂W/∂b_αβ (docs/model.md §8)."""
    return (k_b * 2.0 * H)[..., None, None] * I2
