"""Element sizes for a remeshing: from the principal curvatures, and a cap at the furrow."""

from __future__ import annotations

import numpy as np

from activeshell.geometry.mesh import SurfaceMesh


def curvature_sizes(mesh: SurfaceMesh, max_curvature: np.ndarray, hsiz: float,
                    hmin: float, points_per_radius: float) -> np.ndarray:
    """Vertex sizes ``min(hsiz, 1 / (points_per_radius κ_max))`` clipped to ``hmin``.

    ``max_curvature`` is the largest principal curvature in magnitude at the nodes, so the
    surface is resolved where it bends most in any direction — at a saddle-shaped furrow neck
    too, where the mean curvature ``H`` (0 on a catenoid) would see nothing."""
    kappa = np.abs(max_curvature[: mesh.n_vertices])
    with np.errstate(divide="ignore"):
        h = np.where(kappa > 0, 1.0 / (points_per_radius * kappa), hsiz)
    return np.clip(h, hmin, hsiz)


def furrow_sizes(points: np.ndarray, axis, center, width: float, size: float) -> np.ndarray:
    """``size`` at the points within ``width`` of the furrow plane ``n·(x − c) = 0``, ∞ elsewhere.

    The neck of a dividing cell has a meridional curvature peak far narrower than its radius
    of curvature, so the curvature sizes alone leave it under-resolved (docs/axisymmetric.md
    §5); this cap resolves it."""
    n = np.asarray(axis, dtype=float)
    n = n / np.linalg.norm(n)
    distance = np.abs((np.asarray(points, dtype=float) - np.asarray(center, dtype=float)) @ n)
    return np.where(distance <= width, size, np.inf)
