"""The surfaces a render draws for a run's confinement (docs/confinement.md), as PyVista
meshes: a sphere or an ellipsoid as its closed surface, each plate as a square normal to its
axis at ``±gap(t)/2`` (wide enough to cover the cell), a mesh-file shell as its triangles.
They are drawn translucent over the cell (:mod:`activeshell.analysis.render`)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from activeshell.geometry.obstacles import (
    EllipsoidObstacle,
    MeshObstacle,
    Obstacle,
    PlatesObstacle,
    SphereObstacle,
)

if TYPE_CHECKING:
    import pyvista as pv

#: a plate's half-width over the radius of the cell it holds (it covers the cell's outline)
PLATE_MARGIN = 1.15
#: angular resolution of a drawn sphere or ellipsoid (points around its equator)
RESOLUTION = 72


def obstacle_surfaces(obstacle: Obstacle, t: float, cell_radius: float) -> list[pv.PolyData]:
    """The triangulated surfaces of ``obstacle`` at time ``t`` (plates move with their gap),
    plates ``2 PLATE_MARGIN cell_radius`` wide."""
    import pyvista as pv

    centre = np.asarray(obstacle.center, dtype=float)
    if isinstance(obstacle, SphereObstacle):
        return [pv.Sphere(radius=obstacle.radius, center=centre,
                          theta_resolution=RESOLUTION, phi_resolution=RESOLUTION // 2)]
    if isinstance(obstacle, EllipsoidObstacle):
        a, b, c = (float(v) for v in obstacle.semi_axes)
        shell = pv.ParametricEllipsoid(a, b, c, u_res=RESOLUTION, v_res=RESOLUTION // 2,
                                       w_res=2)
        return [shell.translate(centre, inplace=False).triangulate()]
    if isinstance(obstacle, PlatesObstacle):
        half, size = obstacle.half_gap(t), 2 * PLATE_MARGIN * cell_radius
        return [pv.Plane(center=centre + side * half * obstacle.axis, direction=obstacle.axis,
                         i_size=size, j_size=size, i_resolution=1, j_resolution=1)
                for side in (1.0, -1.0)]
    if isinstance(obstacle, MeshObstacle):
        tri = obstacle.mesh.triangles
        v0, v1, v2, m12, m20, m01 = tri.T
        flat = np.concatenate([np.stack(t, 1) for t in ((v0, m01, m20), (m01, v1, m12),
                                                        (m20, m12, v2), (m01, m12, m20))])
        faces = np.column_stack([np.full(len(flat), 3), flat]).ravel()
        return [pv.PolyData(obstacle.mesh.nodes + centre, faces)]
    raise TypeError(f"no surface to draw for {type(obstacle).__name__}")


def surfaces_extent(surfaces: list[pv.PolyData]) -> tuple[np.ndarray, np.ndarray]:
    """The lowest and highest corner ``(3,), (3,)`` of the box around ``surfaces``."""
    points = np.concatenate([np.asarray(s.points) for s in surfaces])
    return points.min(axis=0), points.max(axis=0)
