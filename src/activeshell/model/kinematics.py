"""Discrete strain rates of the shearable shell as linear maps of the element dofs.

Generalised strain rate at a quadrature point, Mandel components in the local orthonormal frame::

    E = [Δ11, Δ22, √2 Δ12, Ω11, Ω22, √2 Ω12, γ1, γ2]

with (``d0`` the reference director, ``ω`` the director rate, commas derivatives along e_α)

* ``Δ_αβ = ½ (x_{,α}·U_{,β} + x_{,β}·U_{,α})``                        eq:discr-Delta_ind
* ``Ω_αβ = -½ (U_{,α}·d0_{,β} + U_{,β}·d0_{,α} + x_{,α}·ω_{,β} + x_{,β}·ω_{,α})``
                                                                        eq:discr-Omega_ind
* ``γ_α  = ω·x_{,α} + d0·U_{,α}``                                       eq:discr-gamma_ind

``d0`` and ``ω`` are both Crouzeix–Raviart (linear) interpolants of their edge values, so a rigid
rotation ``U = W×x, ω = W×d0`` gives exactly ``Δ = Ω = γ = 0``.

Local dofs (24): ``U`` of the six P2 nodes (``3 i + c``), then ``θ`` of the three edges
(``18 + 2 j + k``), where ``ω_j = θ_j1 t_j1 + θ_j2 t_j2``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from activeshell.fem.element_geometry import ElementGeometry

N_LOCAL = 24
SQRT2 = np.sqrt(2.0)
#: Mandel index -> (α, β) and weight
MANDEL = ((0, 0, 1.0), (1, 1, 1.0), (0, 1, SQRT2))


@dataclass(frozen=True, eq=False)
class Kinematics:
    """Strain-rate operator ``B (ne, nq, 8, 24)`` plus the director and curvature at the points.

    ``director (ne, nq, 3)`` is the CR interpolant of the edge normals, ``curvature (ne, nq, 2, 2)``
    is ``b_αβ = -sym(x_{,α}·d0_{,β})`` in the local frame.
    """

    B: np.ndarray
    director: np.ndarray
    curvature: np.ndarray


def build_kinematics(geo: ElementGeometry, mesh, edge_normals: np.ndarray,
                     edge_frames: np.ndarray, out: np.ndarray | None = None) -> Kinematics:
    """Assemble the discrete strain-rate operator on every element (no loop over elements).

    ``out`` may be a reusable ``(ne, nq, 8, 24)`` buffer (it is overwritten), which saves the
    first-touch cost of a large fresh array at every time step.
    """
    e = geo.frames                                           # (ne, nq, 3, 2)
    dphi = geo.dp2                                           # (ne, nq, 6, 2)
    psi = geo.cr                                             # (nq, 3)
    dpsi = geo.dcr                                           # (ne, nq, 3, 2)
    d_edges = edge_normals[mesh.element_edges]               # (ne, 3, 3)
    t_edges = edge_frames[mesh.element_edges]                # (ne, 3, 3, 2)

    director = np.einsum("qj,eji->eqi", psi, d_edges)
    grad_d = np.einsum("eqjb,eji->eqib", dpsi, d_edges)      # d0_{,β}: (ne, nq, 3, 2)
    curvature = -0.5 * (np.einsum("eqia,eqib->eqab", e, grad_d)
                        + np.einsum("eqib,eqia->eqab", e, grad_d))

    ne, nq = dphi.shape[:2]
    r2 = 1.0 / SQRT2
    G = dphi[..., :, None, :]                                # (ne, nq, 6, 1, 2): node n
    Ex = e[..., None, :, :]                                  # (ne, nq, 1, 3, 2): component c
    Dd = grad_d[..., None, :, :]                             # (ne, nq, 1, 3, 2)
    et = np.einsum("eqia,ejik->eqajk", e, t_edges)           # e_α·t_jk: (ne, nq, 2, 3, 2)
    P = dpsi[..., None]                                      # (ne, nq, 3, 2, 1): edge j, β

    shape = (ne, nq, 8, N_LOCAL)
    B = out if out is not None and out.shape == shape else np.empty(shape)
    # Δ (U only): x_{,α}·U_{,β} -> coefficient e_α[c] ∂_β φ_n
    B[:, :, 0, :18] = (Ex[..., 0] * G[..., 0]).reshape(ne, nq, 18)
    B[:, :, 1, :18] = (Ex[..., 1] * G[..., 1]).reshape(ne, nq, 18)
    B[:, :, 2, :18] = (r2 * (Ex[..., 0] * G[..., 1] + Ex[..., 1] * G[..., 0])).reshape(ne, nq, 18)
    B[:, :, 0:3, 18:] = 0.0
    # Ω, U part: U_{,α}·d0_{,β} -> ∂_α φ_n d0_{,β}[c]
    B[:, :, 3, :18] = -(G[..., 0] * Dd[..., 0]).reshape(ne, nq, 18)
    B[:, :, 4, :18] = -(G[..., 1] * Dd[..., 1]).reshape(ne, nq, 18)
    B[:, :, 5, :18] = -(r2 * (G[..., 0] * Dd[..., 1] + G[..., 1] * Dd[..., 0])).reshape(ne, nq, 18)
    # Ω, θ part: x_{,α}·ω_{,β} -> ∂_β ψ_j (e_α·t_jk)
    B[:, :, 3, 18:] = -(P[..., 0, :] * et[:, :, 0]).reshape(ne, nq, 6)
    B[:, :, 4, 18:] = -(P[..., 1, :] * et[:, :, 1]).reshape(ne, nq, 6)
    B[:, :, 5, 18:] = -(r2 * (P[..., 1, :] * et[:, :, 0]
                              + P[..., 0, :] * et[:, :, 1])).reshape(ne, nq, 6)
    # γ_α = ω·e_α + d0·U_{,α}
    B[:, :, 6:8, :18] = (director[:, :, None, None, :] * dphi.transpose(0, 1, 3, 2)[..., None]
                         ).reshape(ne, nq, 2, 18)
    B[:, :, 6:8, 18:] = (psi[None, :, None, :, None] * et).reshape(ne, nq, 2, 6)
    return Kinematics(B, director, curvature)


def sym_to_mandel(t: np.ndarray) -> np.ndarray:
    """Symmetric ``(..., 2, 2)`` -> Mandel ``(..., 3)``."""
    return np.stack([t[..., 0, 0], t[..., 1, 1], SQRT2 * t[..., 0, 1]], axis=-1)


def tensor4_to_mandel(c: np.ndarray) -> np.ndarray:
    """Fourth-order ``(..., 2, 2, 2, 2)`` with minor symmetries -> Mandel ``(..., 3, 3)``."""
    out = np.empty(c.shape[:-4] + (3, 3))
    for i, (a, b, wi) in enumerate(MANDEL):
        for j, (m, d, wj) in enumerate(MANDEL):
            out[..., i, j] = wi * wj * c[..., a, b, m, d]
    return out
