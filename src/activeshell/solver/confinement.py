"""The ``[confinement]`` section: a rigid surface the cell stays inside or outside, and the
obstacle it describes (:mod:`activeshell.geometry.obstacles`; docs/confinement.md)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from pydantic import Field, field_validator, model_validator

from activeshell.enums import ConfinementShape, ContactSide
from activeshell.formula import Formula, checked_setting
from activeshell.geometry.meshfile import load_mesh
from activeshell.geometry.obstacles import (
    EllipsoidObstacle,
    MeshObstacle,
    Obstacle,
    PlatesObstacle,
    SphereObstacle,
)
from activeshell.settings import Settings

Vector = tuple[float, float, float]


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
