"""The state of a run between two steps: everything the next step needs, and all a checkpoint
holds."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from activeshell.geometry.surface import CellSurface


@dataclass(frozen=True)
class RemeshDiagnostics:
    """How a remeshing changed the cell (its time-series columns; all 0: not remeshed)."""

    remeshed: float = 0.0
    remesh_volume_error: float = 0.0     # relative change of the enclosed volume
    remesh_cortex_error: float = 0.0     # relative change of the cortex volume ∫T dA


@dataclass(frozen=True, eq=False)
class History:
    """The previous step, as a two-step scheme needs it: ``x_{n-1} - x_n`` at the nodes, the
    nodal ``T_{n-1}``, ``Δt_{n-1}``, and the nodal mean curvature of the previous step's solve
    (the conservative thickness form takes H halfway through the step; None in a checkpoint
    written before it was kept), carried by a remesh as nodal fields. The step before it,
    ``x_{n-2} - x_{n-1}``, ``T_{n-2}`` and ``Δt_{n-2}``, is kept too (None after the first
    step) for the local error estimate of an error-controlled step."""

    displacement: np.ndarray
    thickness: np.ndarray
    dt: float
    regulator: np.ndarray | None = None  # c_{n-1} (a ``[regulator]`` run)
    mean_curvature: np.ndarray | None = None
    older_displacement: np.ndarray | None = None
    older_thickness: np.ndarray | None = None
    older_dt: float | None = None

    @property
    def has_older(self) -> bool:
        return self.older_dt is not None


class Bdf2Weights(NamedTuple):
    """``(a, b, β)`` of the variable-step BDF2 ``y_{n+1} = a y_n - b y_{n-1} + β Δt f``."""

    a: float
    b: float
    beta: float


@dataclass(frozen=True, eq=False)
class State:
    """Time, geometry, thickness, the next step size, the remeshing diagnostics of how this
    state was reached (reported in its time-series row), and the nodal passive tension of the
    solve that led here (``time.implicit_tension = "total"``; None otherwise and at the
    start), the previous step (``time.scheme = "bdf2"``; None at the start), and the
    regulator's nodal concentration (a ``[regulator]`` section; None otherwise)."""

    step: int
    time: float
    mesh: CellSurface
    thickness: np.ndarray
    dt: float
    remeshed: RemeshDiagnostics = field(default_factory=RemeshDiagnostics)
    lagged_tension: np.ndarray | None = None
    history: History | None = None
    regulator: np.ndarray | None = None  # the nodal regulator c (None: no [regulator])
