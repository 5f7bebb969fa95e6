"""Initial cell surfaces meshed with gmsh: sphere, eighth and quarter of a sphere, ellipsoid.

The meshes are second order: gmsh places the edge nodes on the exact curved surface, so the P2
geometry error is O(h^3).
"""

from __future__ import annotations

import math
from contextlib import contextmanager

import numpy as np

from activeshell.errors import ParameterError
from activeshell.fem.elements import P2_FROM_VTK
from activeshell.geometry.mesh import SurfaceMesh, from_linear, from_p2
from activeshell.geometry.symmetry import SymmetryPlane


@contextmanager
def _gmsh_session():
    import gmsh

    owner = not gmsh.isInitialized()
    if owner:
        gmsh.initialize(interruptible=False)
    gmsh.option.setNumber("General.Terminal", 0)
    gmsh.model.add("activeshell")
    try:
        yield gmsh
    finally:
        gmsh.model.remove()
        if owner:
            gmsh.finalize()


def _check_size(h: float, length: float) -> None:
    if not (isinstance(h, (int, float)) and math.isfinite(h) and h > 0):
        raise ParameterError(f"mesh size h must be a positive number, got {h!r}")
    if h > length:
        raise ParameterError(f"mesh size h = {h} is larger than the cell size {length}")


def _mesh_surfaces(gmsh, surfaces: list[int], h: float) -> tuple[np.ndarray, np.ndarray]:
    gmsh.option.setNumber("Mesh.MeshSizeMin", h)
    gmsh.option.setNumber("Mesh.MeshSizeMax", h)
    gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", 0)
    gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 1)
    gmsh.option.setNumber("Mesh.Algorithm", 6)
    gmsh.model.mesh.generate(2)
    gmsh.model.mesh.setOrder(2)
    tags, coords, _ = gmsh.model.mesh.getNodes()
    index = np.zeros(int(tags.max()) + 1, dtype=np.int64)
    index[tags.astype(np.int64)] = np.arange(tags.size)
    nodes = coords.reshape(-1, 3)
    blocks = []
    for s in surfaces:
        types, _, node_tags = gmsh.model.mesh.getElements(2, s)
        for t, nt in zip(types, node_tags, strict=True):
            if t != 9:
                raise RuntimeError(f"gmsh produced element type {t}, expected 6-node triangles")
            blocks.append(index[nt.astype(np.int64)].reshape(-1, 6)[:, P2_FROM_VTK])
    return nodes, np.concatenate(blocks)


def sphere(radius: float = 1.0, h: float = 0.1, center=(0.0, 0.0, 0.0)) -> SurfaceMesh:
    """Closed sphere of ``radius`` meshed at size ``h``."""
    _check_size(h, 2 * radius)
    if radius <= 0:
        raise ParameterError(f"radius must be positive, got {radius}")
    with _gmsh_session() as gmsh:
        vol = gmsh.model.occ.addSphere(*center, radius)
        gmsh.model.occ.synchronize()
        surfaces = [s for _, s in gmsh.model.getBoundary([(3, vol)], oriented=False)]
        nodes, tri = _mesh_surfaces(gmsh, surfaces, h)
    return from_p2(nodes, tri, closed=True)


#: the mirror planes an ellipsoid can be cut by (``geometry.symmetry``), and its latitudes
_ELLIPSOID_PARTS = {(0, 1): (-math.pi / 2, math.pi / 2), (0, 1, 2): (0.0, math.pi / 2)}


def ellipsoid(semi_axes=(1.2, 1.0, 0.8), h: float = 0.1, planes: tuple[int, ...] = ()
              ) -> SurfaceMesh:
    """Closed ellipsoid with the given semi-axes along x, y, z, meshed at size ``h``; with
    ``planes`` (0, 1) its quarter x, y >= 0, with (0, 1, 2) its octant, closed by those
    mirror planes."""
    a, b, c = (float(v) for v in semi_axes)
    if min(a, b, c) <= 0:
        raise ParameterError(f"ellipsoid semi-axes must be positive, got {semi_axes}")
    _check_size(h, 2 * min(a, b, c))
    if planes:
        if tuple(planes) not in _ELLIPSOID_PARTS:
            raise ParameterError("an ellipsoid can be cut by the planes x, y (a quarter) or "
                                 f"x, y, z (an eighth), got {planes}")
        return _sphere_part(1.0, h, _ELLIPSOID_PARTS[tuple(planes)], tuple(planes),
                            scale=(a, b, c))
    with _gmsh_session() as gmsh:
        vol = gmsh.model.occ.addSphere(0, 0, 0, 1.0)
        gmsh.model.occ.dilate([(3, vol)], 0, 0, 0, a, b, c)
        gmsh.model.occ.synchronize()
        surfaces = [s for _, s in gmsh.model.getBoundary([(3, vol)], oriented=False)]
        nodes, tri = _mesh_surfaces(gmsh, surfaces, h)
    return from_p2(nodes, tri, closed=True)


