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

from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from activeshell.model.diagnostics import dissipation_and_power
from activeshell.model.element_pass import CompiledLaws, CompiledSurface
from activeshell.model.operator import PointModel, element_loads, element_matrices
from activeshell.model.tension_stiffness import isotropic_tension, passive_isotropic_tension
from activeshell.solver.solve.request import SolveRequest
from activeshell.solver.solve.result import Geometry

#: E (ne, nq, 8), totals, element-mean densities, passive tension (ne, nq)
Diagnostics = tuple[np.ndarray, dict[str, float], dict[str, np.ndarray], np.ndarray]
#: the power column the stabilisation's moment belongs to
ELASTIC_MOMENT = "P_bending_elastic_moment"


@dataclass(frozen=True, eq=False)
class BendingStabilisation:
    """The elastic moment taken at the end of a linearly implicit step (docs/model.md §8.2).

    ``M_el = k_b (2H) a`` is a load on the solve's surface y; the step ends at
    ``x' = base + Δt' U`` and meets the moment there, to first order in ``x' - y``, as

        M_el(x') ≈ k_b [2H(y) + Δt' (tr Ω(U) - tr Ω(Ū))] a,   Ū = (y - base) / Δt',

    with ``d(2H)/dt ≈ tr Ω = Ω_11 + Ω_22`` the isotropic bending rate of the model's
    kinematics (the exact rate also has ``-2 b:Δ``, which would make the operator
    non-symmetric): implicit in this solve's ``U``, explicit (``rate (ne, nq)`` at the points)
    in the motion ``Ū`` from the two-step base to y, zero for a one-step scheme. A two-step
    scheme's ``x' - y`` is O(Δt'²), so the correction keeps its order; it puts ``coefficient =
    k_b Δt'`` times ``(m·E)(m·δE)`` (``m`` picks tr Ω out of the Mandel rates) into the
    operator, symmetric and positive, which holds the curvature mode that decays at
    ``λ = 3 k_b/(w μ T³)`` at every step size: the explicit moment needs ``Δt λ < 4/3`` under
    BDF2, this one is stable at every ``Δt λ``. Its power is reported with the elastic
    moment's (``P_bending_elastic_moment``)."""

    coefficient: float
    rate: np.ndarray

    def power_density(self, E: np.ndarray) -> np.ndarray:
        """``-σ_corr·E = -c (tr Ω - tr Ω_prev) tr Ω`` at the points, ``(ne, nq)``."""
        trace = E[..., 3] + E[..., 4]
        return -self.coefficient * (trace - self.rate) * trace


class ElementWork(Protocol):
    """What the pipeline needs of the element work of one discretisation."""

    #: the bending stabilisation of the last system formed (None: none)
    bending: BendingStabilisation | None

    def system(self, request: SolveRequest, passive: np.ndarray | None,
               bending: BendingStabilisation | None = None
               ) -> tuple[np.ndarray, np.ndarray | None, np.ndarray]:
        """``(K_e, f_e, g_e)``: the element matrices (with ``implicit_dt K_τ``, τ the in-plane
        active tension plus ``passive (ne, nq)``, and the ``bending`` stabilisation), the
        loads (None: none; less ``K_τ (x - base)`` for a two-step base) and the volume flux
        of ``request``. The diagnostics that follow report the stabilisation's power."""

    def diagnostics(self, x_loc: np.ndarray) -> Diagnostics:
        """The strain rates, the dissipation and power totals and element means, and the
        passive isotropic tension of the element dofs ``x_loc (ne, n_local)``."""

    def strain_rates(self, x_loc: np.ndarray) -> np.ndarray:
        """The Mandel strain rates ``E (ne, nq, 8)`` of the element dofs ``x_loc``."""


