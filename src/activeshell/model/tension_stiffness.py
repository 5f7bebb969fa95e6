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

#: d²(dA) in the rows [t11, t22, t12, t21, n1, n2], t_αβ = e_α·∂_β u and n_β = n·∂_β u
SECOND_VARIATION = np.zeros((6, 6))
SECOND_VARIATION[0, 1] = SECOND_VARIATION[1, 0] = 1.0     # tr² - t11² - t22²
SECOND_VARIATION[2, 3] = SECOND_VARIATION[3, 2] = -1.0    # - 2 t12 t21
SECOND_VARIATION[4, 4] = SECOND_VARIATION[5, 5] = 1.0     # |∇_s (u·n)|²


def displacement_gradients(geo: ElementGeometry) -> np.ndarray:
    """``G (ne, nq, 6, 18)``: the rows [t11, t22, t12, t21, n1, n2] of the surface gradient of a
    P2 vector field as linear maps of its 18 element values (``3 a + i``)."""
    e, n, dphi = geo.frames, geo.normals, geo.dp2   # (ne,nq,3,2), (ne,nq,3), (ne,nq,6,2)
    ne, nq = n.shape[:2]
    G = np.empty((ne, nq, 6, 6, 3))
    for row, (vector, beta) in enumerate(((e[..., 0], 0), (e[..., 1], 1), (e[..., 0], 1),
                                          (e[..., 1], 0), (n, 0), (n, 1))):
        G[:, :, row] = dphi[..., beta][..., None] * vector[:, :, None, :]
    return G.reshape(ne, nq, 6, 18)


def tension_stiffness(geo: ElementGeometry, tension: np.ndarray) -> np.ndarray:
    """``K_τ (ne, 18, 18) = Σ_q w_q τ_q Gᵀ S G``, the element Hessian of ``∫ τ dA`` in the
    velocity dofs; ``tension (ne, nq)`` is τ at the quadrature points."""
    G = displacement_gradients(geo)
    ne, nq = tension.shape
    SG = np.matmul(SECOND_VARIATION, G)                        # (ne, nq, 6, 18)
    weighted = G * (geo.weights * tension)[..., None, None]
    return np.matmul(weighted.reshape(ne, nq * 6, 18).transpose(0, 2, 1),
                     SG.reshape(ne, nq * 6, 18))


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
