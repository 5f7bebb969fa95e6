"""The compiled element pass of a triangulated surface, behind the arrays the solve uses.

:func:`compiled_point_geometry` gives the point geometry and the director kinematics that
:func:`activeshell.fem.element_geometry.element_geometry` and
:func:`activeshell.model.kinematics.build_kinematics` give, without the strain-rate operator
``B``; :class:`CompiledLaws` forms the element system and the point diagnostics of one
material and term set from them, rebuilding ``B`` at each point (:mod:`.element_kernels`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from activeshell.enums import Coupling, TermSet
from activeshell.fem.element_geometry import ElementGeometry
from activeshell.fem.elements import cr_gradients, cr_values, p2_gradients, p2_values
from activeshell.fem.quadrature import triangle_rule
from activeshell.model import element_kernels as kernels
from activeshell.model.operator import ACTIVE_TERMS
from activeshell.model.parameters import Material, Terms
from activeshell.model.point_laws import ACTIVE_ORDER


@dataclass(frozen=True, eq=False)
class PointKinematics:
    """The Crouzeix–Raviart director ``(ne, nq, 3)``, its gradient ``d0_{,β} (ne, nq, 3, 2)``
    and the curvature ``b (ne, nq, 2, 2)`` at the quadrature points."""

    director: np.ndarray
    grad_d: np.ndarray
    curvature: np.ndarray


def compiled_point_geometry(mesh, edge_normals: np.ndarray, degree: int = 4
                            ) -> tuple[ElementGeometry, PointKinematics]:
    """The P2 geometry of ``mesh`` at the points of the rule of ``degree``, and the
    kinematics of the director whose edge values are ``edge_normals (n_edges, 3)``."""
    rule = triangle_rule(degree)
    bary = rule.barycentric
    phi, dphi_ref, psi = p2_values(bary), p2_gradients(bary), cr_values(bary)
    ne, nq = mesh.n_elements, bary.shape[0]
    points, normals, director = (np.empty((ne, nq, 3)) for _ in range(3))
    frames, grad_d, dcr = (np.empty((ne, nq, 3, 2)) for _ in range(3))
    weights, dp2, curvature = np.empty((ne, nq)), np.empty((ne, nq, 6, 2)), np.empty(
        (ne, nq, 2, 2))
    kernels.point_geometry(
        (mesh.nodes, mesh.triangles, mesh.element_edges, np.ascontiguousarray(edge_normals)),
        (phi, dphi_ref, rule.weights, psi, np.ascontiguousarray(cr_gradients(1)[0])),
        (points, frames, normals, weights, dp2, dcr, director, grad_d, curvature),
        kernels.element_blocks(ne))
    geo = ElementGeometry(points, frames, normals, weights, phi, dp2, psi, dcr, mesh.triangles)
    return geo, PointKinematics(director, grad_d, curvature)


@dataclass(frozen=True, eq=False)
class CompiledSurface:
    """One solve's surface as the compiled kernels take it: the point geometry and director
    kinematics of ``mesh``, its edge frames, and the thickness and activity at the points
    ``(ne, nq)``."""

    geo: ElementGeometry
    kin: PointKinematics
    mesh: object
    edge_frames: np.ndarray
    T: np.ndarray
    zeta: np.ndarray

    @property
    def points(self) -> tuple:
        """The kernels' ``pts`` tuple."""
        g, k = self.geo, self.kin
        return (g.points, g.frames, g.normals, g.weights, g.dp2, g.dcr, k.director, k.grad_d,
                k.curvature)

    @property
    def edges(self) -> tuple:
        """The kernels' ``edges`` tuple."""
        return self.edge_frames, self.mesh.element_edges


def _bending_args(bending) -> tuple[float, np.ndarray]:
    """The kernels' ``(bend_c, bend_rate)`` of a bending stabilisation (none: ``(0, [])``)."""
    if bending is None:
        return 0.0, np.zeros((0, 0))
    return float(bending.coefficient), np.ascontiguousarray(bending.rate, dtype=float)


