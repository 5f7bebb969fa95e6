"""Generalised moduli and active resultants at quadrature points, and element matrices.

Writing the passive part of ``σ = [N, M, S]`` (Mandel components of eq:N_composite,
eq:M_composite and ``S = k_pen μ T γ`` of eq:phi) as ``σ = D E + σ_act``, the two force
balances of :class:`~activeshell.model.parameters.Terms` assemble

* ``rayleighian`` (eq:discr-Rayleighian): the stationarity of ``R = ∫ σ·E dA = ∫ (E·D E +
  σ_act·E) dA``, element matrix ``∫ Bᵀ (D + Dᵀ) B`` — the passive stresses count twice;
* ``virtual_power`` (eq:weak_form): ``∫ σ·δE dA``, element matrix ``∫ Bᵀ D B`` — once;

and in both the element load ``∫ Bᵀ σ_act`` (docs/model.md §2). The elastic bending resultants
of ``Material.bending_rigidity`` (docs/model.md §8) are loads of the same kind: explicit in the
geometry and independent of the velocity, they sit in :data:`ACTIVE_TERMS` beside the active
ones and enter both balances once.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from types import ModuleType
from typing import NamedTuple

import numpy as np

from activeshell.enums import Coupling, Resultant, TermSet
from activeshell.model import constitutive as law
from activeshell.model import paper_code_terms
from activeshell.model.kinematics import sym_to_mandel, tensor4_to_mandel
from activeshell.model.parameters import Material, Terms


class PointFields(NamedTuple):
    """What an active term is a function of, at the quadrature points; ``forms`` is the module
    of the term set's T³ forms (:mod:`~activeshell.model.constitutive` or
    :mod:`~activeshell.model.paper_code_terms`)."""

    mu: float
    kd: float
    vp: float
    kb: float
    T: np.ndarray
    zeta: np.ndarray
    b: np.ndarray
    H: np.ndarray
    G: np.ndarray
    forms: ModuleType


@dataclass(frozen=True)
class ActiveTerm:
    """An active or turnover term of the composite laws (or a load like them: the elastic
    bending resultants): the resultant it enters, its formula (for people), the power group its
    power is summed into (None: reported alone), its resultant at the points (a symmetric 2×2
    tensor per point) and ``coefficient``, the :class:`Material` field it is proportional to
    (None: none). A term whose coefficient is 0 is left out (not evaluated, no power
    reported), so that it changes nothing, bit for bit, until it is given a value."""

    resultant: Resultant
    formula: str
    group: str | None
    law: Callable[[PointFields], np.ndarray]
    coefficient: str | None = None


#: the power group of the elastic bending energy (not an input of active or turnover power)
ELASTIC_GROUP = "bending_elastic"

#: the active terms, by the name of their switch in :class:`Terms` (and of their power
#: ``P_<name>``), in the order their resultants are summed
ACTIVE_TERMS = {
    "turnover_tension": ActiveTerm(
        Resultant.N, "2 μ T (k_d - v_p/T) a", "turnover",
        lambda p: law.turnover_tension(p.mu, p.T, p.kd, p.vp)),
    "contractility": ActiveTerm(
        Resultant.N, "T ζ 𝒬", None, lambda p: law.contractile_tension(p.T, p.zeta)),
    "turnover_curvature_tension": ActiveTerm(
        Resultant.N, "μ T³/12 B (k_d - v_p/T)", "turnover",
        lambda p: p.forms.turnover_curvature_tension(p.mu, p.T, p.kd, p.vp, p.b, p.H, p.G)),
    "active_curvature_tension": ActiveTerm(
        Resultant.N, "T³/12 ζ D_s:Q", "active_bending",
        lambda p: p.forms.active_curvature_tension(p.T, p.zeta, p.b, p.H, p.G)),
    "turnover_moment": ActiveTerm(
        Resultant.M, "μ T³/12 (6H a + 4b)(k_d - v_p/T)", "turnover",
        lambda p: law.turnover_moment(p.mu, p.T, p.kd, p.vp, p.b, p.H)),
    "active_moment": ActiveTerm(
        Resultant.M, "T³/12 ζ D_b:Q", "active_bending",
        lambda p: law.active_moment(p.T, p.zeta, p.b, p.H)),
    # the variation of E = ∫ k_b/2 (2H)² dA (docs/model.md §8): P_bending_elastic = -dE/dt
    "bending_elastic_tension": ActiveTerm(
        Resultant.N, "k_b [(2H)²/2 a - 2(2H) b]", ELASTIC_GROUP,
        lambda p: law.elastic_bending_tension(p.kb, p.b, p.H), "bending_rigidity"),
    "bending_elastic_moment": ActiveTerm(
        Resultant.M, "k_b (2H) a", ELASTIC_GROUP,
        lambda p: law.elastic_bending_moment(p.kb, p.H), "bending_rigidity"),
}
#: sums of active terms reported beside them (``P_<group>``): group -> its terms, from the
#: ``group`` of each term
POWER_GROUPS = {
    group: tuple(name for name, term in ACTIVE_TERMS.items() if term.group == group)
    for group in dict.fromkeys(term.group for term in ACTIVE_TERMS.values() if term.group)}


@dataclass(frozen=True, eq=False)
class PointModel:
    """Everything constitutive at the quadrature points.

    ``D (ne, nq, 8, 8)`` the passive modulus of the laws (``σ_passive = D E``; with the paper's
    coupling its cross block sits above the diagonal only); ``stiffness (ne, nq, 8, 8)`` the
    modulus the element matrices use (``D + Dᵀ`` under the rayleighian, ``D`` otherwise);
    ``active (name -> (ne, nq, 8))`` the active and turnover resultants (and the elastic
    bending ones when ``k_b > 0``).
    """

    D: np.ndarray
    stiffness: np.ndarray
    active: dict[str, np.ndarray]

    @property
    def sigma_active(self) -> np.ndarray:
        total = None
        for value in self.active.values():
            total = value if total is None else total + value
        return total


def point_model(T: np.ndarray, zeta: np.ndarray, curvature: np.ndarray, material: Material,
                terms: Terms) -> PointModel:
    """Moduli and active resultants from thickness, activity and curvature at the points."""
    mu, kd, vp = material.viscosity, material.depolymerization, material.polymerization
    forms = paper_code_terms if terms.term_set is TermSet.PAPER_CODE else law
    b = curvature
    H, G = law.invariants(b)
    shape = T.shape
    D = np.zeros(shape + (8, 8))
    if terms.stretching:
        D[..., 0:3, 0:3] = tensor4_to_mandel(law.stretching_modulus(mu, T))
    if terms.bending:
        D[..., 3:6, 3:6] = tensor4_to_mandel(law.bending_modulus(mu, T))
    if terms.cross:
        if terms.cross_curvature_limit is None:
            D_cross = tensor4_to_mandel(forms.cross_modulus(mu, T, b, H))
        else:
            scale = law.curvature_limit_factor(T, H, G, terms.cross_curvature_limit)
            D_cross = tensor4_to_mandel(forms.cross_modulus(mu, T, b * scale[..., None, None],
                                                          H * scale))
        D[..., 0:3, 3:6] = D_cross
        if terms.cross_coupling is Coupling.SYMMETRIC:
            D[..., 3:6, 0:3] = np.swapaxes(D_cross, -1, -2)
    if terms.shear_penalty:
        D[..., 6, 6] = D[..., 7, 7] = material.shear_penalty * mu * T
    stiffness = D + np.swapaxes(D, -1, -2) if terms.rayleighian else D

    fields = PointFields(mu, kd, vp, material.bending_rigidity, T, zeta, b, H, G, forms)
    active = {}
    for name, term in ACTIVE_TERMS.items():
        if not getattr(terms, name) or (term.coefficient is not None
                                        and getattr(material, term.coefficient) == 0):
            continue
        sigma = np.zeros(shape + (8,))
        sigma[..., term.resultant.block] = sym_to_mandel(term.law(fields))
        active[name] = sigma
    return PointModel(D, stiffness, active)


def element_matrices(B: np.ndarray, weights: np.ndarray, D: np.ndarray,
                     work: dict | None = None) -> np.ndarray:
    """``K_e = Σ_q w_q B_qᵀ D_q B_q``, shape ``(ne, 24, 24)``.

    ``work`` (a dict kept between calls on one topology) holds reusable output buffers: fresh
    arrays of this size cost more in page faults than the arithmetic itself.
    """
    ne, nq, nk, nl = B.shape
    work = {} if work is None else work
    if work.get("DB") is None or work["DB"].shape != B.shape:
        work["DB"] = np.empty(B.shape)
        work["K"] = np.empty((ne, nl, nl))
    DB = np.matmul(D * weights[..., None, None], B, out=work["DB"])
    return np.matmul(B.reshape(ne, nq * nk, nl).transpose(0, 2, 1),
                     DB.reshape(ne, nq * nk, nl), out=work["K"])


def element_loads(B: np.ndarray, weights: np.ndarray, sigma: np.ndarray) -> np.ndarray:
    """``f_e = Σ_q w_q B_qᵀ σ_q``, shape ``(ne, 24)``."""
    return np.einsum("eq,eqki,eqk->ei", weights, B, sigma)
