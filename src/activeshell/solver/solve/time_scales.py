"""The relaxation times that bound an explicit step: of the tension-driven normal modes
(docs/model.md §7.3) and of the mean curvature under the elastic bending moment (§8)."""

from __future__ import annotations

import numpy as np

from activeshell.model.parameters import Material


def tension_relaxation_time(T: np.ndarray, zeta: np.ndarray, H: np.ndarray, G: np.ndarray,
                            material: Material, passive_weight: float = 1.0) -> float:
    """``min 8wμT²κ / (√12 τ)`` over the quadrature points, with τ = ζT/2 + 2μ(k_d T - v_p) the
    isotropic active tension, κ = |b|/√2 (1/R on a sphere) and w the passive weight of the
    formulation (2 for the rayleighian, 1 for virtual power).

    A normal mode of wavenumber q relaxes at ``τq² / (w(4μTκ² + μT³q⁴/3))``; the maximum over q
    is ``√12 τ / (8wμT²κ)``. The explicit geometry update needs Δt below about twice the inverse
    (docs/model.md §7.3); the factor is checked on the cytokinesis band, not derived exactly.
    """
    m = material
    tau = np.maximum(0.5 * zeta * T + 2.0 * m.viscosity * (m.depolymerization * T
                                                            - m.polymerization), 0.0)
    kappa = np.sqrt(np.maximum(2.0 * H * H - G, 0.0))  # |b|/√2 = sqrt((κ1² + κ2²)/2)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(tau > 0, 8.0 * passive_weight * m.viscosity * T * T * kappa
                     / (np.sqrt(12.0) * tau), np.inf)
    return float(t.min())


def bending_relaxation_time(T: np.ndarray, material: Material,
                            passive_weight: float = 1.0) -> float:
    """``min w μ T³ / (3 k_b)`` over the quadrature points: the relaxation time of a change of
    curvature under the elastic bending moment (docs/model.md §8.2), inf without k_b.

    Taken as a load at the start of the step, the elastic moment ``k_b (2H) a`` drives a normal
    mode of wavenumber q at ``k_b q⁴`` per unit displacement, and the passive bending moment
    resists it with ``w μ T³ q⁴ / 3``: the mode decays at ``λ = 3 k_b / (w μ T³)``, whatever
    its wavelength, and an explicit step must keep ``Δt λ`` below forward Euler's 2 (BDF2's
    4/3). Measured on the division cell (w = 2, T ≈ 0.0194, Δt ≈ 0.009): k_b = 1e-3
    (Δt λ = 1.8) runs, k_b = 3e-3 (5.6) blows up. Under a linearly implicit step the moment is
    taken implicitly instead (:class:`~activeshell.solver.solve.element_work.
    BendingStabilisation`) and sets no limit."""
    k_b = material.bending_rigidity
    if k_b <= 0:
        return float("inf")
    # a thickness not positive at a point (a P2 interpolant dipping below 0 beside a spike)
    # has no relaxation time left: 0, so the step falls to dt_min and the run ends there
    return float(passive_weight * material.viscosity * max(float(T.min()), 0.0) ** 3
                 / (3.0 * k_b))