def eighth_sphere(radius: float = 1.0, h: float = 0.1) -> SurfaceMesh:
    """The octant x, y, z >= 0 of a sphere, closed by the symmetry planes x = 0, y = 0, z = 0."""
    return _sphere_part(radius, h, (0.0, math.pi / 2), (0, 1, 2))


def quarter_sphere(radius: float = 1.0, h: float = 0.1) -> SurfaceMesh:
    """The quarter x, y >= 0 of a sphere, closed by the symmetry planes x = 0 and y = 0.

    Unlike the eighth sphere it has no plane at the equator z = 0, so a furrow there lies inside
    the mesh rather than on a line of boundary edges."""
    return _sphere_part(radius, h, (-math.pi / 2, math.pi / 2), (0, 1))


def _sphere_part(radius: float, h: float, latitudes: tuple[float, float],
                 axes: tuple[int, ...], scale: tuple[float, float, float] | None = None
                 ) -> SurfaceMesh:
    """The part x, y >= 0 of a sphere between two ``latitudes``, closed by the coordinate
    planes of ``axes`` (stretched by ``scale`` along x, y, z: a part of an ellipsoid)."""
    if scale is None:
        _check_size(h, radius)
    if radius <= 0:
        raise ParameterError(f"radius must be positive, got {radius}")
    size = radius * (1.0 if scale is None else max(scale))
    with _gmsh_session() as gmsh:
        vol = gmsh.model.occ.addSphere(0, 0, 0, radius, -1, *latitudes, math.pi / 2)
        if scale is not None:
            gmsh.model.occ.dilate([(3, vol)], 0, 0, 0, *scale)
        gmsh.model.occ.synchronize()
        curved = []
        for _, s in gmsh.model.getBoundary([(3, vol)], oriented=False):
            com = np.array(gmsh.model.occ.getCenterOfMass(2, s))
            if np.all(np.abs(com[list(axes)]) > 1e-6 * size):     # not a plane face
                curved.append(s)
        nodes, tri = _mesh_surfaces(gmsh, curved, h)
    on_plane = np.zeros_like(nodes, dtype=bool)
    on_plane[:, list(axes)] = np.abs(nodes[:, list(axes)]) < 1e-10 * size
    nodes = np.where(on_plane, 0.0, nodes)                        # exactly on the planes
    planes = tuple(SymmetryPlane(axis) for axis in axes)
    return from_p2(nodes, tri, symmetry_planes=planes, closed=True)


def flat_patch(size=(1.0, 1.0), h: float = 0.1) -> SurfaceMesh:
    """Flat rectangle ``[0, Lx] × [0, Ly]`` in the plane z = 0, normal +z, with mirror planes on
    its four edges (a periodic cell of a flat sheet). Structured triangles with alternating
    diagonals, about ``h`` on a side."""
    lx, ly = (float(v) for v in size)
    if min(lx, ly) <= 0:
        raise ParameterError(f"flat patch size must be positive, got {size}")
    _check_size(h, min(lx, ly))
    nx, ny = max(1, round(lx / h)), max(1, round(ly / h))
    xs, ys = np.linspace(0.0, lx, nx + 1), np.linspace(0.0, ly, ny + 1)
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    vertices = np.column_stack([X.ravel(), Y.ravel(), np.zeros(X.size)])
    idx = np.arange(X.size).reshape(nx + 1, ny + 1)
    i, j = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    a, b, c, d = idx[i, j], idx[i + 1, j], idx[i + 1, j + 1], idx[i, j + 1]
    even = ((i + j) % 2 == 0)
    t1 = np.where(even[..., None], np.stack([a, b, c], -1), np.stack([a, b, d], -1))
    t2 = np.where(even[..., None], np.stack([a, c, d], -1), np.stack([b, c, d], -1))
    tri = np.concatenate([t1.reshape(-1, 3), t2.reshape(-1, 3)])
    planes = (SymmetryPlane(0, 0.0), SymmetryPlane(0, lx), SymmetryPlane(1, 0.0),
              SymmetryPlane(1, ly))
    return from_linear(vertices, tri, symmetry_planes=planes, closed=True)
