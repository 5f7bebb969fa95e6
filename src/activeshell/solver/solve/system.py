"""The discretised system of one solve, and what a kind of surface gives the pipeline.

A kind of surface (:class:`Discretiser`: the triangulated surface of
:mod:`activeshell.solver.discretisation.triangulated`, the meridian of
:mod:`activeshell.solver.discretisation.meridian`) gives only its discretisation — the
geometry, kinematics and dof map, its constraints (mirror planes and pins, or the regularity
dofs on the axis), the linear solve, the removal of rigid motion, and how ``U``, ``ω`` and
``θ`` are read off ``x``. The element system, the pressure, the residual and the diagnostics
are the pipeline's (:mod:`activeshell.solver.solve.pipeline`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from activeshell.enums import ThinCheck
from activeshell.geometry.surface import CellSurface
from activeshell.model.parameters import Material, Terms
from activeshell.solver.contact import PointSpace
from activeshell.solver.solve.element_work import ElementWork
from activeshell.solver.solve.inputs import Activity, Nodal
from activeshell.solver.solve.request import SolveRequest
from activeshell.solver.solve.result import Geometry, StepResult


@dataclass(eq=False)
class Discretisation:
    """What the shared steps need of one solve's discretisation; a kind adds its own fields.

    ``elements`` forms the element system and the point diagnostics
    (:mod:`activeshell.solver.solve.element_work`: the strain rates of eq:discr-Delta_ind,
    eq:discr-Omega_ind, eq:discr-gamma_ind; the element's velocity dofs come first, node by
    node). ``T``, ``zeta``, ``curvature``, ``H``, ``G`` are point fields, ``l2g (ne,
    n_local)`` the dof map, ``held`` the dofs the symmetry or regularity constraints replace
    (not part of the residual), ``volume`` the whole-cell volume of the surface at other node
    positions.
    """

    surface: CellSurface
    geo: Geometry
    elements: ElementWork
    T: np.ndarray
    zeta: np.ndarray
    curvature: np.ndarray
    H: np.ndarray
    G: np.ndarray
    l2g: np.ndarray
    n_dofs: int
    held: np.ndarray
    volume: Callable[[np.ndarray], float]

    def reduced_residual(self, residual: np.ndarray) -> np.ndarray:
        """The assembled residual on the equations the solve enforces (a kind with
        multipoint constraints maps it onto its reduced dofs)."""
        out = residual.copy()
        out[self.held] = 0.0
        return out


@dataclass(eq=False)
class System:
    """Element arrays and the assembled operator and right-hand sides."""

    K_e: np.ndarray
    f_e: np.ndarray | None
    g_e: np.ndarray
    f: np.ndarray
    g: np.ndarray
    K: Any  # a scipy sparse matrix
    #: the contact's (6, 6) stiffness of the rigid motions (ContactPoints.rigid_stiffness)
    contact: np.ndarray | None = None


class StepSolver(Protocol):
    """What the time stepper needs of a kind's step solver."""

    material: Material
    terms: Terms

    @property
    def linear_name(self) -> str: ...

    def solve(self, request: SolveRequest) -> StepResult:
        """``(U, ω, P)`` and the diagnostics of one solve."""


class Discretiser(StepSolver, PointSpace, Protocol):
    """A kind of surface: its discretisation, constraints and linear solve."""

    thin_check: ThinCheck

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

    def motion_dofs(self, d: Discretisation, previous_nodes: np.ndarray, dt: float
                    ) -> np.ndarray:
        """The dof vector of the motion that carries ``previous_nodes`` onto the solve's
        surface in ``dt``: ``(x - x_prev)/dt`` at the nodes, and the director rate of the
        change of the directors between the two surfaces."""

    def without_rigid_motion(self, d: Discretisation, x: np.ndarray) -> np.ndarray:
        """``x`` without the rigid motion the solve leaves free."""

    def fields(self, d: Discretisation, x: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(velocity, director_rate, theta)`` read off ``x``."""

    def apply(self, A: np.ndarray, x_loc: np.ndarray) -> np.ndarray:
        """Element arrays ``A (ne, ..., i)`` applied to the element dofs ``x_loc (ne, i)``:
        ``K_e x`` and the strain rates ``B x`` (each kind keeps its own summation order, so
        that its results do not move in the last bit)."""


def velocity_dofs(geo: Geometry) -> int:
    """Velocity dofs of an element: P2 nodes times components (18 on a triangle, 6 on a
    meridian element)."""
    return geo.p2.shape[1] * geo.normals.shape[-1]
