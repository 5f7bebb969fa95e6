"""What the time stepper needs to know of a discretised cell, for each kind of cell: a
triangulated surface (:class:`~activeshell.geometry.mesh.SurfaceMesh`) or the meridian of an
axisymmetric one (:class:`~activeshell.geometry.meridian.Meridian`).

The stepper's scheme (thickness update, geometry update, extrapolation, error control, step
limits) is written once against :class:`CellShape`; only these measures differ.
"""

from __future__ import annotations

import numpy as np

from activeshell.fem.diffusion import SurfaceDiffusion
from activeshell.fem.meridian_elements import diffuse_on_meridian, project_to_nodes
from activeshell.fem.projection import P2Projector
from activeshell.fem.topology_cache import TopologyCache
from activeshell.geometry import meridian as axi
from activeshell.geometry.measures import enclosed_volume, surface_area
from activeshell.geometry.meridian import Meridian
from activeshell.geometry.normals import nodal_area_ratio


class CellShape:
    """Measures of one kind of discretised cell (whole-cell volume and area, nodal
    projection, area ratio of two configurations, distortion time, exact dilation)."""

    def volume(self, mesh) -> float:
        raise NotImplementedError

    def area(self, mesh) -> float:
        raise NotImplementedError

    def encloses_volume(self, mesh) -> bool:
        raise NotImplementedError

    def project(self, mesh, geo, values: np.ndarray) -> np.ndarray:
        """Nodal L2 projections ``(n_nodes, k)`` of point values ``(ne, nq, k)``."""
        raise NotImplementedError

    def area_ratio(self, mesh, new_nodes: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def distortion_time(self, mesh, velocity: np.ndarray) -> float:
        raise NotImplementedError

    def dilated_to(self, mesh, volume: float) -> np.ndarray:
        raise NotImplementedError

    def diffuse(self, mesh, geo, thickness: np.ndarray, amount: float) -> np.ndarray:
        raise NotImplementedError


class TriangulatedShape(CellShape):
    """A P2 triangulated surface, possibly reduced by mirror planes."""

    def __init__(self) -> None:
        self._cache = TopologyCache()

    def volume(self, mesh) -> float:
        return enclosed_volume(mesh)

    def area(self, mesh) -> float:
        return surface_area(mesh) * mesh.multiplicity

    def encloses_volume(self, mesh) -> bool:
        return mesh.encloses_volume

    def project(self, mesh, geo, values):
        return self._cache.get(P2Projector, mesh, P2Projector)(geo, values)

    def area_ratio(self, mesh, new_nodes):
        return nodal_area_ratio(mesh, new_nodes)

    def distortion_time(self, mesh, velocity):
        return mesh_distortion_time(mesh, velocity)

    def dilated_to(self, mesh, volume):
        centre = mesh.nodes.mean(axis=0)
        for plane in mesh.symmetry_planes:
            centre[plane.axis] = plane.offset
        scale = (volume / enclosed_volume(mesh)) ** (1.0 / 3.0)
        return centre + scale * (mesh.nodes - centre)

    def diffuse(self, mesh, geo, thickness, amount):
        return self._cache.get(SurfaceDiffusion, mesh, SurfaceDiffusion)(geo, thickness, amount)


class MeridianShape(CellShape):
    """The P2 meridian of an axisymmetric cell."""

    def volume(self, mesh: Meridian) -> float:
        return mesh.volume()

    def area(self, mesh: Meridian) -> float:
        return mesh.area()

    def encloses_volume(self, mesh: Meridian) -> bool:
        return True

    def project(self, mesh, geo, values):
        return project_to_nodes(geo, values)

    def area_ratio(self, mesh, new_nodes):
        return axi.area_ratio(mesh, new_nodes)

    def distortion_time(self, mesh, velocity):
        return axi.distortion_time(mesh, velocity)

    def dilated_to(self, mesh, volume):
        return axi.dilated_to(mesh, volume)

    def diffuse(self, mesh, geo, thickness, amount):
        return diffuse_on_meridian(geo, thickness, amount)


def mesh_distortion_time(mesh, velocity: np.ndarray) -> float:
    """``min |x_a - x_b| / |U_a - U_b|`` over the half-edges (corner to mid-edge node) of the
    P2 mesh: the time in which the flow would move some node pair by its own distance."""
    mid = mesh.n_vertices + np.arange(mesh.n_edges)
    a = np.concatenate([mesh.edges[:, 0], mesh.edges[:, 1]])
    b = np.concatenate([mid, mid])
    length = np.linalg.norm(mesh.nodes[a] - mesh.nodes[b], axis=1)
    rel = np.linalg.norm(velocity[a] - velocity[b], axis=1)
    with np.errstate(divide="ignore"):
        return float(np.min(np.where(rel > 0, length / rel, np.inf)))
