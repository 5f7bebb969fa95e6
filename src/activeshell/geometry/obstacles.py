"""Rigid confining surfaces: their signed gap to points of the cell (docs/confinement.md; the
``[confinement]`` section that builds one is :mod:`activeshell.solver.confinement`).

An obstacle answers one question: for points ``x (n, 3)`` at time ``t``, the signed gap ``g``
(> 0 where the cell may be, < 0 where it has penetrated) and the unit normal ``ν = ∇g`` that
points into the admissible side. The frictionless contact of :mod:`activeshell.solver.contact`
pushes along ``ν`` only, so the obstacle's own normal, not the shell's, sets the direction of
the traction (docs/confinement.md §3). The gap is the distance to the closest point of the
surface (on the ellipsoid too: the algebraic ``F/|∇F|`` tilts ν by O(gap/a), which would be a
spurious friction).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from activeshell.fem.elements import p2_gradients
from activeshell.formula import Formula
from activeshell.geometry.closest_point import evaluate_p2, locate
from activeshell.geometry.mesh import SurfaceMesh
from activeshell.geometry.normals import nodal_normals

if TYPE_CHECKING:
    from scipy.spatial import cKDTree


@dataclass(frozen=True)
class Gap:
    """Signed gaps ``g (n,)``, normals ``ν (n, 3)`` into the admissible side, and which part
    of the obstacle each point faces (``part (n,)``: 0 for a shell, 0 / 1 for the plate on the
    ``+axis`` / ``-axis`` side)."""

    gap: np.ndarray
    normal: np.ndarray
    part: np.ndarray


class Obstacle(ABC):
    """A rigid surface the cell stays on one side of."""

    center: np.ndarray
    #: the surface has exactly the symmetries its shape has (a mesh has them only to its
    #: resolution, so it cannot confine a cell reduced by mirror planes or to a meridian)
    exact_symmetry: bool = True
    #: the cell stays inside (a shell; plates too) rather than outside (an obstacle)
    inside: bool = True

    @abstractmethod
    def gap(self, points: np.ndarray, t: float) -> Gap:
        """The gap of ``points (n, 3)`` at time ``t``."""

    @property
    def n_parts(self) -> int:
        return 1


@dataclass(frozen=True, eq=False)
class SphereObstacle(Obstacle):
    """A sphere of ``radius`` about ``center``; the cell inside it (a cavity) or outside (a
    bead)."""

    center: np.ndarray
    radius: float
    inside: bool = True

    def gap(self, points: np.ndarray, t: float) -> Gap:
        rel = points - self.center
        dist = np.linalg.norm(rel, axis=-1)
        outward = rel / np.maximum(dist, 1e-300)[:, None]
        sign = 1.0 if self.inside else -1.0
        return Gap(sign * (self.radius - dist), -sign * outward,
                   np.zeros(len(points), dtype=int))


@dataclass(frozen=True, eq=False)
class EllipsoidObstacle(Obstacle):
    """An ellipsoid of ``semi_axes`` along x, y, z about ``center``; the gap is the distance
    to its closest point, found by Newton's method on the Lagrange multiplier ``s`` of
    ``Σ (a_i x_i / (a_i² + s))² = 1`` (closest point ``y_i = a_i² x_i / (a_i² + s)``)."""

    center: np.ndarray
    semi_axes: np.ndarray
    inside: bool = True

    def gap(self, points: np.ndarray, t: float) -> Gap:
        rel = points - self.center
        a, a2 = self.semi_axes, self.semi_axes ** 2
        level = (rel ** 2 / a2).sum(axis=-1) - 1.0
        # f(s) = Σ (a_i x_i / (a_i² + s))² - 1 is convex and decreasing for s > -a_min²; from
        # s0 = max_i (a_i |x_i| - a_i²), where f >= 0, Newton climbs monotonically to the root
        # (Eberly's start). A point with x_i = 0 on the smallest axis can have its root below
        # -a_min²: clamped there, the point is deep inside and its gap only needs its size.
        floor = -a2.min() * (1.0 - 1e-12)
        s = np.maximum((a * np.abs(rel) - a2).max(axis=-1), floor)
        for _ in range(100):
            q = a * rel / (a2 + s[:, None])
            f = (q ** 2).sum(axis=-1) - 1.0
            df = -2.0 * (q ** 2 / (a2 + s[:, None])).sum(axis=-1)
            step = np.where(df < 0, f / np.where(df < 0, df, -1.0), 0.0)
            s = np.maximum(s - step, floor)
            if np.all(np.abs(step) <= 1e-14 * (a2.max() + np.abs(s))):
                break
        closest = a2 * rel / (a2 + s[:, None])
        # where the root lies below -a_min² (x on the smallest axes' plane, deep inside), the
        # closest point is off that plane: the other components from s = -a_min², the rest
        # of the unit level along the smallest axes (Eberly's degenerate case)
        smallest = np.isclose(a, a.min(), rtol=1e-12)
        stuck = (s <= floor * (1.0 - 1e-9)) & (f < 0)
        if stuck.any():
            y = np.where(smallest, 0.0, a2 * rel[stuck] / np.where(smallest, 1.0, a2 - a2.min()))
            rest = np.maximum(1.0 - (y[:, ~smallest] ** 2 / a2[~smallest]).sum(axis=-1), 0.0)
            along = np.where(smallest, rel[stuck], 0.0)
            length = np.linalg.norm(along, axis=-1)
            first = np.eye(3)[int(np.flatnonzero(smallest)[0])]
            along = np.where(length[:, None] > 0, along / np.maximum(length, 1e-300)[:, None],
                             first)
            closest[stuck] = y + a.min() * np.sqrt(rest)[:, None] * along
        dist = np.linalg.norm(rel - closest, axis=-1)
        outward = closest / a2
        norm = np.linalg.norm(outward, axis=-1)
        # the centre has no closest point of its own: any axis end of the shortest axis
        centre = norm < 1e-300
        outward[centre] = np.eye(3)[int(np.argmin(a))]
        outward /= np.maximum(norm, 1e-300)[:, None] * ~centre[:, None] + centre[:, None]
        dist[centre] = a.min()
        signed = np.where(level < 0, dist, -dist)
        sign = 1.0 if self.inside else -1.0
        return Gap(sign * signed, -sign * outward, np.zeros(len(points), dtype=int))


@dataclass(frozen=True, eq=False)
class PlatesObstacle(Obstacle):
    """Two parallel plates normal to ``axis`` at ``±gap(t)/2`` about ``center``; the cell
    between them. Each point faces the nearer plate (part 0 on the ``+axis`` side)."""

    center: np.ndarray
    axis: np.ndarray
    separation: float | Formula

    def half_gap(self, t: float) -> float:
        sep = self.separation
        return 0.5 * float(sep(t=t) if isinstance(sep, Formula) else sep)

    def gap(self, points: np.ndarray, t: float) -> Gap:
        h = self.half_gap(t)
        s = (points - self.center) @ self.axis
        top, bottom = h - s, h + s
        part = (bottom < top).astype(int)
        gap = np.where(part == 0, top, bottom)
        normal = np.where(part[:, None] == 0, -self.axis, self.axis)
        return Gap(gap, normal, part)

    @property
    def n_parts(self) -> int:
        return 2


@dataclass(frozen=True, eq=False)
class MeshObstacle(Obstacle):
    """A closed triangulated surface (read like a cell mesh, its coordinates about ``center``).

    Points within a few elements of the surface get their closest point on the curved P2
    surface (:func:`~activeshell.geometry.closest_point.locate`) and the normal there; the
    others, which cannot touch it, the distance to the nearest node with that node's normal
    (an upper bound of the distance with the right sign, since only the sign and the size
    matter there)."""

    center: np.ndarray
    mesh: SurfaceMesh
    inside: bool = True
    exact_symmetry = False
    _tree: cKDTree = field(init=False, repr=False)
    _normals: np.ndarray = field(init=False, repr=False)
    _near: float = field(init=False, repr=False)

    def __post_init__(self) -> None:
        from scipy.spatial import cKDTree  # where it is used: scipy.spatial loads slowly

        object.__setattr__(self, "_tree", cKDTree(self.mesh.nodes))
        object.__setattr__(self, "_normals", nodal_normals(self.mesh))
        corners = self.mesh.nodes[self.mesh.triangles[:, :3]]
        size = float(np.linalg.norm(corners - corners.mean(axis=1, keepdims=True),
                                    axis=-1).max())
        object.__setattr__(self, "_near", 3.0 * size)

    def gap(self, points: np.ndarray, t: float) -> Gap:
        rel = points - self.center
        dist, node = self._tree.query(rel)
        outward = self._normals[node]
        signed = np.where(((rel - self.mesh.nodes[node]) * outward).sum(-1) < 0, -dist, dist)
        near = np.flatnonzero(dist < self._near)
        if near.size:
            loc = locate(self.mesh, rel[near])
            closest = evaluate_p2(self.mesh, loc, self.mesh.nodes)
            xe = self.mesh.nodes[self.mesh.triangles[loc.element]]           # (m, 6, 3)
            J = np.einsum("mab,mai->mib", p2_gradients(loc.barycentric), xe)
            n = np.cross(J[:, :, 0], J[:, :, 1])
            n /= np.linalg.norm(n, axis=-1, keepdims=True)
            outward = outward.copy()
            outward[near] = n
            side = np.sign(((rel[near] - closest) * n).sum(-1))
            signed[near] = np.where(side < 0, -loc.distance, loc.distance)
        sign = -1.0 if self.inside else 1.0    # inside: the gap is the depth below the surface
        return Gap(sign * signed, sign * outward, np.zeros(len(points), dtype=int))
