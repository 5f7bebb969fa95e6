"""One time step's saddle point, written once for every kind of surface.

eq:discr-Lagrangian / eq:Lagrangian-volume-change: the discrete force balance of the chosen
formulation (the Rayleighian's stationarity or the virtual-power statement, see
:mod:`activeshell.model.operator`) plus one scalar constraint ``∫ U·n dA = V̇`` with the pressure
``P`` as multiplier (``P > 0``: the inside pushes outward)::

    K x - P g = -f,    gᵀ x = V̇

solved with one factorisation of ``K`` and two right-hand sides (Schur complement on ``P``).

The pipeline is discretise -> assemble -> constrain -> solve -> diagnose (:func:`solve_saddle`).
A kind of surface (:class:`Kind`: the triangulated surface of :mod:`activeshell.solver.step`,
the meridian of :mod:`activeshell.solver.axisymmetric`) gives only its discretisation — the
geometry, kinematics and dof map, its constraints (mirror planes and pins, or the regularity
dofs on the axis), the linear solve, the removal of rigid motion, and how ``U``, ``ω`` and ``θ``
are read off ``x``. The element system, the pressure, the residual and the diagnostics are here.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from typing import Any, Protocol

import numpy as np

from activeshell.activity import ActivityPattern
from activeshell.enums import ThinCheck
from activeshell.errors import ParameterError, SolverError
from activeshell.fem.assembly import assemble_vector
from activeshell.fem.element_geometry import ElementGeometry
from activeshell.fem.meridian_elements import MeridianGeometry
from activeshell.model.constitutive import max_principal_curvature
from activeshell.model.diagnostics import dissipation_and_power
from activeshell.model.operator import PointModel, element_loads, element_matrices, point_model
from activeshell.model.parameters import Material, Terms
from activeshell.model.tension_stiffness import isotropic_tension, passive_isotropic_tension
from activeshell.solver.contact import (
    MAX_ACTIVE_SET_SOLVES,
    ContactOutcome,
    ContactPoints,
    ContactStep,
)
from activeshell.solver.volume import pressure_for_target

Geometry = ElementGeometry | MeridianGeometry
#: a number (uniform) or one value per node
Nodal = float | np.ndarray
#: nodal activity, or a pattern evaluated at the nodes
Activity = float | np.ndarray | ActivityPattern


@dataclass(eq=False)
class StepResult:
    """Solution of one step and its diagnostics.

    On a triangulated surface: ``velocity (n_nodes, 3)``, ``director_rate (n_edges, 3)`` (ω at
    the edge nodes), ``theta (n_edges, 2)`` (ω in the edge frames) and an
    :class:`~activeshell.fem.element_geometry.ElementGeometry`. On an axisymmetric meridian:
    ``velocity (n_nodes, 2)`` as ``(u_r, u_z)``, ``director_rate (n_vertices, 2)``, ``theta
    (n_vertices,)`` with ``ω = θ p`` and a
    :class:`~activeshell.fem.meridian_elements.MeridianGeometry`. Both: ``pressure``,
    ``volume_rate`` (whole cell), ``strain_rates (ne, nq, 8)`` (Mandel Δ, Ω, γ), ``totals``
    (integrals over the simulated surface: dissipations ``D_*``, powers ``P_*``),
    ``densities`` (per-element means, ``(ne,)``), ``residual`` (relative residual of the
    discrete force balance), ``solver`` (the linear solver's name), ``n_dofs``, ``timings``
    (wall time per phase).
    """

    velocity: np.ndarray
    director_rate: np.ndarray
    theta: np.ndarray
    pressure: float
    volume_rate: float
    strain_rates: np.ndarray
    totals: dict[str, float]
    densities: dict[str, np.ndarray]
    residual: float
    solver: str
    n_dofs: int
    timings: dict[str, float] = field(default_factory=dict)
    mean_curvature: np.ndarray | None = None  # H at the quadrature points, (ne, nq)
    max_curvature: np.ndarray | None = None   # κ_max = |H| + sqrt(H² - G) there, (ne, nq)
    geometry: Geometry | None = None  # the solve's point geometry
    pressure_rate: float | None = None  # P of the instantaneous constraint ∫U·n = V̇
    #: 1 / (fastest tension-driven relaxation rate of normal modes), docs/model.md §7.3
    tension_time: float = float("inf")
    bending_time: float = float("inf")  # elastic bending relaxation (bending_relaxation_time)
    #: max T κ_max over the quadrature points: below 1 in the thin-shell regime
    thickness_curvature_max: float = 0.0
    #: the isotropic passive tension τ_p = tr N_p / 2 at the quadrature points, (ne, nq)
    passive_tension: np.ndarray | None = None
    contact: ContactOutcome | None = None  # what a confinement's contact did in this solve


@dataclass(eq=False)
class Discretisation:
    """What the shared steps need of one solve's discretisation; a kind adds its own fields.

    ``B (ne, nq, 8, n_local)`` maps the element dofs to the strain rates at the points
    (eq:discr-Delta_ind, eq:discr-Omega_ind, eq:discr-gamma_ind); the element's velocity dofs
    come first, node by node. ``T``, ``zeta``, ``curvature``, ``H``, ``G`` are point fields,
    ``l2g (ne, n_local)`` the dof map, ``held`` the dofs the symmetry or regularity
    constraints replace (not part of the residual), ``volume`` the whole-cell volume of the
    surface at other node positions, ``work`` reusable element-matrix buffers (or None).
    """

    surface: Any  # a SurfaceMesh or a Meridian: nodes, multiplicity
    geo: Geometry
    B: np.ndarray
    T: np.ndarray
    zeta: np.ndarray
    curvature: np.ndarray
    H: np.ndarray
    G: np.ndarray
    l2g: np.ndarray
    n_dofs: int
    held: np.ndarray
    volume: Callable[[np.ndarray], float]
    work: dict | None

    def reduced_residual(self, residual: np.ndarray) -> np.ndarray:
        """The assembled residual on the equations the solve enforces (a kind with
        multipoint constraints maps it onto its reduced dofs)."""
        out = residual.copy()
        out[self.held] = 0.0
        return out


@dataclass(eq=False)
class System:
    """Element arrays and the assembled operator and right-hand sides."""

    pm: PointModel
    K_e: np.ndarray
    f_e: np.ndarray | None
    g_e: np.ndarray
    f: np.ndarray
    g: np.ndarray
    K: Any  # a scipy sparse matrix
    #: the contact's (6, 6) stiffness of the rigid motions (ContactPoints.rigid_stiffness)
    contact: np.ndarray | None = None


class Kind(Protocol):
    """A kind of surface: its discretisation, constraints and linear solve."""

    material: Material
    terms: Terms
    thin_check: ThinCheck

    @property
    def linear_name(self) -> str: ...

    def tension_stiffness(self, geo: Any, tension: np.ndarray) -> np.ndarray:
        """Element Hessian ``(ne, n_u, n_u)`` of ``∫ τ dA`` in the velocity dofs."""

    def discretise(self, surface: Any, thickness: Nodal, activity: Activity
                   ) -> Discretisation:
        """Checked nodal inputs, geometry, kinematics, dof map and point fields."""

    def assemble_matrix(self, d: Discretisation, K_e: np.ndarray) -> Any:
        """The global sparse operator from the element matrices."""

    def constrain(self, d: Discretisation, system: System, repin: bool) -> Any:
        """Apply the constraints; returns what :meth:`solve_linear` needs of them."""

    def solve_linear(self, d: Discretisation, system: System, constrained: Any,
                     rhs: np.ndarray, timings: dict[str, float]
                     ) -> tuple[np.ndarray, np.ndarray]:
        """``(x_f, x_g)`` for the two right-hand-side columns ``rhs = [-f, g]``."""

    def without_rigid_motion(self, d: Discretisation, x: np.ndarray) -> np.ndarray:
        """``x`` without the rigid motion the solve leaves free."""

    def fields(self, d: Discretisation, x: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(velocity, director_rate, theta)`` read off ``x``."""

    def apply(self, A: np.ndarray, x_loc: np.ndarray) -> np.ndarray:
        """Element arrays ``A (ne, ..., i)`` applied to the element dofs ``x_loc (ne, i)``:
        ``K_e x`` and the strain rates ``B x`` (each kind keeps its own summation order, so
        that its results do not move in the last bit)."""


def solve_saddle(kind: Kind, surface: Any, thickness: Nodal, activity: Activity,
                 volume_rate: float | None = 0.0,
                 volume_target: tuple[float, float] | None = None,
                 implicit_dt: float = 0.0, lagged_tension: Nodal | None = None,
                 base_nodes: np.ndarray | None = None, contact: ContactStep | None = None
                 ) -> StepResult:
    """The one pipeline: discretise -> assemble -> constrain -> solve -> diagnose (see
    ``ShellSolver.solve`` for the arguments). With ``contact`` the solve is repeated with the
    contact's penalty on the active set until that set no longer changes
    (:mod:`activeshell.solver.contact`)."""
    timings: dict[str, float] = {}
    with timed_phase(timings, "geometry"):
        check_volume_rate(volume_rate)
        d = kind.discretise(surface, thickness, activity)
        thinness = _check_thin(d.T, d.H, d.G, kind.thin_check is ThinCheck.ERROR)
    with timed_phase(timings, "assemble"):
        system = assemble(d, kind, implicit_dt, lagged_tension, base_nodes)
    points = active = None
    if contact is not None:
        with timed_phase(timings, "contact"):
            nodes = d.surface.nodes if base_nodes is None else base_nodes
            points = ContactPoints(contact, d.geo, nodes, implicit_dt, base_nodes is None)
            active = points.first_guess
            penalised = _ContactedSystem(system, d, kind, points)
    solves = 0
    while True:
        solves += 1
        if points is not None:
            with timed_phase(timings, "contact"):
                system = penalised.with_contact(active)
        x, pressure, pressure_rate = _solve_once(d, kind, system, implicit_dt, volume_rate,
                                                 volume_target, base_nodes, timings)
        if points is None:
            break
        u_loc = x[d.l2g[:, :_velocity_dofs(d.geo)]]
        predicted = points.predicted(u_loc)
        settled = predicted < 0
        if settled_within(predicted, active, settled):
            break
        if solves == MAX_ACTIVE_SET_SOLVES:
            raise SolverError(
                f"the contact's active set did not settle in {solves} solves: reduce time.dt; "
                "if the cell is whole and touches its confinement on one side only, nothing "
                "balances that push but the cell's own free translation, which the solve "
                "holds (an asymmetric shape in a shell; not supported, docs/confinement.md)")
        active = settled
    with timed_phase(timings, "diagnostics"):
        result = diagnose(d, kind, system, x, pressure, pressure_rate)
        if points is not None:
            result.contact = points.outcome(u_loc, active, solves)
            result.totals["P_contact"] = result.contact.power
            # an element field: a nodal projection of a pressure that jumps at the contact
            # line would overshoot it
            result.densities["contact_pressure"] = d.geo.element_means(result.contact.pressure)
    result.timings = timings
    result.thickness_curvature_max = thinness
    return result


#: the active set is settled when the points it would still change lie within this fraction
#: of the solve's deepest penetration of the contact (ℓ = p_max/k) from the obstacle
SETTLED_FRACTION = 0.1


def settled_within(predicted: np.ndarray, active: np.ndarray, settled: np.ndarray) -> bool:
    """The active set ``active`` is consistent with the gaps it gave (``settled = predicted <
    0``) but for points within ``SETTLED_FRACTION`` ℓ of the obstacle: a point whose gap is
    that close to zero flips between two sets that differ by it alone (a two-cycle seen on a
    whole sphere in a cavity, |g| ≈ 0.03 ℓ), and either choice changes its traction by at
    most 0.1 p_max at that point."""
    changed = settled != active
    if not changed.any():
        return True
    depth = float(-predicted[active].min()) if active.any() else 0.0
    return bool(np.abs(predicted[changed]).max() <= SETTLED_FRACTION * max(depth, 0.0))


def _solve_once(d: Discretisation, kind: Kind, system: System, implicit_dt: float,
                volume_rate: float | None, volume_target: tuple[float, float] | None,
                base_nodes: np.ndarray | None, timings: dict[str, float]
                ) -> tuple[np.ndarray, float, float | None]:
    """Constrain, factor and solve the assembled system; ``(x, P, P_rate)`` without the rigid
    motion the solve leaves free."""
    with timed_phase(timings, "constraints"):
        constrained = kind.constrain(d, system, implicit_dt > 0)
    rhs = np.stack([-system.f, system.g], axis=1)
    x_f, x_g = kind.solve_linear(d, system, constrained, rhs, timings)
    if not (np.all(np.isfinite(x_f)) and np.all(np.isfinite(x_g))):
        raise SolverError("the linear solve returned non-finite values")
    x, pressure, pressure_rate = with_pressure(d, system.g, x_f, x_g, volume_rate,
                                               volume_target, base_nodes)
    return kind.without_rigid_motion(d, x), pressure, pressure_rate


class _ContactedSystem:
    """The system with the contact's element arrays added to the rows of the elements that
    carry an active point (the other rows, and the free system, are left bit for bit)."""

    def __init__(self, system: System, d: Discretisation, kind: Kind,
                 points: ContactPoints) -> None:
        self.system = system
        self.d = d
        self.kind = kind
        self.points = points
        self.n_u = _velocity_dofs(d.geo)
        self.handed_out = False

    def with_contact(self, active: np.ndarray) -> System:
        s, d, n_u = self.system, self.d, self.n_u
        elements, K_c, F_c = self.points.element_arrays(active)
        if elements.size == 0:
            if not self.handed_out:   # the free system itself (bit for bit without contact)
                self.handed_out = True
                return s
            # a fresh matrix: constraining the free system's in place already pinned it
            return replace(s, K=self.kind.assemble_matrix(d, s.K_e))
        K_e = s.K_e.copy()
        K_e[elements, :n_u, :n_u] += K_c
        f_e = np.zeros(d.l2g.shape) if s.f_e is None else s.f_e.copy()
        f_e[elements, :n_u] -= F_c
        return System(s.pm, K_e, f_e, s.g_e, assemble_vector(d.l2g, f_e, d.n_dofs), s.g,
                      self.kind.assemble_matrix(d, K_e), self.points.rigid_stiffness(active))


def assemble(d: Discretisation, kind: Kind, implicit_dt: float = 0.0,
             lagged_tension: Nodal | None = None, base_nodes: np.ndarray | None = None
             ) -> System:
    """Element matrices and loads of the formulation (eq:discr-Rayleighian or eq:weak_form),
    the volume-flux vector g, and their global assembly.

    ``implicit_dt`` > 0 adds ``implicit_dt K_τ`` (the kind's tension stiffness) on the velocity
    dofs: the active tension's load on the surface moved by ``implicit_dt U``, to first order.
    ``lagged_tension`` (nodal) adds a passive tension, known from the previous solve, to the
    tension of ``K_τ``. With ``base_nodes`` the step ends at ``base + implicit_dt U`` rather
    than at ``x + implicit_dt U`` (a two-step scheme), so the load there adds ``K_τ (x - base)``
    to the right-hand side."""
    pm = point_model(d.T, d.zeta, d.curvature, kind.material, kind.terms)
    K_e = element_matrices(d.B, d.geo.weights, pm.stiffness, d.work)
    n_u = _velocity_dofs(d.geo)
    tension = None
    if implicit_dt > 0:
        passive = (None if lagged_tension is None
                   else d.geo.interpolate(nodal_field("lagged tension", lagged_tension,
                                                      d.surface)))
        tension = isotropic_tension(pm.active, passive)
        if tension is not None:
            K_tau = kind.tension_stiffness(d.geo, tension)
            K_e[:, :n_u, :n_u] += implicit_dt * K_tau
    f_e = element_loads(d.B, d.geo.weights, pm.sigma_active) if pm.active else None
    if implicit_dt > 0 and base_nodes is not None and tension is not None:
        offset = np.zeros(d.n_dofs)
        offset[: base_nodes.size] = (d.surface.nodes - base_nodes).ravel()
        if f_e is None:
            f_e = np.zeros(d.l2g.shape)
        f_e[:, :n_u] -= np.einsum("eij,ej->ei", K_tau, offset[d.l2g[:, :n_u]])
    g_e = volume_flux(d.geo, d.l2g.shape[1])
    f = assemble_vector(d.l2g, f_e, d.n_dofs) if f_e is not None else np.zeros(d.n_dofs)
    g = assemble_vector(d.l2g, g_e, d.n_dofs)
    return System(pm, K_e, f_e, g_e, f, g, kind.assemble_matrix(d, K_e))


def volume_flux(geo: Geometry, n_local: int) -> np.ndarray:
    """Element vectors ``g_e (ne, n_local)`` of the flux ``∫ U·n dA`` (eq:Lagrangian-volume-
    change): ``∫ φ_a n dA`` on the velocity dofs, zero on the director dofs."""
    n_u = _velocity_dofs(geo)
    g_e = np.zeros((geo.weights.shape[0], n_local))
    g_e[:, :n_u] = np.einsum("eq,qa,eqc->eac", geo.weights, geo.p2,
                             geo.normals).reshape(-1, n_u)
    return g_e


def with_pressure(d: Discretisation, g: np.ndarray, x_f: np.ndarray, x_g: np.ndarray,
                  volume_rate: float | None, volume_target: tuple[float, float] | None,
                  base_nodes: np.ndarray | None = None
                  ) -> tuple[np.ndarray, float, float | None]:
    """``x = x_f + P x_g`` with the pressure of the volume constraint (Schur complement).

    ``pressure_rate`` is the multiplier of the instantaneous constraint ``g·x = V̇`` (None
    without a rate, or when ``g·K⁻¹g <= 0``); ``volume_target = (V, dt)`` instead chooses P so
    that ``x + dt U`` (``base_nodes + dt U`` where given) encloses V. A degenerate constraint
    is an error only where the rate constraint gives P."""
    multiplicity = d.surface.multiplicity
    stiffness = float(g @ x_g)
    pressure_rate = None
    if volume_rate is not None and stiffness > 0:
        pressure_rate = (volume_rate / multiplicity - float(g @ x_f)) / stiffness
    if volume_target is not None:
        pressure = pressure_for_volume(d, x_f, x_g, g, *volume_target, base_nodes)
    elif volume_rate is None:
        return x_f, 0.0, pressure_rate
    elif pressure_rate is None:
        raise SolverError("volume constraint is degenerate (g·K⁻¹g <= 0)")
    else:
        pressure = pressure_rate
    return x_f + pressure * x_g, pressure, pressure_rate


def pressure_for_volume(d: Discretisation, x_f: np.ndarray, x_g: np.ndarray, g: np.ndarray,
                        target: float, dt: float, base_nodes: np.ndarray | None = None
                        ) -> float:
    """P such that ``x + dt (U_f + P U_g)`` encloses the whole-cell volume ``target``
    (eq:Lagrangian-volume-change over one step; ``x`` is ``base_nodes`` where given)."""
    m = d.surface.multiplicity
    nodes = d.surface.nodes if base_nodes is None else base_nodes
    return pressure_for_target(
        d.volume, nodes, x_f[: nodes.size].reshape(nodes.shape),
        x_g[: nodes.size].reshape(nodes.shape), float(g @ x_f) * m, float(g @ x_g) * m,
        target, dt)


def relative_residual(d: Discretisation, kind: Kind, system: System, x_loc: np.ndarray,
                      pressure: float) -> float:
    """``|K x - P g + f| / max(|f|, |P g|)`` over the dofs the constraints do not replace."""
    r_e = kind.apply(system.K_e, x_loc) - pressure * system.g_e
    if system.f_e is not None:
        r_e += system.f_e
    residual_vec = d.reduced_residual(assemble_vector(d.l2g, r_e, d.n_dofs))
    scale = max(np.linalg.norm(system.f), abs(pressure) * np.linalg.norm(system.g), 1e-300)
    return float(np.linalg.norm(residual_vec) / scale)


def diagnose(d: Discretisation, kind: Kind, system: System, x: np.ndarray, pressure: float,
             pressure_rate: float | None) -> StepResult:
    """Residual of the discrete balance, strain rates, dissipation and power terms (the
    pressure's power ``P ∫U·n dA`` among them), curvature and the tension time scale."""
    x_loc = x[d.l2g]
    residual = relative_residual(d, kind, system, x_loc, pressure)
    E = kind.apply(d.B, x_loc)   # (ne, nq, 8)
    totals, densities = dissipation_and_power(E, system.pm, d.geo)
    flux = float(system.g @ x)
    totals["P_pressure"] = pressure * flux
    velocity, director_rate, theta = kind.fields(d, x)
    return StepResult(
        velocity=velocity, director_rate=director_rate, theta=theta, pressure=float(pressure),
        volume_rate=flux * d.surface.multiplicity, strain_rates=E, totals=totals,
        densities=densities, residual=residual, solver=kind.linear_name, n_dofs=d.n_dofs,
        mean_curvature=d.H, max_curvature=max_principal_curvature(d.H, d.G), geometry=d.geo,
        pressure_rate=pressure_rate,
        passive_tension=passive_isotropic_tension(system.pm.stiffness, E),
        bending_time=bending_relaxation_time(d.T, kind.material, kind.terms.passive_weight),
        tension_time=tension_relaxation_time(d.T, d.zeta, d.H, d.G, kind.material,
                                             kind.terms.passive_weight))


def _velocity_dofs(geo: Geometry) -> int:
    """Velocity dofs of an element: P2 nodes times components (18 on a triangle, 6 on a
    meridian element)."""
    return geo.p2.shape[1] * geo.normals.shape[-1]


@contextmanager
def timed_phase(timings: dict[str, float] | None, phase: str) -> Iterator[None]:
    """Add the wall time of the block to ``timings[phase]`` (nothing if ``timings`` is None)."""
    t0 = time.perf_counter()
    yield
    if timings is not None:
        timings[phase] = timings.get(phase, 0.0) + time.perf_counter() - t0


def nodal_field(name: str, value: Nodal, mesh: Any) -> np.ndarray:
    """``value`` (a number or nodal values) as a checked array of ``mesh.n_nodes`` values."""
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(mesh.n_nodes, float(arr))
    if arr.shape != (mesh.n_nodes,):
        raise ParameterError(f"{name} must be a number or an array of {mesh.n_nodes} nodal "
                             f"values, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ParameterError(f"{name} contains NaN or infinite values")
    return arr


def nodal_thickness(thickness: Nodal, mesh: Any) -> np.ndarray:
    """The nodal thickness, checked finite and positive."""
    T_nodes = nodal_field("thickness", thickness, mesh)
    if np.any(T_nodes <= 0):
        raise ParameterError(f"thickness must be positive; min is {T_nodes.min():g}")
    return T_nodes


def check_volume_rate(volume_rate: float | None) -> None:
    """Reject a non-finite imposed dV/dt (None: no volume constraint)."""
    if volume_rate is not None and not np.isfinite(volume_rate):
        raise ParameterError(f"volume_rate must be finite, got {volume_rate!r}")


def tension_relaxation_time(T: np.ndarray, zeta: np.ndarray, H: np.ndarray, G: np.ndarray,
                            material: Material, passive_weight: float = 1.0) -> float:
    """``min 8wμT²κ / (√12 τ)`` over the quadrature points, with τ = ζT/2 + 2μ(k_d T - v_p) the
    isotropic active tension, κ = |b|/√2 (1/R on a sphere) and w the passive weight of the
    formulation (2 for the rayleighian, 1 for virtual power).

    A normal mode of wavenumber q relaxes at ``τq² / (w(4μTκ² + μT³q⁴/3))``; the maximum over q
    is ``√12 τ / (8wμT²κ)``. The explicit geometry update needs Δt below about twice the inverse
    (docs/model.md §7.3); the factor is checked on the cytokinesis band, not derived exactly.
    """
    m = material
    tau = np.maximum(0.5 * zeta * T + 2.0 * m.viscosity * (m.depolymerization * T
                                                            - m.polymerization), 0.0)
    kappa = np.sqrt(np.maximum(2.0 * H * H - G, 0.0))  # |b|/√2 = sqrt((κ1² + κ2²)/2)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(tau > 0, 8.0 * passive_weight * m.viscosity * T * T * kappa
                     / (np.sqrt(12.0) * tau), np.inf)
    return float(t.min())


def bending_relaxation_time(T: np.ndarray, material: Material,
                            passive_weight: float = 1.0) -> float:
    """``min w μ T³ / (2 k_b)`` over the quadrature points: the relaxation time of a change of
    mean curvature under the elastic bending moment (docs/model.md §8), inf without k_b.

    The elastic moment ``k_b (2H) a`` is a load, taken at the start of the step. Against the
    passive bending moment ``w μT³/3 𝒜Ω`` (an isotropic rate ``Ω = ω a`` gives ``w μT³ ω a``,
    and ``d(2H)/dt = 2ω``) a perturbation of 2H decays at ``2 k_b / (w μ T³)``, whatever its
    wavelength, so the explicit step needs Δt below twice this time. Measured on the
    division cell (w = 2, T ≈ 0.0194, Δt ≈ 0.009): k_b = 1e-3 (Δt/time = 1.2) runs, k_b = 3e-3
    (3.7) blows up."""
    k_b = material.bending_rigidity
    if k_b <= 0:
        return float("inf")
    # a thickness not positive at a point (a P2 interpolant dipping below 0 beside a spike)
    # has no relaxation time left: 0, so the step falls to dt_min and the run ends there
    return float(passive_weight * material.viscosity * max(float(T.min()), 0.0) ** 3
                 / (2.0 * k_b))


def _check_thin(T: np.ndarray, H: np.ndarray, G: np.ndarray, strict: bool) -> float:
    """Max of T κ_max; with ``strict``, reject a thickness not smaller than the local radius of
    curvature (T κ >= 1). In a time loop (not strict) a fold or a furrow may get there locally:
    the run goes on, warns once, and the time series reports the value."""
    kappa = max_principal_curvature(H, G)
    ratio = T * kappa
    worst = np.unravel_index(np.argmax(ratio), ratio.shape)
    if ratio[worst] >= 1.0 and strict:
        raise ParameterError(
            f"thickness T = {T[worst]:.4g} is not smaller than the local radius of curvature "
            f"1/κ = {1.0 / kappa[worst]:.4g} (element {worst[0]}); the thin-shell laws need T < R")
    return float(ratio[worst])
