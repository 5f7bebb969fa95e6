"""Dof layout, mirror-symmetry constraints, and exact removal of rigid-body modes.

Rigid motions ``U = a + W×x, ω = W×d0`` have exactly zero strain rates (see
:mod:`activeshell.model.kinematics`), so on a closed surface the passive operator ``K`` has them as
its kernel and ``R^T K = K R = 0``. We pin as many well-chosen dofs as there are admissible rigid
modes (pivoted QR of the mode matrix), solve the non-singular reduced system, and subtract the
rigid component of the result. Because every load is orthogonal to the rigid modes (active stresses
and the pressure do no work on a rigid motion of a closed surface), the pinned equations are
satisfied too: the result solves the singular system exactly and has zero rigid component.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from activeshell.fem.element_geometry import ElementGeometry
from activeshell.geometry.symmetry import plane_tolerance


@dataclass(frozen=True, eq=False)
class DofLayout:
    """``U`` of node ``i`` component ``c`` is dof ``3 i + c``; ``θ_k`` of edge ``e`` is
    ``3 n_nodes + 2 e + k``."""

    n_nodes: int
    n_edges: int

    @property
    def n_u(self) -> int:
        return 3 * self.n_nodes

    @property
    def n_dofs(self) -> int:
        return 3 * self.n_nodes + 2 * self.n_edges

    def element_map(self, mesh) -> np.ndarray:
        """Global index of the 24 local dofs of every element, ``(ne, 24)``."""
        u = (3 * mesh.triangles[:, :, None] + np.arange(3)).reshape(-1, 18)
        t = (self.n_u + 2 * mesh.element_edges[:, :, None] + np.arange(2)).reshape(-1, 6)
        return np.concatenate([u, t], axis=1)

    def split(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Global vector -> ``U (n_nodes, 3)``, ``θ (n_edges, 2)``."""
        return x[: self.n_u].reshape(-1, 3), x[self.n_u:].reshape(-1, 2)


def symmetry_dofs(mesh, layout: DofLayout) -> np.ndarray:
    """Dofs fixed to zero by the mirror planes: ``U·n_plane`` on plane nodes and ``θ1``
    (the rotation rate about the in-plane tangent, ``t1 = n_plane``) on plane edges."""
    tol = plane_tolerance(mesh.nodes)
    fixed = []
    for plane in mesh.symmetry_planes:
        on = np.flatnonzero(plane.contains(mesh.nodes, tol))
        fixed.append(3 * on + plane.axis)
        on_edges = on[on >= mesh.n_vertices] - mesh.n_vertices
        bnd = np.intersect1d(on_edges, mesh.boundary_edges)
        fixed.append(layout.n_u + 2 * bnd)
    return np.unique(np.concatenate(fixed)) if fixed else np.zeros(0, dtype=np.int64)


def rigid_modes(mesh, layout: DofLayout, edge_normals: np.ndarray,
                edge_frames: np.ndarray) -> np.ndarray:
    """The six rigid motions as dof vectors, ``(n_dofs, 6)``: translations then rotations."""
    R = np.zeros((layout.n_dofs, 6))
    eye = np.eye(3)
    for k in range(3):
        R[: layout.n_u, k] = np.tile(eye[k], layout.n_nodes)
        R[: layout.n_u, 3 + k] = np.cross(eye[k], mesh.nodes).ravel()
        w = np.cross(eye[k], edge_normals)                      # W×d0 at the edges
        R[layout.n_u:, 3 + k] = np.einsum("ei,eik->ek", w, edge_frames).ravel()
    return R


def admissible_rigid_modes(R: np.ndarray, fixed: np.ndarray) -> np.ndarray:
    """Rigid modes compatible with the fixed dofs (orthonormal columns; may be empty)."""
    if fixed.size == 0:
        basis = R
    else:
        # the null space of R[fixed] (n_fixed, 6) from its thin SVD: scipy's null_space takes
        # the full one, whose U is n_fixed x n_fixed
        A = R[fixed]
        _, s, vh = np.linalg.svd(A, full_matrices=A.shape[0] < A.shape[1])
        rank = int((s > 1e-10 * s.max()).sum()) if s.size and s.max() > 0 else 0
        basis = R @ vh[rank:].T
    if basis.shape[1] == 0:
        return basis
    q, _ = np.linalg.qr(basis)
    return q


def pin_dofs(modes: np.ndarray, fixed: np.ndarray) -> np.ndarray:
    """As many dofs as modes, chosen by pivoted QR so the pinned block of ``modes`` is well
    conditioned (and none of them already fixed)."""
    k = modes.shape[1]
    if k == 0:
        return np.zeros(0, dtype=np.int64)
    candidates = np.setdiff1d(np.arange(modes.shape[0]), fixed)
    _, _, piv = sla.qr(modes[candidates].T, mode="economic", pivoting=True)
    return np.sort(candidates[piv[:k]])


def rigid_projector(geo: ElementGeometry, mesh, layout: DofLayout, modes: np.ndarray):
    """Function removing the L2 (surface) rigid component of the velocity from a dof vector."""
    if modes.shape[1] == 0:
        return lambda x: x
    # velocity of each mode at the quadrature points: (k, ne, nq, 3)
    u_modes = modes[: layout.n_u].T.reshape(modes.shape[1], -1, 3)
    at_qp = np.einsum("qa,keai->keqi", geo.p2, u_modes[:, mesh.triangles])
    gram = np.einsum("eq,keqi,leqi->kl", geo.weights, at_qp, at_qp)
    gram_inv = np.linalg.inv(gram)

    weighted = (at_qp * geo.weights[None, ..., None]).reshape(modes.shape[1], -1)

    def project(x: np.ndarray) -> np.ndarray:
        uq = np.matmul(geo.p2, x[: layout.n_u].reshape(-1, 3)[mesh.triangles])  # (ne, nq, 3)
        c = gram_inv @ (weighted @ uq.reshape(-1))
        return x - modes @ c

    return project
