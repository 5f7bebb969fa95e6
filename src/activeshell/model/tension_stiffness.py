"""The geometric stiffness of the in-plane active tension: how its load changes as the surface
moves, for a linearly implicit surface update (docs/model.md §7.4).

An isotropic tension ``N = τ a`` loads the velocity dofs with ``f_i = ∫ τ div_s φ_i dA``, the
first variation of ``∫ τ dA`` (τ carried by the material points). Its derivative along a
displacement is the second variation of the area element,

    d²(dA)[u, v] = (div_s u)(div_s v) - Σ_αβ (e_α·∂_β u)(e_β·∂_α v) + Σ_α (n·∂_α u)(n·∂_α v),

exact for the quadrature-discretised area (it is the Hessian of ``|x_,1 × x_,2|``). Evaluating
the load at ``x + Δt U`` to first order adds ``Δt ∫ τ d²(dA)[U, δU]`` to the operator: the normal
part ``τ |∇_s(U·n)|²`` is what damps the short tension-driven modes that limit the explicit
update's step (docs/model.md §7.3).
"""

from __future__ import annotations

import numpy as np

from activeshell.enums import Resultant
from activeshell.fem.element_geometry import ElementGeometry
from activeshell.model.operator import ACTIVE_TERMS


def tension_stiffness(geo: ElementGeometry, tension: np.ndarray) -> np.ndarray:
    """``K_τ (ne, 18, 18)``, the element Hessian of ``∫ τ dA`` in the velocity dofs (``3 a + i``);
    ``tension (ne, nq)`` is τ at the quadrature points.

    With ``t_αβ = e_α·∂_β u`` and ``n_β = n·∂_β u``, d²(dA) = t11 t22 + t22 t11 − t12 t21 − t21 t12
    + n1² + n2² (the module docstring's form). For P2 shape gradients ``φ_a,β`` its two parts are
    Kronecker products: ``(φ_a,1 φ_b,2 − φ_a,2 φ_b,1)(e1 ⊗ e2 − e2 ⊗ e1)_ij`` and
    ``(∇φ_a · ∇φ_b)(n ⊗ n)_ij``, so K_τ is one small matrix product per element."""
    e, n, dphi = geo.frames, geo.normals, geo.dp2   # (ne,nq,3,2), (ne,nq,3), (ne,nq,6,2)
    ne, nq = tension.shape
    cross = dphi[..., :, None, 0] * dphi[..., None, :, 1]
    tangential = e[..., :, None, 0] * e[..., None, :, 1]
    scalars = np.stack([cross - cross.transpose(0, 1, 3, 2),
                        np.matmul(dphi, dphi.transpose(0, 1, 3, 2))], axis=2)   # (ne,nq,2,6,6)
    tensors = np.stack([tangential - tangential.transpose(0, 1, 3, 2),
                        n[..., :, None] * n[..., None, :]], axis=2)           # (ne,nq,2,3,3)
    scalars *= (geo.weights * tension)[..., None, None, None]
    K = np.matmul(scalars.reshape(ne, nq * 2, 36).transpose(0, 2, 1),
                  tensors.reshape(ne, nq * 2, 9))
    return K.reshape(ne, 6, 6, 3, 3).transpose(0, 1, 3, 2, 4).reshape(ne, 18, 18)


def isotropic_tension(active: dict[str, np.ndarray],
                      passive: np.ndarray | None = None) -> np.ndarray | None:
    """τ = tr N / 2 of the in-plane (N) active and turnover resultants among ``active`` (name ->
    Mandel ``(ne, nq, 8)``, as in ``PointModel.active``), plus the isotropic ``passive``
    tension ``(ne, nq)`` where that is given, counted where it pulls (τ > 0): a compressive
    tension is a physical instability, which an implicit treatment must not hide. None: no
    in-plane term is on and no passive tension is given."""
    total = passive
    for name, sigma in active.items():
        if ACTIVE_TERMS[name].resultant is not Resultant.N:
            continue
        part = 0.5 * (sigma[..., 0] + sigma[..., 1])
        total = part if total is None else total + part
    if total is None:
        return None
    return np.maximum(total, 0.0)


def passive_isotropic_tension(stiffness: np.ndarray, strain_rates: np.ndarray) -> np.ndarray:
    """τ_p = tr N_p / 2 ``(ne, nq)`` of the passive resultants ``N_p = C E`` the discrete force
    balance carries (``C (ne, nq, 8, 8)`` the modulus of the element matrices,
    ``PointModel.stiffness``; ``E (ne, nq, 8)`` the Mandel strain rates): the viscous tension
    a fast imposed deformation makes (docs/model.md §7.4)."""
    return 0.5 * np.einsum("eqj,eqj->eq", stiffness[..., 0, :] + stiffness[..., 1, :],
                           strain_rates)