class ArrayElements:
    """The numpy element work (module docstring): ``B (ne, nq, 8, n_local)``, the point
    geometry and the point model ``pm`` (:func:`activeshell.model.operator.point_model`) of the
    discretisation of ``surface`` with dof map ``l2g``, the ``kind`` whose
    ``tension_stiffness(geo, τ)`` and ``apply(A, x)`` (its own summation order) it uses, and
    ``work`` buffers kept between calls on one topology."""

    def __init__(self, B: np.ndarray, geo: Any, pm: PointModel, kind: Any, surface: Any,
                 l2g: np.ndarray, work: dict | None = None) -> None:
        self.B, self.geo, self.pm, self.surface, self.l2g = B, geo, pm, surface, l2g
        self._tension_stiffness, self._apply = kind.tension_stiffness, kind.apply
        self.work = work
        self.bending: BendingStabilisation | None = None

    def system(self, request: SolveRequest, passive: np.ndarray | None,
               bending: BendingStabilisation | None = None
               ) -> tuple[np.ndarray, np.ndarray | None, np.ndarray]:
        pm, geo = self.pm, self.geo
        self.bending = bending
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
        if bending is not None:
            trace = self.B[:, :, 3, :] + self.B[:, :, 4, :]     # m·B: (ne, nq, n_local)
            cw = bending.coefficient * geo.weights
            K_e += np.einsum("eq,eqi,eqj->eij", cw, trace, trace)
            if f_e is None:
                f_e = np.zeros(self.l2g.shape)
            f_e -= np.einsum("eq,eqi->ei", cw * bending.rate, trace)
        return K_e, f_e, volume_flux(geo, self.l2g.shape[1])

    def strain_rates(self, x_loc: np.ndarray) -> np.ndarray:
        return self._apply(self.B, x_loc)

    def diagnostics(self, x_loc: np.ndarray) -> Diagnostics:
        E = self.strain_rates(x_loc)   # (ne, nq, 8)
        totals, densities = dissipation_and_power(E, self.pm, self.geo)
        if self.bending is not None:
            extra = self.bending.power_density(E)
            totals[ELASTIC_MOMENT] += self.geo.integrate(extra)
            densities[ELASTIC_MOMENT] = densities[ELASTIC_MOMENT] + self.geo.element_means(extra)
        return E, totals, densities, passive_isotropic_tension(self.pm.stiffness, E)


class CompiledElements:
    """The compiled element work of a triangulated surface (module docstring): the compiled
    laws of the material and term set, the solve's surface as the kernels take it, and
    ``work`` buffers."""

    def __init__(self, laws: CompiledLaws, surface: CompiledSurface,
                 work: dict | None = None) -> None:
        self.laws, self.surface, self.work = laws, surface, work
        self.bending: BendingStabilisation | None = None

    def system(self, request: SolveRequest, passive: np.ndarray | None,
               bending: BendingStabilisation | None = None
               ) -> tuple[np.ndarray, np.ndarray | None, np.ndarray]:
        self.bending = bending
        offset = None
        if request.implicit_dt > 0 and request.base_nodes is not None:
            mesh = self.surface.mesh
            offset = (mesh.nodes - request.base_nodes)[mesh.triangles].reshape(-1, 18)
        return self.laws.system(self.surface, request.implicit_dt, passive, offset, self.work,
                                bending)

    def strain_rates(self, x_loc: np.ndarray) -> np.ndarray:
        return self.laws.strain_rates(self.surface, x_loc)

    def diagnostics(self, x_loc: np.ndarray) -> Diagnostics:
        return self.laws.diagnostics(self.surface, x_loc, self.bending)


def volume_flux(geo: Geometry, n_local: int) -> np.ndarray:
    """Element vectors ``g_e (ne, n_local)`` of the flux ``∫ U·n dA`` (eq:Lagrangian-volume-
    change): ``∫ φ_a n dA`` on the velocity dofs, zero on the director dofs."""
    n_u = geo.p2.shape[1] * geo.normals.shape[-1]   # P2 nodes × components
    g_e = np.zeros((geo.weights.shape[0], n_local))
    g_e[:, :n_u] = np.einsum("eq,qa,eqc->eac", geo.weights, geo.p2,
                             geo.normals).reshape(-1, n_u)
    return g_e
