"""Time evolution: solve, update the thickness, move the surface (section "System evolution").

One step from ``t_n`` to ``t_{n+1} = t_n + Δt``:

1. solve ``(U, ω, P)`` on ``x_n`` with ``T_n`` (the pressure is chosen so that the moved
   surface encloses the volume the program prescribes at ``t_{n+1}``);
2. thickness, semi-implicit ``eq:thickness_discrete``:
   ``(T_{n+1} - T_n)/Δt = -T_{n+1} a:Δ_{n+1} - T_{n+1} k_d + v_p (1 - H_n T_{n+1})``,
   with a:Δ and H projected onto the P2 nodes (the nodes move with the material, so this is
   the material derivative); with ``thickness_diffusion`` D > 0 a backward-Euler diffusion
   step ``(M + ΔtDK) T_{n+1} = M T*`` follows on the surface ``x_n`` (Lie splitting);
3. geometry ``x_{n+1} = x_n + Δt U`` (``eq:geometry-update``); the director is reset to the new
   normal, which the next solve recomputes from the geometry.

With ``adaptive`` time stepping the next Δt is the largest one with
``|U_a - U_b| Δt <= cfl |x_a - x_b|`` on every half-edge (no node pair moves by more than a
fraction ``cfl`` of its distance: the Lagrangian mesh cannot tangle; a rigid motion is free),
``Δt <= tension_cfl · t_tension`` (stability of the explicit surface update under tension,
docs/model.md §7.3) and ``max|Ṫ/T| Δt <= max_thickness_change``, at most ``dt_max``
and growing by at most 1.5× per step.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from activeshell.activity import Activity
from activeshell.errors import ParameterError
from activeshell.fem.diffusion import SurfaceDiffusion
from activeshell.fem.projection import P2Projector
from activeshell.geometry.measures import enclosed_volume, surface_area
from activeshell.geometry.mesh import SurfaceMesh
from activeshell.model.parameters import Material
from activeshell.solver.step import ShellSolver, StepResult
from activeshell.solver.volume import VolumeProgram


@dataclass(frozen=True)
class TimeControl:
    """Fixed or adaptive time step (``dt`` is the fixed / maximum step)."""

    dt: float
    t_end: float
    adaptive: bool = False
    cfl: float = 0.25
    max_thickness_change: float = 0.05
    dt_min: float = 1e-6
    thickness_scheme: str = "semi_implicit"
    tension_cfl: float = 1.0

    def __post_init__(self) -> None:
        if self.thickness_scheme not in THICKNESS_SCHEMES:
            raise ParameterError(f"unknown thickness scheme {self.thickness_scheme!r}; choose "
                                 f"one of {', '.join(THICKNESS_SCHEMES)}")


THICKNESS_SCHEMES = ("semi_implicit", "exponential")


@dataclass(frozen=True, eq=False)
class State:
    """Everything needed to continue a run: time, geometry, thickness, next step size, and the
    remeshing diagnostics of how this state was reached (reported in its time-series row)."""

    step: int
    time: float
    mesh: SurfaceMesh
    thickness: np.ndarray
    dt: float
    remeshed: dict = field(default_factory=dict)


@dataclass(eq=False)
class StepRecord:
    """The snapshot at ``state.time`` (before the update) and the step size taken from it."""

    state: State
    result: StepResult
    dt: float
    volume: float
    area: float
    divergence: np.ndarray      # a:Δ at the nodes
    mean_curvature: np.ndarray  # H at the nodes
    max_curvature: np.ndarray   # κ_max, the largest principal curvature in magnitude, at nodes


class Evolution:
    """Advances a :class:`State` by one step; the step is a function ``state -> state``."""

    def __init__(self, solver: ShellSolver, activity: Activity, volume: VolumeProgram,
                 control: TimeControl) -> None:
        self.solver = solver
        self.activity = activity
        self.volume = volume
        self.control = control
        self._per_topology: dict[type, tuple[np.ndarray, object]] = {}

    @property
    def material(self) -> Material:
        return self.solver.material

    def _operator(self, kind: type, mesh):
        """The ``kind`` (P2Projector, SurfaceDiffusion) of ``mesh``'s topology, built once."""
        cached = self._per_topology.get(kind)
        if cached is None or cached[0] is not mesh.triangles:
            cached = self._per_topology[kind] = (mesh.triangles, kind(mesh))
        return cached[1]

    def snapshot(self, state: State, dt: float) -> StepRecord:
        """Solve at ``state`` for a step of size ``dt`` (``dt = 0``: rate constraint only)."""
        mesh = state.mesh
        volume = enclosed_volume(mesh)
        area = surface_area(mesh) * mesh.multiplicity
        t1 = state.time + dt
        if dt > 0:
            target = self.volume.target(state.time, t1, volume, area)
            rate = self.volume.rate(state.time, volume, area)
            res = self.solver.solve(mesh, state.thickness, self.activity, volume_rate=rate,
                                    volume_target=None if target is None else (target, dt))
        else:
            # final snapshot: the instantaneous rate the program prescribes
            rate = self.volume.rate(state.time, volume, area)
            res = self.solver.solve(mesh, state.thickness, self.activity, volume_rate=rate)
        geo = res.geometry
        div_q = res.strain_rates[..., 0] + res.strain_rates[..., 1]
        nodal = self._operator(P2Projector, mesh)(
            geo, np.stack([div_q, res.mean_curvature, res.max_curvature], axis=-1))
        return StepRecord(state, res, dt, volume, area, nodal[:, 0], nodal[:, 1], nodal[:, 2])

    def thickness_rate(self, record: StepRecord) -> np.ndarray:
        """``Ṫ = -T a:Δ - T k_d + v_p (1 - H T)`` at the nodes (eq:thickness)."""
        T = record.state.thickness
        m = self.material
        return (-T * record.divergence - T * m.depolymerization
                + m.polymerization * (1.0 - record.mean_curvature * T))

    def update(self, record: StepRecord) -> State:
        """Apply the thickness and geometry updates of the snapshot's step."""
        state, dt = record.state, record.dt
        thickness = self.new_thickness(record)
        mesh = state.mesh.with_nodes(state.mesh.nodes + dt * record.result.velocity)
        return replace(state, step=state.step + 1, time=state.time + dt, mesh=mesh,
                       thickness=thickness, dt=self.next_dt(record, dt), remeshed={})

    def new_thickness(self, record: StepRecord) -> np.ndarray:
        """``T_{n+1}``: the local update, then the optional diffusion step."""
        thickness = self.local_thickness(record)
        diffusivity = self.material.thickness_diffusion
        if diffusivity > 0 and record.dt > 0:
            diffuse = self._operator(SurfaceDiffusion, record.state.mesh)
            thickness = diffuse(record.result.geometry, thickness, record.dt * diffusivity)
        return thickness

    def local_thickness(self, record: StepRecord) -> np.ndarray:
        """``T*`` from ``Ṫ = -λ T + v_p``, ``λ = a:Δ_{n+1} + k_d + v_p H_n``.

        ``semi_implicit`` is eq:thickness_discrete, ``T_{n+1} = (T_n + Δt v_p)/(1 + Δt λ)``;
        ``exponential`` integrates the same linear equation exactly over the step,
        ``T_{n+1} = T_n e^{-λΔt} + v_p Δt φ(-λΔt)`` with ``φ(z) = (e^z - 1)/z`` — same data,
        a smaller first-order error, and positive for any Δt.
        """
        state, dt, m = record.state, record.dt, self.material
        lam = record.divergence + m.depolymerization + m.polymerization * record.mean_curvature
        if self.control.thickness_scheme == "exponential":
            z = -lam * dt
            small = np.abs(z) < 1e-8
            phi = np.where(small, 1.0 + 0.5 * z, np.expm1(z) / np.where(small, 1.0, z))
            return state.thickness * np.exp(z) + dt * m.polymerization * phi
        denom = 1.0 + dt * lam
        if np.any(denom <= 0):
            raise ParameterError(
                f"time step {dt:g} too large at t = {state.time:g}: the semi-implicit thickness "
                "update loses positivity (strong compression); reduce time.dt, use adaptive "
                "steps or time.thickness_scheme = 'exponential'")
        return (state.thickness + dt * m.polymerization) / denom

    def next_dt(self, record: StepRecord, dt: float) -> float:
        c = self.control
        if not c.adaptive:
            return c.dt
        rate = float(np.abs(self.thickness_rate(record) / record.state.thickness).max())
        limits = [c.dt, 1.5 * max(dt, c.dt_min), c.cfl * mesh_distortion_time(
            record.state.mesh, record.result.velocity), c.tension_cfl * record.result.tension_time]
        if rate > 0:
            limits.append(c.max_thickness_change / rate)
        return max(min(limits), c.dt_min)

    def step_size(self, state: State) -> float:
        """The step to take from ``state`` (clipped so that ``t_end`` is hit exactly)."""
        remaining = self.control.t_end - state.time
        dt = min(state.dt, remaining)
        if remaining - dt < 1e-9 * self.control.dt:
            dt = remaining
        return dt


def mesh_distortion_time(mesh: SurfaceMesh, velocity: np.ndarray) -> float:
    """``min |x_a - x_b| / |U_a - U_b|`` over the half-edges (corner to mid-edge node) of the
    P2 mesh: the time in which the flow would move some node pair by its own distance."""
    mid = mesh.n_vertices + np.arange(mesh.n_edges)
    a = np.concatenate([mesh.edges[:, 0], mesh.edges[:, 1]])
    b = np.concatenate([mid, mid])
    length = np.linalg.norm(mesh.nodes[a] - mesh.nodes[b], axis=1)
    rel = np.linalg.norm(velocity[a] - velocity[b], axis=1)
    with np.errstate(divide="ignore"):
        return float(np.min(np.where(rel > 0, length / rel, np.inf)))
