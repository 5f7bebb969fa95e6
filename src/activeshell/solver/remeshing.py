"""When and how a run remeshes: a transform of the state between two steps."""

from __future__ import annotations

import numpy as np
from pydantic import Field

from activeshell.geometry import meridian as axi
from activeshell.geometry.meridian import Meridian, remesh_meridian
from activeshell.geometry.remesh import curvature_sizes, element_quality, furrow_sizes, remesh
from activeshell.settings import Settings
from activeshell.solver.record import StepRecord
from activeshell.solver.state import State


class RemeshPolicy(Settings):
    """Remesh every ``every`` steps and whenever the worst triangle quality falls below
    ``min_quality``; sizes from the principal curvatures when ``points_per_radius > 0``."""

    every: int = Field(0, ge=0, description="remesh every N steps (0: only on the quality bound)")
    hausd: float = Field(0.002, gt=0, description="MMG Hausdorff distance")
    hsiz: float | None = Field(None, gt=0, description="target size (default geometry.h)")
    hgrad: float = Field(1.3, ge=1.0, description="MMG size gradation")
    min_quality: float = Field(0.0, ge=0, lt=1.0,
                               description="remesh when the worst triangle quality is below")
    points_per_radius: float = Field(0.0, ge=0, description="refine where curved: size <= "
                                     "1/(points_per_radius κ) (0: uniform size)")
    hmin: float | None = Field(None, gt=0, description="smallest curvature-based size "
                               "(default hsiz/4)")
    furrow_size: float | None = Field(None, gt=0, description="size at most this within "
                                      "furrow_width of the furrow plane (none: no cap)")
    furrow_width: float = Field(0.03, gt=0, description="half-width of the refined furrow "
                                "zone, distance from the furrow plane")


class Remesher:
    """Applies a :class:`RemeshPolicy` to the state after each step; ``size`` is the target
    size when the policy gives none (the initial mesh's)."""

    name = "remesh"

    def __init__(self, policy: RemeshPolicy, size: float,
                 furrow_plane=((0.0, 0.0, 1.0), (0.0, 0.0, 0.0))) -> None:
        self.policy = policy
        self.size = policy.hsiz or size
        self.furrow_plane = furrow_plane

    def _furrow_cap(self, points: np.ndarray) -> np.ndarray:
        """The furrow size cap at ``points (n, 3)`` (used when ``furrow_size`` is set)."""
        p = self.policy
        return furrow_sizes(points, *self.furrow_plane, p.furrow_width, p.furrow_size)

    def due(self, state: State) -> bool:
        p = self.policy
        if p.every and state.step % p.every == 0:
            return True
        quality = (axi.element_quality if isinstance(state.mesh, Meridian)
                   else element_quality)(state.mesh)
        return bool(p.min_quality) and float(quality.min()) < p.min_quality

    def apply(self, state: State, record: StepRecord) -> State:
        """A new mesh for ``state``, sized by the curvature of the step just taken, with the
        thickness carried over (see geometry.remesh)."""
        p = self.policy
        if isinstance(state.mesh, Meridian):
            return self._meridian(state, record)
        sizes = None
        if p.points_per_radius > 0:
            sizes = curvature_sizes(state.mesh, record.snapshot.max_curvature, self.size,
                                    p.hmin or self.size / 4, p.points_per_radius)
        cap = self._furrow_cap if p.furrow_size is not None else None
        out = remesh(state.mesh, {"thickness": state.thickness}, p.hausd, self.size, p.hgrad,
                     sizes, size_cap=cap)
        info = {"remeshed": 1.0, "remesh_volume_error": out.volume_error,
                "remesh_cortex_error": out.integral_errors.get("thickness", 0.0)}
        return State(state.step, state.time, out.mesh, out.fields["thickness"], state.dt, info)

    def _meridian(self, state: State, record: StepRecord) -> State:
        """Nodes redistributed along the meridian (MMG's Hausdorff and gradation settings do
        not apply to a curve)."""
        p = self.policy

        def cap(rz: np.ndarray) -> np.ndarray:   # the meridian's (r, z) in the plane y = 0
            return self._furrow_cap(np.column_stack([rz[:, 0], np.zeros(len(rz)), rz[:, 1]]))

        out = remesh_meridian(state.mesh, state.thickness, self.size, p.hmin or self.size / 4,
                              p.points_per_radius, record.snapshot.max_curvature,
                              cap if p.furrow_size is not None else None)
        info = {"remeshed": 1.0, "remesh_volume_error": out.volume_error,
                "remesh_cortex_error": out.cortex_error}
        return State(state.step, state.time, out.meridian, out.thickness, state.dt, info)
