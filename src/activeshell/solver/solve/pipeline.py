"""The one pipeline of a solve, for every kind of surface: discretise -> assemble -> constrain
and solve (on the contact's active set, if any) -> diagnose (eq:discr-Lagrangian,
eq:Lagrangian-volume-change; see :mod:`activeshell.solver.solve`)."""

from __future__ import annotations

from activeshell.enums import ThinCheck
from activeshell.solver.solve.active_set import solve_on_active_set
from activeshell.solver.solve.assembly import assemble
from activeshell.solver.solve.diagnostics import diagnose
from activeshell.solver.solve.inputs import check_thin, check_volume_rate
from activeshell.solver.solve.pressure import solve_once
from activeshell.solver.solve.request import SolveRequest
from activeshell.solver.solve.result import StepResult
from activeshell.solver.solve.system import Discretiser
from activeshell.solver.solve.timing import timed_phase


def solve_request(kind: Discretiser, request: SolveRequest) -> StepResult:
    """The one pipeline: discretise -> assemble -> constrain -> solve -> diagnose (see
    :class:`~activeshell.solver.solve.request.SolveRequest` for what is asked). With a
    contact the solve is repeated with the contact's penalty on the active set until that set
    no longer changes (:mod:`activeshell.solver.solve.active_set`)."""
    timings: dict[str, float] = {}
    with timed_phase(timings, "geometry"):
        check_volume_rate(request.volume_rate)
        d = kind.discretise(request.surface, request.thickness, request.activity)
        thinness = check_thin(d.T, d.H, d.G, kind.thin_check is ThinCheck.ERROR)
    with timed_phase(timings, "assemble"):
        system = assemble(d, kind, request)
    settled = None
    if request.contact is None:
        x, pressure, pressure_rate = solve_once(d, kind, system, request, timings)
    else:
        x, pressure, pressure_rate, settled = solve_on_active_set(d, kind, system, request,
                                                                  timings)
        system = settled.system
    with timed_phase(timings, "diagnostics"):
        result = diagnose(d, kind, system, x, pressure, pressure_rate)
        if settled is not None:
            result.contact = settled.outcome()
            result.totals["P_contact"] = result.contact.power
            # an element field: a nodal projection of a pressure that jumps at the contact
            # line would overshoot it
            result.densities["contact_pressure"] = d.geo.element_means(result.contact.pressure)
    result.timings = timings
    result.thickness_curvature_max = thinness
    return result
