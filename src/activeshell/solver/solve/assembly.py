"""The element system of one solve and its global assembly: the formulation's element matrices
and loads (eq:discr-Rayleighian or eq:weak_form), the implicit tension stiffness, and the
volume-flux vector g (eq:Lagrangian-volume-change)."""

from __future__ import annotations

import numpy as np

from activeshell.fem.assembly import assemble_vector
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
    K_e, f_e, g_e = d.elements.system(request, passive)
    f = assemble_vector(d.l2g, f_e, d.n_dofs) if f_e is not None else np.zeros(d.n_dofs)
    g = assemble_vector(d.l2g, g_e, d.n_dofs)
    return System(K_e, f_e, g_e, f, g, kind.assemble_matrix(d, K_e))
