"""The element system of one solve and its global assembly: the formulation's element matrices
and loads (eq:discr-Rayleighian or eq:weak_form), the implicit tension stiffness, and the
volume-flux vector g (eq:Lagrangian-volume-change)."""

from __future__ import annotations

import numpy as np

from activeshell.fem.assembly import assemble_vector
from activeshell.model.operator import element_loads, element_matrices, point_model
from activeshell.model.tension_stiffness import isotropic_tension
from activeshell.solver.solve.inputs import nodal_field
from activeshell.solver.solve.request import SolveRequest
from activeshell.solver.solve.result import Geometry
from activeshell.solver.solve.system import Discretisation, Discretiser, System, velocity_dofs


def assemble(d: Discretisation, kind: Discretiser, request: SolveRequest) -> System:
    """Element matrices and loads of the formulation (eq:discr-Rayleighian or eq:weak_form),
    the volume-flux vector g, and their global assembly.

    ``request.implicit_dt`` > 0 adds ``implicit_dt K_τ`` (the kind's tension stiffness) on the
    velocity dofs: the active tension's load on the surface moved by ``implicit_dt U``, to
    first order. ``request.lagged_tension`` (nodal) adds a passive tension, known from the
    previous solve, to the tension of ``K_τ``. With ``request.base_nodes`` the step ends at
    ``base + implicit_dt U`` rather than at ``x + implicit_dt U`` (a two-step scheme), so the
    load there adds ``K_τ (x - base)`` to the right-hand side."""
    implicit_dt, lagged_tension = request.implicit_dt, request.lagged_tension
    base_nodes = request.base_nodes
    pm = point_model(d.T, d.zeta, d.curvature, kind.material, kind.terms)
    K_e = element_matrices(d.B, d.geo.weights, pm.stiffness, d.work)
    n_u = velocity_dofs(d.geo)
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
    n_u = velocity_dofs(geo)
    g_e = np.zeros((geo.weights.shape[0], n_local))
    g_e[:, :n_u] = np.einsum("eq,qa,eqc->eac", geo.weights, geo.p2,
                             geo.normals).reshape(-1, n_u)
    return g_e
