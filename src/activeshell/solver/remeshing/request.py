"""What a remeshing asks of the kind of cell, and what it gives back."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from activeshell.geometry.surface import CellSurface
from activeshell.solver.state import RemeshDiagnostics


@dataclass(frozen=True)
class RemeshRequest:
    """What a remeshing asks of the kind: the target size, the curvature sizing, the MMG
    settings (triangulated surfaces only) and an optional size cap ``cap(points (n, 3))``."""

    size: float
    hmin: float
    points_per_radius: float = 0.0
    hausd: float = 0.002
    hgrad: float = 1.3
    cap: Callable[[np.ndarray], np.ndarray] | None = None


@dataclass(frozen=True)
class RemeshOutcome:
    """A remeshed cell, its thickness (and any other nodal field given) carried over, and the
    diagnostics of the transfer."""

    mesh: CellSurface
    thickness: np.ndarray
    volume_error: float
    cortex_error: float
    carried: np.ndarray | None = None

    def diagnostics(self) -> RemeshDiagnostics:
        """What the remeshing changed, for the time series."""
        return RemeshDiagnostics(1.0, self.volume_error, self.cortex_error)
