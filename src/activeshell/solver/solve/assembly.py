"""The element system of one solve and its global assembly: the formulation's element matrices
and loads (eq:discr-Rayleighian or eq:weak_form), the implicit tension stiffness, and the
volume-flux vector g (eq:Lagrangian-volume-change)."""

from __future__ import annotations

import numpy as np

from activeshell.fem.assembly import assemble_vector
from activeshell.solver.solve.element_work import BendingStabilisation
from activeshell.solver.solve.inputs import nodal_field
from activeshell.solver.solve.request import SolveRequest
from activeshell.solver.solve.system import Discretisation, Discretiser, System


def assemble(d: Discretisation, kind: Discretiser, request: SolveRequest) -> System:
    """Element matrices and loads of the formulation (eq:discr-Rayleighian or eq:weak_form),
    the volume-flux vector g, and their global assembly.

    ``request.implicit_dt`` > 0 adds ``implicit_dt K_τ`` (the kind's tension stiffness) on the
    velocity dofs: the active tension's load on the surface moved by ``implicit_dt U``, to
    first order. ``request.lagged_tension`` (nodal) adds a passive tension, known from the
    previous solve, to the tension of ``K_τ``. With ``request.base_nodes`` the step ends at
    ``base + implicit_dt U`` rather than at ``x + implicit_dt U`` (a two-step scheme), so the
    load there adds ``K_τ (x - base)`` to the right-hand side."""
    passive = None
    if request.implicit_dt > 0 and request.lagged_tension is not None:
        passive = d.geo.interpolate(nodal_field("lagged tension", request.lagged_tension,
                                                d.surface))
    K_e, f_e, g_e = d.elements.system(request, passive, bending_stabilisation(d, kind, request))
    f = assemble_vector(d.l2g, f_e, d.n_dofs) if f_e is not None else np.zeros(d.n_dofs)
    g = assemble_vector(d.l2g, g_e, d.n_dofs)
    return System(K_e, f_e, g_e, f, g, kind.assemble_matrix(d, K_e))


def bending_stabilisation(d: Discretisation, kind: Discretiser, request: SolveRequest
                          ) -> BendingStabilisation | None:
    """The linearly implicit elastic moment of a solve (:class:`BendingStabilisation`), asked
    for with an elastic bending rigidity and its moment on and a linearly implicit step; None
    otherwise (the moment is then a load on the solve's surface alone).

    The explicit part is the bending rate of the motion the step's explicit part already
    takes, from ``base_nodes`` to the solve's surface (a two-step scheme's extrapolated
    surface) in ``implicit_dt``: zero for a step from the surface itself."""
    k_b, dt = kind.material.bending_rigidity, request.implicit_dt
    if (not request.implicit_bending or k_b <= 0 or dt <= 0
            or not kind.terms.bending_elastic_moment):
        return None
    if request.base_nodes is None:
        rate = np.zeros(d.geo.weights.shape)
    else:
        E = d.elements.strain_rates(kind.motion_dofs(d, request.base_nodes, dt)[d.l2g])
        rate = E[..., 3] + E[..., 4]
    return BendingStabilisation(k_b * dt, rate)
