"""Import of any triangulated surface that meshio reads (STL, OBJ, PLY, VTK/VTU, Gmsh, ...)."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

from activeshell.errors import MeshError
from activeshell.fem.elements import P2_FROM_VTK
from activeshell.geometry.mesh import SurfaceMesh, from_linear, from_p2
from activeshell.geometry.symmetry import SymmetryPlane


def load_mesh(path: str | Path, symmetry_planes: tuple[SymmetryPlane, ...] = (),
              closed: bool = True) -> SurfaceMesh:
    """Read a triangulated surface and validate it (manifold, consistently oriented, closed).

    Linear triangles get flat P2 edge nodes; 6-node triangles are used as they are. The
    orientation is made outward for closed surfaces.
    """
    import meshio

    path = Path(path)
    if not path.exists():
        raise MeshError(f"mesh file not found: {path}")
    try:
        with warnings.catch_warnings():   # a garbage file makes meshio's readers overflow
            warnings.simplefilter("ignore", RuntimeWarning)
            data = meshio.read(path)
    except Exception as exc:  # meshio raises many types for unreadable files
        raise MeshError(f"meshio could not read {path}: {exc}") from exc
    blocks = {c.type: c.data for c in data.cells}
    points = np.asarray(data.points, dtype=float)
    if points.ndim != 2 or points.shape[0] == 0 or points.shape[1] not in (2, 3):
        raise MeshError(f"{path} holds no points that meshio can read (shape "
                        f"{points.shape}); is it a mesh file?")
    if points.shape[1] == 2:
        points = np.column_stack([points, np.zeros(len(points))])
    if "triangle6" in blocks:
        tri = np.asarray(blocks["triangle6"])[:, P2_FROM_VTK]
        return from_p2(points, tri, symmetry_planes, closed)
    if "triangle" in blocks:
        return from_linear(points, np.asarray(blocks["triangle"]), symmetry_planes, closed)
    raise MeshError(f"{path} holds no triangles (cell blocks: {sorted(blocks) or 'none'})")
