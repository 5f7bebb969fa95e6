"""Dissipation and power of every term, as densities and as integrals over the surface.

``D_stretch = ∫ 4μT 𝒜:Δ:Δ`` and ``D_bend = ∫ μT³/3 𝒜:Ω:Ω`` are the paper's D_s and D_b
(hyperosmotic-shock section), ``D_cross = ∫ E·D_cross E`` the passive T³ coupling and ``D_shear``
the penalty: each is the quadratic form of the constitutive laws, the same definition in both
formulations. ``P_term = -∫ (N_term:Δ + M_term:Ω)`` is the power an active or turnover stress
feeds into the flow. With the real velocity as test function the force balance gives

    w (D_stretch + D_bend + D_cross + D_shear) = Σ_terms P_term + P V̇,

with w = 2 under the rayleighian and 1 under virtual power (docs/model.md §3.5). The paper's
P_t and P_c ("Cell division") are -½ of ``P_turnover_tension`` and ``P_contractility``; their
ratio, the turnover share, is the same.
"""

from __future__ import annotations

import numpy as np

from activeshell.model.operator import PointModel


def _quad(E: np.ndarray, D: np.ndarray, rows: slice, cols: slice) -> np.ndarray:
    return np.einsum("eqk,eqkl,eql->eq", E[..., rows], D[..., rows, cols], E[..., cols])


def dissipation_and_power(E: np.ndarray, pm: PointModel, weights: np.ndarray
                          ) -> tuple[dict[str, float], dict[str, np.ndarray]]:
    """Integrals and per-element mean densities of each dissipation and power term.

    ``E (ne, nq, 8)`` are the Mandel strain rates, ``weights (ne, nq)`` the quadrature weights.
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
    area = weights.sum(axis=1)
    totals = {k: float((v * weights).sum()) for k, v in dens.items()}
    densities = {k: (v * weights).sum(axis=1) / area for k, v in dens.items()}
    totals["P_turnover"] = sum(totals.get("P_" + k, 0.0) for k in
                               ("turnover_tension", "turnover_curvature_tension",
                                "turnover_moment"))
    totals["P_active_bending"] = (totals.get("P_active_moment", 0.0)
                                  + totals.get("P_active_curvature_tension", 0.0))
    return totals, densities
