"""The state of a run between two steps: everything the next step needs, and all a checkpoint
holds."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from activeshell.geometry.mesh import SurfaceMesh


@dataclass(frozen=True, eq=False)
class State:
    """Time, geometry, thickness, the next step size, and the remeshing diagnostics of how this
    state was reached (reported in its time-series row)."""

    step: int
    time: float
    mesh: SurfaceMesh
    thickness: np.ndarray
    dt: float
    remeshed: dict = field(default_factory=dict)
