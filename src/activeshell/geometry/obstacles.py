"""Rigid confining surfaces: their signed gap to points of the cell, and the settings of the
``[confinement]`` section (docs/confinement.md).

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
from pathlib import Path

import numpy as np
from pydantic import Field, field_validator, model_validator
from scipy.spatial import cKDTree

from activeshell.enums import ConfinementShape, ContactSide
from activeshell.fem.elements import p2_gradients
from activeshell.formula import Formula, checked_setting
from activeshell.geometry.closest_point import evaluate_p2, locate
from activeshell.geometry.mesh import SurfaceMesh
from activeshell.geometry.meshfile import load_mesh
from activeshell.geometry.normals import nodal_normals
from activeshell.settings import Settings

Vector = tuple[float, float, float]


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


class Confinement(Settings):
    """A rigid surface the cell stays inside (or outside), touched without friction (the
    ``[confinement]`` section, docs/confinement.md). The contact is a penalty on the gap at
    the end of each step, implicit in the step: a point that has penetrated by δ is pushed
    back along the obstacle's normal with the pressure ``stiffness·δ``, so the penetration
    is the contact pressure over ``stiffness``."""

    error_prefix = "confinement."

    shape: ConfinementShape = Field(description="the confining surface: a sphere, an "
                                    "ellipsoid, two parallel plates, or a closed surface read "
                                    "from a mesh file (whole 3D cells only)")
    radius: float | None = Field(None, gt=0, description="the sphere's radius")
    semi_axes: Vector | None = Field(None, description="the ellipsoid's semi-axes along x, "
                                     "y, z")
    gap: float | str | None = Field(
        None, description="the plates' separation: a number, or a formula of t (a "
        "compression)")
    path: str | None = Field(None, description="shape = 'file': the surface's mesh file, "
                             "read and checked like a cell mesh (closed, manifold, oriented); "
                             "its coordinates are taken about center; a relative path is "
                             "relative to the configuration file")
    axis: Vector = Field((0.0, 0.0, 1.0), description="the plates' normal")
    center: Vector | None = Field(None, description="the surface's centre (default: the "
                                  "cell's initial centroid)")
    side: ContactSide = Field(ContactSide.INSIDE, description="the cell stays inside the "
                              "surface (a shell) or outside it (an obstacle, concentric with "
                              "the cell); between plates it is always inside")
    stiffness: float = Field(
        1000.0, gt=0, description="the penalty k (pressure per length): the contact "
        "pressure is k times the penetration, so the penetration is p/k (docs/confinement.md "
        "§2.3: choose k >= p_max/ℓ for a penetration ℓ, p_max about the cell's pressure)")

    @field_validator("gap")
    @classmethod
    def _gap(cls, v):
        if isinstance(v, str):
            checked_setting(v, ("t",))
        elif v is not None and v <= 0:
            raise ValueError(f"must be > 0 (got {v})")
        return v

    @field_validator("semi_axes")
    @classmethod
    def _semi_axes(cls, v):
        if v is not None and min(v) <= 0:
            raise ValueError(f"must all be > 0 (got {list(v)})")
        return v

    @field_validator("axis")
    @classmethod
    def _axis(cls, v):
        if float(np.linalg.norm(v)) == 0.0:
            raise ValueError("must not be the zero vector")
        return v

    @model_validator(mode="after")
    def _needs(self):
        needed = {ConfinementShape.SPHERE: "radius", ConfinementShape.ELLIPSOID: "semi_axes",
                  ConfinementShape.PLATES: "gap", ConfinementShape.FILE: "path"}[self.shape]
        if getattr(self, needed) is None:
            raise ValueError(f"shape = '{self.shape}' needs confinement.{needed}")
        for other in sorted({"radius", "semi_axes", "gap", "path"} - {needed}):
            if getattr(self, other) is not None:
                raise ValueError(f"confinement.{other} does not apply to shape = "
                                 f"'{self.shape}'")
        if self.shape is ConfinementShape.PLATES and self.side is ContactSide.OUTSIDE:
            raise ValueError("plates hold the cell between them: side = 'outside' does not "
                             "apply")
        if self.shape is not ConfinementShape.PLATES and self.axis != (0.0, 0.0, 1.0):
            raise ValueError(f"confinement.axis (the plates' normal) does not apply to shape "
                             f"= '{self.shape}'")
        return self

    def check_over(self, t_end: float) -> None:
        """A gap formula stays positive over the run (sampled at 201 times in [0, t_end])."""
        if not isinstance(self.gap, str):
            return
        times = np.linspace(0.0, t_end, 201)
        values = np.broadcast_to(np.asarray(Formula(self.gap, ("t",))(t=times), dtype=float),
                                 times.shape)
        bad = ~(np.isfinite(values) & (values > 0))
        if bad.any():
            t = float(times[np.argmax(bad)])
            raise ValueError(f"confinement.gap = {self.gap!r} is {float(values[bad][0]):.4g} at "
                             f"t = {t:.4g}: the plates' separation must stay positive up to "
                             "time.t_end")

    def obstacle(self) -> Obstacle:
        """The obstacle these settings describe (``center`` must be resolved)."""
        if self.center is None:
            raise ValueError("the confinement's centre is not resolved")
        center = np.asarray(self.center, dtype=float)
        inside = self.side is ContactSide.INSIDE
        if self.shape is ConfinementShape.SPHERE:
            return SphereObstacle(center, float(self.radius), inside)
        if self.shape is ConfinementShape.ELLIPSOID:
            return EllipsoidObstacle(center, np.asarray(self.semi_axes, dtype=float), inside)
        if self.shape is ConfinementShape.FILE:
            return MeshObstacle(center, load_mesh(Path(self.path)), inside)
        axis = np.asarray(self.axis, dtype=float)
        gap = Formula(self.gap, ("t",)) if isinstance(self.gap, str) else float(self.gap)
        return PlatesObstacle(center, axis / np.linalg.norm(axis), gap)
