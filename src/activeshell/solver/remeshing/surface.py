"""A triangulated surface remeshed with MMG (mmgpy ``MmgMeshS``), its nodal fields carried over.

1. MMG remeshes the corner triangulation (Hausdorff distance ``hausd``, size ``hsiz`` or a
   per-vertex size map, gradation ``hgrad``).
2. Every node of the new P2 mesh (corners and edge nodes) is put at its closest point on the old
   P2 surface, and nodes of mirror-plane edges are snapped back onto their plane.
3. Nodal fields are interpolated at those closest points (P2 interpolation on the old surface).
4. Invariants: the enclosed volume is restored by a uniform normal offset of the new surface, and
   the integrals of the ``conserve`` fields (the cortex volume ∫T dA) by a uniform factor. The
   errors *before* these corrections are returned, so the transfer quality stays visible.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from activeshell.errors import MeshError, ParameterError
from activeshell.fem.element_geometry import element_geometry
from activeshell.geometry.closest_point import evaluate_p2, locate
from activeshell.geometry.measures import enclosed_volume, surface_area
from activeshell.geometry.mesh import SurfaceMesh, from_linear
from activeshell.geometry.normals import nodal_normals


@dataclass(frozen=True, eq=False)
class MmgSizing:
    """What MMG is asked: the Hausdorff distance ``hausd``, the size ``hsiz`` (or a per-vertex
    size map ``sizes`` on the old vertices), the gradation ``hgrad``, and an optional cap
    ``size_cap(points (n, 3))`` on the sizes where it is finite (the furrow refinement), met
    in at most ``cap_passes`` passes."""

    hausd: float
    hsiz: float
    hgrad: float = 1.3
    sizes: np.ndarray | None = None
    size_cap: Callable[[np.ndarray], np.ndarray] | None = None
    cap_passes: int = 3


@dataclass(frozen=True, eq=False)
class RemeshResult:
    """The new mesh, the transferred fields and the relative errors before correction."""

    mesh: SurfaceMesh
    fields: dict[str, np.ndarray]
    volume_error: float
    integral_errors: dict[str, float]


def _integral(mesh: SurfaceMesh, nodal: np.ndarray) -> float:
    geo = element_geometry(mesh)
    return geo.integrate(geo.interpolate(nodal))


def remesh(mesh: SurfaceMesh, fields: dict[str, np.ndarray], sizing: MmgSizing,
           conserve: tuple[str, ...] = ("thickness",)) -> RemeshResult:
    """Remesh ``mesh`` and carry ``fields`` (nodal, ``(n_nodes, ...)``) over to the new mesh.

    ``sizing.size_cap(points)`` bounds the sizes where it is finite (the furrow refinement). A
    size map lives on the old vertices, so a zone narrower than the old spacing is only
    reached by interpolation; MMG is run again on its own output (the old sizes carried over
    by the nearest old vertex, the cap evaluated at the new vertices) until a pass changes the
    number of vertices by less than 5 %, at most ``sizing.cap_passes`` times."""
    import mmgpy

    hausd, hsiz, hgrad, sizes = sizing.hausd, sizing.hsiz, sizing.hgrad, sizing.sizes
    size_cap = sizing.size_cap
    if hausd <= 0 or hsiz <= 0 or hgrad < 1:
        raise ParameterError(f"remeshing needs hausd > 0, hsiz > 0, hgrad >= 1 (got {hausd}, "
                             f"{hsiz}, {hgrad})")
    corners = np.ascontiguousarray(mesh.nodes[: mesh.n_vertices])
    tri = np.ascontiguousarray(mesh.triangles[:, :3].astype(np.int32))
    if size_cap is None:
        corners, tri = _mmg_pass(mmgpy, corners, tri, sizing, sizes)
        corners = _snap_boundary(corners, tri, mesh)
    else:
        from scipy.spatial import cKDTree  # where it is used: scipy.spatial loads slowly

        base = np.full(mesh.n_vertices, hsiz) if sizes is None else np.asarray(sizes, float)
        nearest_old = cKDTree(corners)
        for _ in range(sizing.cap_passes):
            carried = base[nearest_old.query(corners)[1]]
            count = corners.shape[0]
            corners, tri = _mmg_pass(mmgpy, corners, tri, sizing,
                                     np.minimum(carried, size_cap(corners)))
            corners = _snap_boundary(corners, tri, mesh)
            if abs(corners.shape[0] / count - 1) < 0.05:   # the cap is met: nothing to add
                break
    candidate = from_linear(corners, tri.astype(np.int64), mesh.symmetry_planes, closed=True)
    return _transfer(mesh, candidate, fields, conserve)


def _transfer(mesh: SurfaceMesh, candidate: SurfaceMesh, fields: dict[str, np.ndarray],
              conserve: tuple[str, ...]) -> RemeshResult:
    """The new mesh on the old curved surface, its enclosed volume restored, and the fields
    carried over (the ``conserve`` ones rescaled to keep their integral)."""
    # every new node onto the old curved surface, then back onto its mirror plane
    loc = locate(mesh, candidate.nodes)
    nodes = _snap(evaluate_p2(mesh, loc, mesh.nodes), mesh)
    new = candidate.with_nodes(nodes)
    moved = {k: evaluate_p2(mesh, loc, np.asarray(v)) for k, v in fields.items()}

    v_old = enclosed_volume(mesh)
    v_new = enclosed_volume(new)
    volume_error = v_new / v_old - 1.0
    for _ in range(3):  # uniform normal offset restoring the volume (converges quadratically)
        area = surface_area(new) * new.multiplicity
        offset = (v_old - enclosed_volume(new)) / area
        new = new.with_nodes(_snap(new.nodes + offset * nodal_normals(new), mesh))
    if not np.all(np.isfinite(new.nodes)):
        raise MeshError("remeshing produced a degenerate surface (non-finite nodes after the "
                        "volume correction); try a larger remeshing.hmin or hausd")
    errors = {}
    for key in conserve:
        if key in moved:
            before, after = _integral(mesh, np.asarray(fields[key])), _integral(new, moved[key])
            errors[key] = after / before - 1.0
            moved[key] = moved[key] * (before / after)
    return RemeshResult(new, moved, float(volume_error), errors)


def _mmg_pass(mmgpy, corners: np.ndarray, tri: np.ndarray, sizing: MmgSizing,
              sizes: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """One MMG surface remeshing of a corner triangulation with the vertex ``sizes`` (None:
    the uniform ``sizing.hsiz``): ``(vertices, triangles)``."""
    mm = mmgpy.MmgMeshS(np.ascontiguousarray(corners, dtype=float),
                        np.ascontiguousarray(tri, dtype=np.int32))
    options = {"hausd": sizing.hausd, "hgrad": sizing.hgrad, "verbose": -1}
    if sizes is not None:
        mm.set_field("metric", np.ascontiguousarray(sizes, dtype=float).reshape(-1, 1))
    else:
        options["hsiz"] = sizing.hsiz
    report = mm.remesh(**options)
    if report.get("return_code", 0) != 0:
        raise MeshError(f"MMG remeshing failed: {report}")
    return (np.asarray(mm.get_vertices(), dtype=float),
            np.asarray(mm.get_triangles(), dtype=np.int32))


def _snap_boundary(corners: np.ndarray, tri: np.ndarray, mesh: SurfaceMesh) -> np.ndarray:
    """Put the vertices of the open edges of a new triangulation onto their mirror planes.

    Each open edge belongs to the plane nearest to both its ends; a vertex is snapped onto the
    planes of its open edges — one plane, or two at a corner where planes meet. (Snapping by
    distance alone would pull the vertices of a finely refined stretch near a corner onto the
    corner itself.)"""
    if not mesh.symmetry_planes:
        return corners
    edges = np.sort(tri[:, [[1, 2], [2, 0], [0, 1]]].reshape(-1, 2), axis=1)
    uniq, counts = np.unique(edges, axis=0, return_counts=True)
    open_edges = uniq[counts == 1]
    out = corners.copy()
    planes = mesh.symmetry_planes
    dist = np.stack([np.maximum(np.abs(out[open_edges[:, 0], p.axis] - p.offset),
                                np.abs(out[open_edges[:, 1], p.axis] - p.offset))
                     for p in planes], axis=1)
    plane_of_edge = np.argmin(dist, axis=1)
    for k, plane in enumerate(planes):
        hit = np.unique(open_edges[plane_of_edge == k])
        out[hit, plane.axis] = plane.offset
    return out


def _snap(points: np.ndarray, mesh: SurfaceMesh) -> np.ndarray:
    """Put points lying within a small distance of a mirror plane exactly on it."""
    out = np.array(points, dtype=float, copy=True)
    tol = 1e-3 * mesh.mean_edge_length()
    for plane in mesh.symmetry_planes:
        close = np.abs(out[:, plane.axis] - plane.offset) < tol
        out[close, plane.axis] = plane.offset
    return out
