"""Closest points on a P2 surface and evaluation of P2 nodal fields there.

Used to compare solutions on different meshes (convergence studies) and to transfer fields to a
new mesh (remeshing). Candidates are the elements with the nearest centroids and every element
that holds one of the nearest nodes; on each, the flat closest point is refined by Gauss–Newton
on the curved P2 map and clamped to the triangle. (Centroids alone miss the right element when
the old mesh is anisotropic — a long thin triangle's centroid can be far from a point inside it,
as in the flow-compressed neck of a dividing cell.)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from activeshell.fem.elements import p2_gradients, p2_values


@dataclass(frozen=True, eq=False)
class SurfaceLocation:
    """``element (n,)``, ``barycentric (n, 3)``, ``distance (n,)`` of each query point."""

    element: np.ndarray
    barycentric: np.ndarray
    distance: np.ndarray


def _clamp(bary: np.ndarray) -> np.ndarray:
    """Project barycentric coordinates onto the triangle (clip, renormalise)."""
    b = np.clip(bary, 0.0, None)
    return b / b.sum(axis=-1, keepdims=True)


def node_elements(mesh) -> np.ndarray:
    """``(n_nodes, d)``: the elements holding each node, padded by repeating the first."""
    tri = mesh.triangles
    node = tri.ravel()
    elem = np.repeat(np.arange(tri.shape[0]), tri.shape[1])
    order = np.argsort(node, kind="stable")
    node, elem = node[order], elem[order]
    count = np.bincount(node, minlength=mesh.n_nodes)
    start = np.concatenate([[0], np.cumsum(count)[:-1]])
    slot = np.arange(node.size) - start[node]
    out = np.repeat(elem[start][:, None], count.max(), axis=1)
    out[node, slot] = elem
    return out


def locate(mesh, points: np.ndarray, candidates: int = 16, nearest_nodes: int = 4,
           newton_steps: int = 3) -> SurfaceLocation:
    """Closest point on ``mesh`` of each of ``points (n, 3)``."""
    points = np.asarray(points, dtype=float)
    x = mesh.nodes[mesh.triangles]                            # (ne, 6, 3)
    centroids = x[:, :3].mean(axis=1)
    k = min(candidates, mesh.n_elements)
    _, cand = cKDTree(centroids).query(points, k=k)
    cand = cand.reshape(points.shape[0], k)
    if nearest_nodes:
        _, near = cKDTree(mesh.nodes).query(points, k=min(nearest_nodes, mesh.n_nodes))
        held = node_elements(mesh)[near.reshape(points.shape[0], -1)]
        cand = np.concatenate([cand, held.reshape(points.shape[0], -1)], axis=1)
    k = cand.shape[1]
    xe = x[cand]                                              # (n, k, 6, 3)
    p = points[:, None, :]

    # flat closest point on the corner triangle, from the normal equations, then clamp
    a, b, c = xe[..., 0, :], xe[..., 1, :], xe[..., 2, :]
    e1, e2, r = b - a, c - a, p - a
    m11 = np.einsum("nki,nki->nk", e1, e1)
    m12 = np.einsum("nki,nki->nk", e1, e2)
    m22 = np.einsum("nki,nki->nk", e2, e2)
    r1 = np.einsum("nki,nki->nk", e1, r)
    r2 = np.einsum("nki,nki->nk", e2, r)
    det = m11 * m22 - m12**2
    s = (m22 * r1 - m12 * r2) / det
    t = (m11 * r2 - m12 * r1) / det
    bary = _clamp(np.stack([1 - s - t, s, t], axis=-1))

    for _ in range(newton_steps):
        flat = bary.reshape(-1, 3)
        phi = p2_values(flat).reshape(bary.shape[:2] + (6,))
        dphi = p2_gradients(flat).reshape(bary.shape[:2] + (6, 2))
        xq = np.einsum("nka,nkai->nki", phi, xe)
        J = np.einsum("nkab,nkai->nkib", dphi, xe)           # (n, k, 3, 2)
        JtJ = np.einsum("nkia,nkib->nkab", J, J)
        Jtr = np.einsum("nkia,nki->nka", J, p - xq)
        step = np.linalg.solve(JtJ, Jtr[..., None])[..., 0]
        s = bary[..., 1] + step[..., 0]
        t = bary[..., 2] + step[..., 1]
        bary = _clamp(np.stack([1 - s - t, s, t], axis=-1))

    phi = p2_values(bary.reshape(-1, 3)).reshape(bary.shape[:2] + (6,))
    xq = np.einsum("nka,nkai->nki", phi, xe)
    dist = np.linalg.norm(xq - p, axis=-1)
    best = np.argmin(dist, axis=1)
    rows = np.arange(points.shape[0])
    return SurfaceLocation(cand[rows, best], bary[rows, best], dist[rows, best])


def evaluate_p2(mesh, location: SurfaceLocation, nodal: np.ndarray) -> np.ndarray:
    """Values of a P2 nodal field ``(n_nodes, ...)`` at located points."""
    phi = p2_values(location.barycentric)                    # (n, 6)
    vals = nodal[mesh.triangles[location.element]]           # (n, 6, ...)
    return np.einsum("na,na...->n...", phi, vals)
