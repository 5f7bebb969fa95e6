"""When and how a run remeshes: a transform of the state between two steps."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from pydantic import Field

from activeshell.geometry.furrow import DEFAULT_FURROW_PLANE
from activeshell.settings import Settings
from activeshell.solver.cells import CellKind
from activeshell.solver.record import StepRecord
from activeshell.solver.regulator_update import RegulatorUpdate
from activeshell.solver.remeshing.request import RemeshRequest
from activeshell.solver.remeshing.sizes import furrow_sizes
from activeshell.solver.state import History, State


class RemeshPolicy(Settings):
    """Remesh every ``every`` steps, whenever the worst element quality falls below
    ``min_quality``, and (``size_ratio``) whenever the mesh is coarser than its sizes ask;
    sizes from the principal curvatures when ``points_per_radius > 0``, capped near the
    furrow by ``furrow_size`` or by a fraction of the furrow's radius."""

    every: int = Field(0, ge=0, description="remesh every N steps (0: only when the quality "
                       "bound or the size ratio asks)")
    hausd: float = Field(0.002, gt=0, description="MMG Hausdorff distance (triangulated "
                         "surfaces only)")
    hsiz: float | None = Field(None, gt=0, description="target size (default geometry.h)")
    hgrad: float = Field(1.3, ge=1.0, description="MMG size gradation (triangulated surfaces "
                         "only)")
    min_quality: float = Field(0.0, ge=0, lt=1.0,
                               description="remesh when the worst element quality is below")
    points_per_radius: float = Field(0.0, ge=0, description="refine where curved: size <= "
                                     "1/(points_per_radius κ) (0: uniform size)")
    hmin: float | None = Field(None, gt=0, description="smallest curvature-based size "
                               "(default hsiz/4)")
    furrow_size: float | None = Field(None, gt=0, description="size at most this within "
                                      "furrow_width of the furrow plane (none: no cap)")
    furrow_width: float = Field(0.03, gt=0, description="half-width of the refined furrow "
                                "zone, distance from the furrow plane")
    furrow_size_per_radius: float | None = Field(
        None, gt=0, le=1.0, description="size at most this fraction of the furrow radius "
        "within furrow_width of the furrow plane (never below hmin), so that the neck is "
        "refined as it closes and not before; with furrow_size, the smaller of the two caps")
    size_ratio: float | None = Field(
        None, gt=1.0, description="remesh when an edge is longer than this times the size "
        "its vertex asks for (the curvature size, the furrow cap): the mesh follows the neck "
        "instead of a fixed period (triangulated surfaces only)")


class Remesher:
    """Applies a :class:`RemeshPolicy` to the state after each step, through the ``cell``'s own
    remeshing; ``size`` is the target size when the policy gives none (the initial mesh's).
    ``regulator`` is the stepper's update of a ``[regulator]`` run, whose totals the carried
    concentration keeps (None: a run without one)."""

    name = "remesh"

    def __init__(self, policy: RemeshPolicy, size: float, cell: CellKind,
                 furrow_plane=DEFAULT_FURROW_PLANE, regulator: RegulatorUpdate | None = None
                 ) -> None:
        self.policy = policy
        self.size = policy.hsiz or size
        self.cell = cell
        self.furrow_plane = furrow_plane
        self.regulator = regulator

    def furrow_cap_size(self, record: StepRecord) -> float | None:
        """The size the furrow zone is capped at after the step of ``record``, whose row
        gives the furrow's radius (None: no cap)."""
        p = self.policy
        caps = []
        if p.furrow_size is not None:
            caps.append(p.furrow_size)
        if p.furrow_size_per_radius is not None:
            caps.append(max(p.furrow_size_per_radius * float(record.row.furrow_radius),
                            self.hmin))
        return min(caps) if caps else None

    @property
    def hmin(self) -> float:
        return self.policy.hmin or self.size / 4

    def request(self, record: StepRecord) -> RemeshRequest:
        """What a remeshing after the step of ``record`` asks: the curvature sizing and the
        furrow cap at that step's furrow radius."""
        p = self.policy
        size = self.furrow_cap_size(record)
        cap = None
        if size is not None:
            def cap(points: np.ndarray) -> np.ndarray:
                return furrow_sizes(points, *self.furrow_plane, p.furrow_width, size)
        return RemeshRequest(self.size, self.hmin, p.points_per_radius, p.hausd, p.hgrad, cap)

    def due(self, state: State, record: StepRecord) -> bool:
        """Whether ``state`` (after the step of ``record``) is remeshed: on the period, below
        the quality bound, or coarser than the sizes of ``size_ratio`` ask."""
        p = self.policy
        if p.every and state.step % p.every == 0:
            return True
        if p.min_quality and float(self.cell.quality(state.mesh).min()) < p.min_quality:
            return True
        if p.size_ratio is not None:
            return self.cell.coarser_than(state.mesh, record.snapshot.max_curvature,
                                          self.request(record), p.size_ratio)
        return False

    def apply(self, state: State, record: StepRecord) -> State:
        """A new mesh for ``state``, sized by the curvature of the step just taken, with the
        thickness carried over, and the lagged passive tension and the previous step of a
        two-step scheme where the state has them (interpolated at the same material
        points)."""
        request = self.request(record)
        columns = _carried_columns(state)
        out = self.cell.remesh(state.mesh, state.thickness, record.snapshot.max_curvature,
                               request, columns)
        carried = _with_carried(replace(state, mesh=out.mesh, thickness=out.thickness,
                                        remeshed=out.diagnostics()), out.carried, self.cell)
        if self.regulator is None:
            return carried
        return _regulator_conserved(state, carried, self.regulator.total)


