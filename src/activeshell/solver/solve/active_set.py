"""The contact's active set: the solve repeated with the contact's penalty on the points that
the last solve left penetrating, until that set no longer changes (a primal-dual active set,
:mod:`activeshell.solver.contact`)."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from activeshell.errors import SolverError
from activeshell.fem.assembly import assemble_vector
from activeshell.solver.contact import ContactOutcome, ContactPoints
from activeshell.solver.solve.pressure import solve_once
from activeshell.solver.solve.request import SolveRequest
from activeshell.solver.solve.system import Discretisation, Discretiser, System, velocity_dofs
from activeshell.solver.solve.timing import timed_phase

#: re-solves allowed for the active set to settle before the step is refused
MAX_ACTIVE_SET_SOLVES = 12

#: the active set is settled when the points it would still change lie within this fraction
#: of the solve's deepest penetration of the contact (ℓ = p_max/k) from the obstacle
SETTLED_FRACTION = 0.1


@dataclass(eq=False)
class SettledContact:
    """The active set a solve settled on: its points, the set, the solves it took, the element
    velocity dofs of the solution, and the system with the contact's penalty on that set (the
    one the solution solves)."""

    points: ContactPoints
    active: np.ndarray
    solves: int
    u_loc: np.ndarray
    system: System

    def outcome(self) -> ContactOutcome:
        """The traction of the settled set and its integrals."""
        return self.points.outcome(self.u_loc, self.active, self.solves)


def solve_on_active_set(d: Discretisation, kind: Discretiser, system: System,
                        request: SolveRequest, timings: dict[str, float]
                        ) -> tuple[np.ndarray, float, float | None, SettledContact]:
    """``(x, P, P_rate)`` of the solve with the contact's penalty on its settled active set,
    started from the points that penetrate where the solve stands."""
    with timed_phase(timings, "contact"):
        points = ContactPoints(request.contact, d.geo, request.anchor, request.implicit_dt,
                               kind, request.base_nodes is None)
        active = points.first_guess
        penalised = ContactedSystem(system, d, kind, points)
    solves = 0
    n_u = velocity_dofs(d.geo)
    while True:
        solves += 1
        with timed_phase(timings, "contact"):
            system = penalised.with_contact(active)
        x, pressure, pressure_rate = solve_once(d, kind, system, request, timings)
        u_loc = x[d.l2g[:, :n_u]]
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
    return x, pressure, pressure_rate, SettledContact(points, active, solves, u_loc, system)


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


class ContactedSystem:
    """The system with the contact's element arrays added to the rows of the elements that
    carry an active point (the other rows, and the free system, are left bit for bit)."""

    def __init__(self, system: System, d: Discretisation, kind: Discretiser,
                 points: ContactPoints) -> None:
        self.system = system
        self.d = d
        self.kind = kind
        self.points = points
        self.n_u = velocity_dofs(d.geo)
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
        return System(K_e, f_e, s.g_e, assemble_vector(d.l2g, f_e, d.n_dofs), s.g,
                      self.kind.assemble_matrix(d, K_e), self.points.rigid_stiffness(active))