class CompiledLaws:
    """The element system and diagnostics of one material and term set, compiled."""

    def __init__(self, material: Material, terms: Terms) -> None:
        m = material
        self.params = np.array([m.viscosity, m.depolymerization, m.polymerization,
                                m.bending_rigidity, m.shear_penalty,
                                terms.cross_curvature_limit or 0.0])
        self.flags = np.array([terms.stretching, terms.bending, terms.cross,
                               terms.shear_penalty, terms.cross_coupling is Coupling.SYMMETRIC,
                               terms.term_set is TermSet.PAPER_CODE, terms.rayleighian,
                               terms.symmetric])
        #: the active terms point_model evaluates: switched on, and not of zero coefficient
        self.active = tuple(
            name for name in ACTIVE_ORDER
            if getattr(terms, name) and not (ACTIVE_TERMS[name].coefficient is not None and
                                             getattr(m, ACTIVE_TERMS[name].coefficient) == 0))
        self.active_on = np.array([name in self.active for name in ACTIVE_ORDER])

    @property
    def laws(self) -> tuple:
        """The kernels' ``laws`` tuple."""
        return self.params, self.flags, self.active_on

    def system(self, surface: CompiledSurface, implicit_dt: float = 0.0,
               passive: np.ndarray | None = None, offset: np.ndarray | None = None,
               work: dict | None = None, bending=None
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(K_e (ne, 24, 24), f_e (ne, 24), g_e (ne, 24))`` on ``surface``: the element
        matrices with ``implicit_dt K_τ`` (τ the in-plane active tension plus ``passive (ne,
        nq)``), the loads (less ``K_τ offset`` for a two-step base, ``offset (ne, 18)``) and
        the volume flux. ``work`` keeps the output buffers between calls on one topology;
        ``bending`` (a :class:`~activeshell.solver.solve.element_work.BendingStabilisation`,
        or None) adds the linearly implicit elastic moment."""
        geo = surface.geo
        ne = geo.weights.shape[0]
        work = {} if work is None else work
        if work.get("K") is None or work["K"].shape[0] != ne:
            work["K"] = np.empty((ne, 24, 24))
        K, f, g = work["K"], np.empty((ne, 24)), np.empty((ne, 24))
        none = np.zeros((0, 0))
        implicit = (float(implicit_dt), none if offset is None else np.ascontiguousarray(offset),
                    *_bending_args(bending))
        kernels.element_system(surface.points, (geo.p2, geo.cr), surface.edges,
                               (surface.T, surface.zeta, none if passive is None else passive),
                               self.laws, implicit, (K, f, g), kernels.element_blocks(ne))
        return K, f, g

    def strain_rates(self, surface: CompiledSurface, x_loc: np.ndarray) -> np.ndarray:
        """The strain rates ``E (ne, nq, 8)`` of the element dofs ``x_loc (ne, 24)``."""
        ne, nq = surface.geo.weights.shape
        E = np.empty((ne, nq, 8))
        kernels.point_strain_rates(surface.points, surface.geo.cr, surface.edges,
                                   np.ascontiguousarray(x_loc), E, kernels.element_blocks(ne))
        return E

    def diagnostics(self, surface: CompiledSurface, x_loc: np.ndarray, bending=None
                    ) -> tuple[np.ndarray, dict[str, float], dict[str, np.ndarray], np.ndarray]:
        """``(E, totals, densities, τ_p)`` of the element dofs ``x_loc (ne, 24)``: the strain
        rates, the integrals and element means of every dissipation and of the power of
        every active term evaluated (:func:`activeshell.model.diagnostics.
        dissipation_and_power`), and the passive isotropic tension at the points."""
        geo = surface.geo
        ne, nq = geo.weights.shape
        E, dens, tau = np.empty((ne, nq, 8)), np.empty((ne, nq, 12)), np.empty((ne, nq))
        kernels.point_diagnostics(surface.points, geo.cr, surface.edges,
                                  (surface.T, surface.zeta, np.ascontiguousarray(x_loc)),
                                  self.laws, _bending_args(bending), (E, dens, tau),
                                  kernels.element_blocks(ne))
        names = list(kernels.DISSIPATIONS) + ["P_" + n for n in ACTIVE_ORDER]
        kept = list(kernels.DISSIPATIONS) + ["P_" + n for n in self.active]
        totals = {n: geo.integrate(dens[..., names.index(n)]) for n in kept}
        densities = {n: geo.element_means(dens[..., names.index(n)]) for n in kept}
        return E, totals, densities, tau
