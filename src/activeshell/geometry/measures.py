"""Measures of a P2 surface: area, enclosed volume (exact with degree-4 quadrature), centroid,
and the quality of its triangles."""

from __future__ import annotations

import numpy as np

from activeshell.fem.element_geometry import p2_jacobian
from activeshell.fem.elements import p2_gradients, p2_values
from activeshell.fem.quadrature import triangle_rule
from activeshell.geometry.symmetry import reference_point

_RULE = triangle_rule(4)
_PHI = p2_values(_RULE.barycentric)
_DPHI = p2_gradients(_RULE.barycentric)


def _area_vectors(mesh, nodes: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Points ``(ne, nq, 3)`` and weighted area vectors ``n dA`` ``(ne, nq, 3)``."""
    x = (mesh.nodes if nodes is None else nodes)[mesh.triangles]     # (ne, 6, 3)
    points = np.matmul(_PHI, x)                                       # (ne, nq, 3)
    jac = p2_jacobian(_DPHI, x)
    return points, 0.5 * _RULE.weights[None, :, None] * np.cross(jac[..., 0], jac[..., 1])


def surface_area(mesh, nodes: np.ndarray | None = None) -> float:
    """Area of the simulated surface (the reduced domain itself, not the whole cell)."""
    _, nda = _area_vectors(mesh, nodes)
    return float(np.linalg.norm(nda, axis=-1).sum())


def enclosed_volume(mesh, nodes: np.ndarray | None = None) -> float:
    """Volume enclosed by the surface, ``(1/3) ∫ (x - p)·n dA`` (whole cell for reduced domains).

    ``p`` lies on every symmetry plane so the mirror faces contribute nothing; the result is
    multiplied by the number of mirror copies. Exact for P2 surfaces (the integrand is a
    polynomial of degree 4). Negative when the normals point inward. ``nodes`` evaluates the
    same connectivity at other node positions.
    """
    points, nda = _area_vectors(mesh, nodes)
    p = reference_point(mesh.symmetry_planes)
    return float(mesh.multiplicity * np.einsum("eqi,eqi->", points - p, nda) / 3.0)


def surface_centroid(mesh, nodes: np.ndarray | None = None) -> np.ndarray:
    """Area-weighted centroid of the whole cell: of the surface, with the coordinates normal to
    each mirror plane put on the plane (where the mirror images' centroid lies)."""
    points, nda = _area_vectors(mesh, nodes)
    da = np.linalg.norm(nda, axis=-1)
    centre = (points * da[..., None]).sum(axis=(0, 1)) / da.sum()
    for plane in mesh.symmetry_planes:
        centre[plane.axis] = plane.offset
    return centre


def element_quality(mesh) -> np.ndarray:
    """``4√3 A / Σ l²`` of the corner triangles (1 for equilateral, → 0 when degenerate)."""
    x = mesh.nodes[mesh.triangles[:, :3]]
    e = x[:, [1, 2, 0]] - x
    area = 0.5 * np.linalg.norm(np.cross(e[:, 0], -e[:, 2]), axis=1)
    return 4.0 * np.sqrt(3.0) * area / (e**2).sum(axis=(1, 2))
