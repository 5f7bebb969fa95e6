"""Continuous normal field at the P2 nodes and the director frames at the edge nodes.

The reference director ``d0`` of the shearable shell (section "Discrete shell geometry") is the
unit normal averaged at each P2 node over the elements sharing it. On the edge nodes it defines
the Crouzeix–Raviart director: each edge carries an orthonormal tangent frame ``(t1, t2)`` of its
normal, and the director rate is ``ω = θ1 t1 + θ2 t2`` — regular everywhere on a closed surface
(no Euler-angle poles). On a symmetry plane the normal lies in the plane and ``t1`` is the plane
normal, so mirror symmetry is simply ``θ1 = 0``.
"""

from __future__ import annotations

import numpy as np

from activeshell.fem.elements import P2_NODES_BARY, p2_gradients
from activeshell.geometry.symmetry import plane_tolerance


def nodal_normals(mesh) -> np.ndarray:
    """Unit outward normal at every P2 node, ``(n_nodes, 3)``.

    The P2 surface normal is evaluated at the node inside each element touching it and the
    values are averaged; nodes on a symmetry plane get the in-plane projection.
    """
    dphi = p2_gradients(P2_NODES_BARY)                     # (6 nodes, 6 basis, 2)
    x = mesh.nodes[mesh.triangles]                         # (ne, 6, 3)
    jac = np.einsum("nak,eai->enik", dphi, x)              # (ne, 6, 3, 2) at the nodes
    n = np.cross(jac[..., 0], jac[..., 1])
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    acc = np.zeros((mesh.n_nodes, 3))
    np.add.at(acc, mesh.triangles.ravel(), n.reshape(-1, 3))
    _project_on_planes(mesh, acc)
    return acc / np.linalg.norm(acc, axis=1, keepdims=True)


def nodal_area_ratio(mesh, new_nodes: np.ndarray) -> np.ndarray:
    """``dA(new) / dA(old)`` at every P2 node, ``(n_nodes,)``: the ratio of the P2 area
    elements ``|x_,1 × x_,2|`` at the node, averaged over the elements sharing it.

    The nodes move with the material, so this is the Jacobian ``J`` of the motion between the
    two surfaces, ``d ln J/dt = a:Δ`` (used for the conservative thickness update)."""
    dphi = p2_gradients(P2_NODES_BARY)                     # (6 nodes, 6 basis, 2)
    areas = []
    for nodes in (mesh.nodes, new_nodes):
        jac = np.einsum("nak,eai->enik", dphi, nodes[mesh.triangles])
        areas.append(np.linalg.norm(np.cross(jac[..., 0], jac[..., 1]), axis=-1))
    ratio = np.zeros(mesh.n_nodes)
    np.add.at(ratio, mesh.triangles.ravel(), (areas[1] / areas[0]).ravel())
    return ratio / np.bincount(mesh.triangles.ravel(), minlength=mesh.n_nodes)


def _project_on_planes(mesh, vectors: np.ndarray) -> None:
    tol = plane_tolerance(mesh.nodes)
    for plane in mesh.symmetry_planes:
        on = plane.contains(mesh.nodes, tol)
        vectors[on, plane.axis] = 0.0


def edge_frames(mesh, edge_normals: np.ndarray) -> np.ndarray:
    """Orthonormal tangent frames ``(n_edges, 3, 2)`` (columns t1, t2) of the edge normals."""
    d = edge_normals
    # t1: the coordinate axis least aligned with d, made orthogonal to it
    axis = np.argmin(np.abs(d), axis=1)
    t1 = np.zeros_like(d)
    t1[np.arange(d.shape[0]), axis] = 1.0
    tol = plane_tolerance(mesh.nodes)
    mids = mesh.nodes[mesh.n_vertices:]
    for plane in mesh.symmetry_planes:
        on = plane.contains(mids, tol)
        t1[on] = plane.normal
    t1 -= np.einsum("ei,ei->e", t1, d)[:, None] * d
    t1 /= np.linalg.norm(t1, axis=1, keepdims=True)
    t2 = np.cross(d, t1)
    return np.stack([t1, t2], axis=-1)
