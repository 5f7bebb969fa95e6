"""Reflect a reduced-domain mesh across its symmetry planes to recover the whole surface.

:func:`reflect_copies` is the reflection itself (the images appended, for output and display);
:func:`mirror` also merges the nodes on the planes into one closed :class:`SurfaceMesh`.
"""

from __future__ import annotations

import numpy as np

from activeshell.fem.elements import P2_REVERSED
from activeshell.geometry.mesh import SurfaceMesh, from_p2
from activeshell.geometry.symmetry import SymmetryPlane


def reflect_copies(nodes: np.ndarray, triangles: np.ndarray, planes
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``nodes`` and P2 ``triangles`` with their images across each of ``planes`` in turn
    appended (2^k copies; a node on a plane appears once per copy), and for every node the
    node of ``nodes`` it is an image of and the ``(3,)`` sign pattern of that reflection, so
    that a symmetric vector field maps as ``U_copies = signs * U[source]``. The images'
    triangles keep the outward orientation."""
    source = np.arange(nodes.shape[0])
    signs = np.ones((nodes.shape[0], 3))
    for plane in planes:
        nodes, triangles, source, signs = _reflect(nodes, triangles, source, signs, plane)
    return nodes, triangles, source, signs


def _reflect(nodes, triangles, source, signs, plane: SymmetryPlane):
    """One reflection of :func:`reflect_copies`: the images across ``plane`` appended."""
    image_signs = signs.copy()
    image_signs[:, plane.axis] *= -1
    image_triangles = triangles[:, P2_REVERSED] + nodes.shape[0]  # a reflection reverses
    return (np.concatenate([nodes, plane.reflect(nodes)]),        # the orientation
            np.concatenate([triangles, image_triangles]),
            np.concatenate([source, source]), np.concatenate([signs, image_signs]))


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
        nodes, tri, source, signs = _reflect(nodes, tri, source, signs, plane)
        # merge the nodes lying on the plane with their images
        first, inverse = coincident_nodes(nodes)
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


def coincident_nodes(nodes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(first, inverse)`` merging the nodes that coincide to 1e-9 of the extent (a node on
    a mirror plane and its image): ``nodes[first]`` are the distinct ones, and node ``i`` is
    ``nodes[first][inverse[i]]``."""
    scale = max(float(np.ptp(nodes, axis=0).max()), np.finfo(float).tiny)
    key = np.round(nodes / (1e-9 * scale)).astype(np.int64)
    _, first, inverse = np.unique(key, axis=0, return_index=True, return_inverse=True)
    return first, inverse.ravel()


def _match_rows(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Index into ``b`` of each row of ``a`` (rows are unique integer keys)."""
    both = np.concatenate([a, b])
    _, inverse = np.unique(both, axis=0, return_inverse=True)
    inverse = inverse.ravel()
    pos = np.empty(inverse.max() + 1, dtype=np.int64)
    pos[inverse[a.shape[0]:]] = np.arange(b.shape[0])
    return pos[inverse[: a.shape[0]]]