def _carried_columns(state: State) -> np.ndarray | None:
    """The state's other nodal fields as columns: the regulator, the lagged tension, then the
    history's displacement, thickness, mean curvature, regulator, and the older step's
    displacement and thickness (None: the state has none of them)."""
    parts = []
    if state.regulator is not None:
        parts.append(state.regulator[:, None])
    if state.lagged_tension is not None:
        parts.append(state.lagged_tension[:, None])
    if state.history is not None:
        parts += [state.history.displacement, state.history.thickness[:, None]]
        if state.history.mean_curvature is not None:
            parts.append(state.history.mean_curvature[:, None])
        if state.history.regulator is not None:
            parts.append(state.history.regulator[:, None])
        if state.history.has_older:
            parts += [state.history.older_displacement,
                      state.history.older_thickness[:, None]]
    return np.hstack(parts) if parts else None


def _with_carried(state: State, columns: np.ndarray | None, cell: CellKind) -> State:
    """``state`` with the columns of :func:`_carried_columns`, carried to its new mesh (the
    displacement held on the mirror planes: an interpolant is only near-tangent to them)."""
    if columns is None:
        return state
    regulator = lagged = None
    if state.regulator is not None:
        regulator, columns = columns[:, 0], columns[:, 1:]
    if state.lagged_tension is not None:
        lagged, columns = columns[:, 0], columns[:, 1:]
    history = state.history
    if history is not None:
        previous = curvature = None
        older = {}
        if history.has_older:
            k = history.older_displacement.shape[1] + 1   # the displacement and T_{n-2}
            displacement = cell.held_on_mirrors(state.mesh, columns[:, -k:-1])
            older = dict(older_displacement=displacement, older_thickness=columns[:, -1],
                         older_dt=history.older_dt)
            columns = columns[:, :-k]
        if history.regulator is not None:
            previous, columns = columns[:, -1], columns[:, :-1]
        if history.mean_curvature is not None:
            curvature, columns = columns[:, -1], columns[:, :-1]
        displacement = cell.held_on_mirrors(state.mesh, columns[:, :-1])
        history = History(displacement, columns[:, -1], history.dt, previous, curvature,
                          **older)
    return replace(state, lagged_tension=lagged, history=history, regulator=regulator)


def _regulator_conserved(before: State, after: State, total) -> State:
    """``after`` with its carried regulator (and the history's, on the previous surface)
    scaled to the totals ``total(mesh, c) = ∫c dA`` they had on the old mesh: interpolation
    does not keep an integral, the conservation law does (docs/model.md §9)."""

    def scaled(c, old_total, mesh):
        new_total = total(mesh, c)
        return c * (old_total / new_total) if new_total > 0 else c

    regulator = scaled(after.regulator, total(before.mesh, before.regulator), after.mesh)
    history = after.history
    if history is not None and history.regulator is not None:
        old_previous = before.mesh.with_nodes(before.mesh.nodes + before.history.displacement)
        new_previous = after.mesh.with_nodes(after.mesh.nodes + history.displacement)
        history = replace(history, regulator=scaled(
            history.regulator, total(old_previous, before.history.regulator), new_previous))
    return replace(after, regulator=regulator, history=history)
