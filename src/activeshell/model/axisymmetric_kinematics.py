"""Strain rates of the shearable shell on a surface of revolution, as linear maps of the dofs.

The same generalised strain rate as in 3D (:mod:`activeshell.model.kinematics`), in the local
frame ``(e_s, e_φ)`` (meridional tangent, azimuthal unit vector), for a swirl-free flow
``U = u_r e_r + u_z e_z`` and a director rate ``ω = θ p`` in the meridian plane (``p`` the unit
vector of the plane perpendicular to the director). Derivatives along ``e_φ`` follow from
``∂_φ e_r = e_φ``: ``U_{,φ} = (u_r / r) e_φ``, ``x_{,φ} = e_φ``, ``d0_{,φ} = (d_r / r) e_φ``,
``ω_{,φ} = (ω_r / r) e_φ``. With these, eq:discr-Delta_ind, eq:discr-Omega_ind and
eq:discr-gamma_ind become::

    Δ_ss = t·U_{,s}            Δ_φφ = u_r / r                   Δ_sφ = 0
    Ω_ss = -(U_{,s}·d0_{,s} + t·ω_{,s})
    Ω_φφ = -(u_r d0_r / r² + ω_r / r)                              Ω_sφ = 0
    γ_s  = ω·t + d0·U_{,s}                                       γ_φ  = 0

and the curvature ``b = -sym(x_{,α}·d0_{,β})`` is ``diag(-t·d0_{,s}, -d0_r / r)``.

U is P2 on the meridian; θ and the director d0 are linear between the vertices (the director
there is the vertex normal). A translation along the axis gives ``E = 0`` exactly.

Local dofs (8): ``(u_r, u_z)`` of the three P2 nodes (``2 i + c``), then θ of the two vertices
(``6 + a``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from activeshell.fem.meridian_elements import MeridianGeometry

N_LOCAL = 8


@dataclass(frozen=True, eq=False)
class AxisymmetricKinematics:
    """Strain-rate operator ``B (ne, nq, 8, 8)``, the director ``(ne, nq, 2)`` and the
    curvature ``(ne, nq, 2, 2)`` at the points."""

    B: np.ndarray
    director: np.ndarray
    curvature: np.ndarray


def perpendicular(d: np.ndarray) -> np.ndarray:
    """The unit vector ``p = (d_z, -d_r)`` of the meridian plane perpendicular to ``d``: the
    direction of the director rate ``ω = θ p``."""
    return np.stack([d[..., 1], -d[..., 0]], axis=-1)


def axisymmetric_kinematics(geo: MeridianGeometry, vertex_normals: np.ndarray
                            ) -> AxisymmetricKinematics:
    """Assemble the discrete strain-rate operator on every element (no loop over elements)."""
    ne, nq = geo.weights.shape
    d_v = vertex_normals[np.stack([np.arange(ne), np.arange(ne) + 1], axis=1)]  # (ne, 2, 2)
    p_v = perpendicular(d_v)
    d = np.einsum("qa,eac->eqc", geo.p1, d_v)                  # d0 at the points
    d_s = np.einsum("eqa,eac->eqc", geo.dp1, d_v)              # d0_{,s}
    t, r = geo.tangents, geo.radius
    N, dN = geo.p2, geo.dp2                                    # (nq, 3), (ne, nq, 3)
    L, dL = geo.p1, geo.dp1                                    # (nq, 2), (ne, nq, 2)
    t_p = np.einsum("eqc,eac->eqa", t, p_v)                    # t·p_a

    u = np.zeros((ne, nq, 8, 3, 2))                            # U part: (node i, component c)
    u[:, :, 0] = dN[..., :, None] * t[..., None, :]            # Δ_ss = t·U_s
    u[:, :, 1, :, 0] = N[None] / r[..., None]                  # Δ_φφ = u_r / r
    u[:, :, 3] = -dN[..., :, None] * d_s[..., None, :]         # Ω_ss, U part
    u[:, :, 4, :, 0] = -N[None] * (d[..., 0] / r**2)[..., None]  # Ω_φφ, U part
    u[:, :, 6] = dN[..., :, None] * d[..., None, :]            # γ_s, U part
    B = np.zeros((ne, nq, 8, N_LOCAL))
    B[..., :6] = u.reshape(ne, nq, 8, 6)
    B[:, :, 3, 6:] = -dL * t_p                                 # Ω_ss, θ part: -t·ω_s
    B[:, :, 4, 6:] = -L[None] * p_v[:, None, :, 0] / r[..., None]  # Ω_φφ, θ part: -ω_r/r
    B[:, :, 6, 6:] = L[None] * t_p                             # γ_s, θ part: ω·t
    curvature = np.zeros((ne, nq, 2, 2))
    curvature[..., 0, 0] = -np.einsum("eqc,eqc->eq", t, d_s)
    curvature[..., 1, 1] = -d[..., 0] / r
    return AxisymmetricKinematics(B, d, curvature)


def axisymmetric_tension_stiffness(geo: MeridianGeometry, tension: np.ndarray) -> np.ndarray:
    """``K_τ (ne, 6, 6)`` on the velocity dofs: the Hessian of ``∫ τ dA`` over the surface of
    revolution with τ carried by the material points (docs/model.md §7.4).

    Reduced to a swirl-free motion, the second variation of the area element is
    ``(t·u_{,s})(v_r/r) + (u_r/r)(t·v_{,s}) + (n·u_{,s})(n·v_{,s})``; it is exact for the
    Gauss-discretised area ``Σ w 2π r |x_ξ|``."""
    ne, nq = geo.weights.shape
    t, n, r = geo.tangents, geo.normals, geo.radius
    along = (geo.dp2[..., :, None] * t[..., None, :]).reshape(ne, nq, 6)    # t·u_s
    normal = (geo.dp2[..., :, None] * n[..., None, :]).reshape(ne, nq, 6)   # n·u_s
    hoop = np.zeros((ne, nq, 3, 2))
    hoop[..., 0] = geo.p2[None] / r[..., None]                              # u_r / r
    hoop = hoop.reshape(ne, nq, 6)
    w = (geo.weights * tension)[..., None, None]
    cross = along[..., :, None] * hoop[..., None, :]
    K = w * (cross + np.swapaxes(cross, -1, -2) + normal[..., :, None] * normal[..., None, :])
    return K.sum(axis=1)
