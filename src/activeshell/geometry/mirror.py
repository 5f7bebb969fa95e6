"""Reflect a reduced-domain mesh across its symmetry planes to recover the whole surface."""

from __future__ import annotations

import numpy as np

from activeshell.geometry.mesh import SurfaceMesh, from_p2
from activeshell.geometry.symmetry import SymmetryPlane


def mirror(mesh: SurfaceMesh, planes: tuple[SymmetryPlane, ...] | None = None,
           ) -> tuple[SurfaceMesh, np.ndarray, np.ndarray]:
    """Union of ``mesh`` and its mirror images across ``planes`` (default: all of its planes).

    Returns ``(whole, source_node, signs)``: for every node of ``whole`` the node of ``mesh``
    it is an image of, and the ``(3,)`` sign pattern of that reflection, so that a symmetric
    vector field maps as ``U_whole = signs * U[source_node]``.
    """
    planes = tuple(mesh.symmetry_planes if planes is None else planes)
    nodes, tri = mesh.nodes, mesh.triangles
    source = np.arange(mesh.n_nodes)
    signs = np.ones((mesh.n_nodes, 3))
    for plane in planes:
        refl_nodes = plane.reflect(nodes)
        refl_signs = signs.copy()
        refl_signs[:, plane.axis] *= -1
        refl_tri = tri[:, [0, 2, 1, 3, 5, 4]] + nodes.shape[0]  # reflection reverses orientation
        nodes = np.concatenate([nodes, refl_nodes])
        tri = np.concatenate([tri, refl_tri])
        source = np.concatenate([source, source])
        signs = np.concatenate([signs, refl_signs])
        # merge the nodes lying on the plane with their images
        scale = float(np.ptp(nodes, axis=0).max())
        key = np.round(nodes / (1e-9 * scale)).astype(np.int64)
        _, first, inverse = np.unique(key, axis=0, return_index=True, return_inverse=True)
        inverse = inverse.ravel()
        nodes, source, signs = nodes[first], source[first], signs[first]
        tri = inverse[tri]
    remaining = tuple(p for p in mesh.symmetry_planes if p not in planes)
    whole = from_p2(nodes, tri, symmetry_planes=remaining, closed=True)
    # from_p2 renumbers nodes: recover the map by matching coordinates
    scale = float(np.ptp(nodes, axis=0).max())
    key_old = np.round(nodes / (1e-9 * scale)).astype(np.int64)
    key_new = np.round(whole.nodes / (1e-9 * scale)).astype(np.int64)
    order = _match_rows(key_new, key_old)
    return whole, source[order], signs[order]


def _match_rows(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Index into ``b`` of each row of ``a`` (rows are unique integer keys)."""
    both = np.concatenate([a, b])
    _, inverse = np.unique(both, axis=0, return_inverse=True)
    inverse = inverse.ravel()
    pos = np.empty(inverse.max() + 1, dtype=np.int64)
    pos[inverse[a.shape[0]:]] = np.arange(b.shape[0])
    return pos[inverse[: a.shape[0]]]
