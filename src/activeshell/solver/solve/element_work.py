"""The element work of one solve: the element system of the formulation and the point
diagnostics of its solution, behind one interface with two implementations.

* :class:`ArrayElements` — the batched numpy path (the reference): the strain-rate operator
  ``B`` of the discretisation, the point model of :mod:`activeshell.model.operator`, the kind's
  own tension stiffness and summation order; used by both kinds of surface.
* :class:`CompiledElements` — the triangulated surface's compiled pass
  (:mod:`activeshell.model.element_kernels`): ``B``, the moduli and the resultants formed
  point by point, never stored.

Both give the same arrays to round-off (``tests/test_element_kernels.py``); the pipeline
(:mod:`activeshell.solver.solve.pipeline`) does not know which one it holds.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Protocol

import numpy as np

from activeshell.model.diagnostics import dissipation_and_power
from activeshell.model.element_pass import CompiledLaws, PointKinematics
from activeshell.model.operator import element_loads, element_matrices, point_model
from activeshell.model.parameters import Material, Terms
from activeshell.model.tension_stiffness import isotropic_tension, passive_isotropic_tension
from activeshell.solver.solve.request import SolveRequest
from activeshell.solver.solve.result import Geometry

#: E (ne, nq, 8), totals, element-mean densities, passive tension (ne, nq)
Diagnostics = tuple[np.ndarray, dict[str, float], dict[str, np.ndarray], np.ndarray]


class ElementWork(Protocol):
    """What the pipeline needs of the element work of one discretisation."""

    def system(self, request: SolveRequest, passive: np.ndarray | None
               ) -> tuple[np.ndarray, np.ndarray | None, np.ndarray]:
        """``(K_e, f_e, g_e)``: the element matrices (with ``implicit_dt K_τ``, τ the in-plane
        active tension plus ``passive (ne, nq)``), the loads (None: none; less ``K_τ (x -
        base)`` for a two-step base) and the volume flux of ``request``."""

    def diagnostics(self, x_loc: np.ndarray) -> Diagnostics:
        """The strain rates, the dissipation and power totals and element means, and the
        passive isotropic tension of the element dofs ``x_loc (ne, n_local)``."""


class ArrayElements:
    """The numpy element work (module docstring): ``B (ne, nq, 8, n_local)`` and the point
    fields of the discretisation of ``surface`` with dof map ``l2g``, the kind's
    ``tension_stiffness(geo, τ)`` and ``apply(A, x)`` (its own summation order), and ``work``
    buffers kept between calls on one topology."""

    def __init__(self, B: np.ndarray, geo: Any, T: np.ndarray, zeta: np.ndarray,
                 curvature: np.ndarray, material: Material, terms: Terms,
                 tension_stiffness: Callable, apply: Callable, surface: Any, l2g: np.ndarray,
                 work: dict | None = None) -> None:
        self.B, self.geo, self.surface, self.l2g = B, geo, surface, l2g
        self.pm = point_model(T, zeta, curvature, material, terms)
        self._tension_stiffness, self._apply = tension_stiffness, apply
        self.work = work

    def system(self, request: SolveRequest, passive: np.ndarray | None
               ) -> tuple[np.ndarray, np.ndarray | None, np.ndarray]:
        pm, geo = self.pm, self.geo
        K_e = element_matrices(self.B, geo.weights, pm.stiffness, self.work)
        n_u = geo.p2.shape[1] * geo.normals.shape[-1]
        tension = K_tau = None
        if request.implicit_dt > 0:
            tension = isotropic_tension(pm.active, passive)
            if tension is not None:
                K_tau = self._tension_stiffness(geo, tension)
                K_e[:, :n_u, :n_u] += request.implicit_dt * K_tau
        f_e = element_loads(self.B, geo.weights, pm.sigma_active) if pm.active else None
        if K_tau is not None and request.base_nodes is not None:
            offset = (self.surface.nodes - request.base_nodes).reshape(-1)[self.l2g[:, :n_u]]
            if f_e is None:
                f_e = np.zeros(self.l2g.shape)
            f_e[:, :n_u] -= np.einsum("eij,ej->ei", K_tau, offset)
        return K_e, f_e, volume_flux(geo, self.l2g.shape[1])

    def diagnostics(self, x_loc: np.ndarray) -> Diagnostics:
        E = self._apply(self.B, x_loc)   # (ne, nq, 8)
        totals, densities = dissipation_and_power(E, self.pm, self.geo)
        return E, totals, densities, passive_isotropic_tension(self.pm.stiffness, E)


class CompiledElements:
    """The compiled element work of a triangulated surface (module docstring): its point
    geometry and director kinematics, edge frames, point thickness and activity, the
    compiled laws of the material and term set, and ``work`` buffers."""

    def __init__(self, laws: CompiledLaws, geo: Any, kin: PointKinematics, mesh,
                 edge_frames: np.ndarray, T: np.ndarray, zeta: np.ndarray,
                 work: dict | None = None) -> None:
        self.laws, self.geo, self.kin, self.mesh = laws, geo, kin, mesh
        self.edge_frames, self.T, self.zeta, self.work = edge_frames, T, zeta, work

    def system(self, request: SolveRequest, passive: np.ndarray | None
               ) -> tuple[np.ndarray, np.ndarray | None, np.ndarray]:
        offset = None
        if request.implicit_dt > 0 and request.base_nodes is not None:
            offset = (self.mesh.nodes - request.base_nodes)[self.mesh.triangles].reshape(-1, 18)
        return self.laws.system(self.geo, self.kin, self.mesh, self.edge_frames, self.T,
                                self.zeta, request.implicit_dt, passive, offset, self.work)

    def diagnostics(self, x_loc: np.ndarray) -> Diagnostics:
        return self.laws.diagnostics(self.geo, self.kin, self.mesh, self.edge_frames, self.T,
                                     self.zeta, x_loc)


def volume_flux(geo: Geometry, n_local: int) -> np.ndarray:
    """Element vectors ``g_e (ne, n_local)`` of the flux ``∫ U·n dA`` (eq:Lagrangian-volume-
    change): ``∫ φ_a n dA`` on the velocity dofs, zero on the director dofs."""
    n_u = geo.p2.shape[1] * geo.normals.shape[-1]   # P2 nodes × components
    g_e = np.zeros((geo.weights.shape[0], n_local))
    g_e[:, :n_u] = np.einsum("eq,qa,eqc->eac", geo.weights, geo.p2,
                             geo.normals).reshape(-1, n_u)
    return g_e
