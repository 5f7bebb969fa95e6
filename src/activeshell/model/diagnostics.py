"""Dissipation and power of every term, as densities and as integrals over the surface.

``D_stretch = ∫ 4μT 𝒜:Δ:Δ`` and ``D_bend = ∫ μT³/3 𝒜:Ω:Ω`` are the paper's D_s and D_b
(hyperosmotic-shock section), ``D_cross = ∫ E·D_cross E`` the passive T³ coupling and ``D_shear``
the penalty: each is the quadratic form of the constitutive laws, the same definition in both
formulations. ``P_term = -∫ (N_term:Δ + M_term:Ω)`` is the power an active or turnover stress
feeds into the flow (per term; :func:`group_powers` adds up the declared groups). With
the real velocity as test function the force balance gives

    w (D_stretch + D_bend + D_cross + D_shear) = Σ_terms P_term + P V̇,

with w = 2 under the rayleighian and 1 under virtual power (docs/model.md §3.5). The paper's
P_t and P_c ("Cell division") are -½ of ``P_turnover_tension`` and ``P_contractility``; their
ratio, the turnover share, is the same.

The elastic bending resultants (``Material.bending_rigidity`` k_b > 0) are terms of the sum like
the active ones: their group ``P_bending_elastic = -∫ (N_el:Δ + M_el:Ω) = -dE/dt``, the rate at
which the energy ``E = ∫ k_b/2 (2H)² dA`` is released into the flow (docs/model.md §8), so the
balance reads ``w ΣD + dE/dt = Σ_active P_term + P V̇``.
"""

from __future__ import annotations

import numpy as np

from activeshell.fem.element_geometry import ElementGeometry
from activeshell.model.operator import POWER_GROUPS, PointModel


def _quad(E: np.ndarray, D: np.ndarray, rows: slice, cols: slice) -> np.ndarray:
    return np.einsum("eqk,eqkl,eql->eq", E[..., rows], D[..., rows, cols], E[..., cols])


def dissipation_and_power(E: np.ndarray, pm: PointModel, geo: ElementGeometry
                          ) -> tuple[dict[str, float], dict[str, np.ndarray]]:
    """Integrals and per-element mean densities of each dissipation and power term.

    ``E (ne, nq, 8)`` are the Mandel strain rates at the quadrature points of ``geo``.
    """
    s, m, g = slice(0, 3), slice(3, 6), slice(6, 8)
    dens = {
        "D_stretch": _quad(E, pm.D, s, s),
        "D_bend": _quad(E, pm.D, m, m),
        "D_cross": _quad(E, pm.D, s, m) + _quad(E, pm.D, m, s),
        "D_shear": _quad(E, pm.D, g, g),
    }
    for name, sigma in pm.active.items():
        dens["P_" + name] = -np.einsum("eqk,eqk->eq", sigma, E)
    totals = {k: geo.integrate(v) for k, v in dens.items()}
    densities = {k: geo.element_means(v) for k, v in dens.items()}
    return totals, densities


def group_powers(totals: dict[str, float]) -> dict[str, float]:
    """``P_<group>``: the sum of each group of active terms (POWER_GROUPS); a term switched
    off contributes 0."""
    return {"P_" + group: sum(totals.get("P_" + name, 0.0) for name in names)
            for group, names in POWER_GROUPS.items()}
