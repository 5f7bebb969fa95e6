"""Uniform sphere: U = 0, the pressure at rest, dP/dV̇ and the power balance (docs/model.md §3),
under each formulation.

For isotropic resultants N = n a, M = m a on a sphere of radius R, the radial virtual velocity
gives P = 2n/R - 2m/R^2. At the steady thickness T0 = R v_p/(k_d R - v_p), k_d - v_p/T0 = v_p/R,
and every term contributes as listed in STEADY_TERMS. At rest the passive stresses vanish, so
the pressure is the same under the rayleighian and the virtual-power balance; the passive part
(dP/dV̇, the dissipation) counts twice under the rayleighian.
"""

import numpy as np
import pytest
from conftest import PAPER, sphere_mesh

import activeshell as ash

R, ZETA = 1.0, 1.0
MU, KD, VP = PAPER.viscosity, PAPER.depolymerization, PAPER.polymerization
T0 = PAPER.steady_thickness(R)
TURN = VP / R  # k_d - v_p/T0

# pressure contribution of each active term at rest: 2n/R - 2m/R^2
STEADY_TERMS = {
    "turnover_tension": 2 / R * 2 * MU * T0 * TURN,
    "contractility": 2 / R * T0 * ZETA / 2,
    "turnover_curvature_tension": 2 / R * MU * T0**3 / 12 * 16 / R**2 * TURN,
    "active_curvature_tension": 2 / R * T0**3 / 12 * ZETA * (-7 / 6) / R**2,
    "turnover_moment": -2 / R**2 * MU * T0**3 / 12 * (-10 / R) * TURN,
    "active_moment": -2 / R**2 * T0**3 / 12 * ZETA * (-1 / 6) / R,
}
# the paper's code (docs/model.md §3.6): μT³/12 B without the factor k_d - v_p/T, and
# D_s:Q = G (tr Q) a - ... = -1/R^2 a instead of -7/(6R^2) a; the other terms are the same
STEADY_TERMS_BY_SET = {
    "complete": STEADY_TERMS,
    "paper_code": {**STEADY_TERMS,
                   "turnover_curvature_tension": 2 / R * MU * T0**3 / 12 * 16 / R**2,
                   "active_curvature_tension": 2 / R * T0**3 / 12 * ZETA * (-1) / R**2},
}
TERM_SETS = tuple(STEADY_TERMS_BY_SET)
PASSIVE = ("stretching", "bending", "cross", "shear_penalty")


def test_steady_thickness_value():
    assert T0 == pytest.approx(0.020408163, rel=1e-7)


FORMULATIONS = ("rayleighian", "virtual_power")


@pytest.mark.parametrize("term_set", TERM_SETS)
@pytest.mark.parametrize("formulation", FORMULATIONS)
def test_uniform_sphere_at_rest_pressure_all_terms(formulation, term_set):
    mesh = sphere_mesh(0.05)
    res = ash.solve_step(mesh, T0, ZETA, material=PAPER, volume_rate=0.0,
                         terms=ash.Terms(formulation=formulation, term_set=term_set))
    expected = sum(STEADY_TERMS_BY_SET[term_set].values())
    # measured ~1e-5: the O(h^2) curvature error of the director; 1e-4 leaves a margin of 10
    assert res.pressure == pytest.approx(expected, rel=1e-4)
    # U = 0 exactly for the continuum; discretely it is driven by the O(h^2) curvature error
    # of the director field: bounded by 1e-4 of the membrane velocity scale ζ R / μ
    assert np.abs(res.velocity).max() < 1e-4 * ZETA * R / MU
    assert res.residual < 1e-9


@pytest.mark.parametrize("formulation", FORMULATIONS)
def test_uniform_quarter_sphere_at_rest_pressure(formulation):
    # the quarter sphere (mirror planes x, y; no plane at the equator) is the same cell
    mesh = ash.quarter_sphere(R, h=0.05)
    res = ash.solve_step(mesh, T0, ZETA, material=PAPER, volume_rate=0.0,
                         terms=ash.Terms(formulation=formulation))
    # the tolerances of the whole sphere above: the same O(h^2) director curvature error
    assert res.pressure == pytest.approx(sum(STEADY_TERMS.values()), rel=1e-4)
    assert np.abs(res.velocity).max() < 1e-4 * ZETA * R / MU
    assert res.residual < 1e-9


# every term under the complete set; under paper_code only those whose forms differ (the
# others are the same functions)
EACH_TERM = [("complete", term) for term in sorted(STEADY_TERMS)] + [
    ("paper_code", term) for term in sorted(STEADY_TERMS)
    if STEADY_TERMS_BY_SET["paper_code"][term] != STEADY_TERMS[term]]


@pytest.mark.parametrize("formulation", FORMULATIONS)
@pytest.mark.parametrize(("term_set", "term"), EACH_TERM)
def test_each_active_term_gives_its_own_pressure(term, formulation, term_set):
    # the problem is linear in the forcing: each term alone must give its own share of P;
    # the T^3 terms are ~1e-5 of the total, so checking them alone is the only way to see them
    mesh = sphere_mesh(0.1)
    terms = ash.Terms.only(term, *PASSIVE, formulation=formulation, term_set=term_set)
    res = ash.solve_step(mesh, T0, ZETA, material=PAPER, terms=terms, volume_rate=0.0)
    assert res.pressure == pytest.approx(STEADY_TERMS_BY_SET[term_set][term], rel=2e-3)


# dP/dV̇ of a uniform expansion (docs/model.md §3.3): 12μT/(4πR^4) under virtual power with the
# paper's laws (the T^3 cross and bending parts cancel), (12μT/R^2 - μT^3/R^4)/(4πR^2) with the
# symmetrised coupling, and exactly twice the first, 24μT/(4πR^4), under the rayleighian
SLOPES = {
    "rayleighian": (dict(formulation="rayleighian"), lambda T: 24 * MU * T / R**2),
    "virtual_power-paper": (dict(formulation="virtual_power", coupling="paper"),
                            lambda T: 12 * MU * T / R**2),
    "virtual_power-symmetric": (dict(formulation="virtual_power", coupling="symmetric"),
                                lambda T: 12 * MU * T / R**2 - MU * T**3 / R**4),
    # the paper's code's cross modulus has C:a = a:C = 2/R a (not 6/R a), so its T^3 cross
    # part no longer cancels the bending part (docs/model.md §3.6)
    "paper_code-rayleighian": (dict(formulation="rayleighian", term_set="paper_code"),
                               lambda T: 24 * MU * T / R**2 + 4 / 3 * MU * T**3 / R**4),
    "paper_code-virtual_power-paper": (
        dict(formulation="virtual_power", coupling="paper", term_set="paper_code"),
        lambda T: 12 * MU * T / R**2 + 2 / 3 * MU * T**3 / R**4),
    "paper_code-virtual_power-symmetric": (
        dict(formulation="virtual_power", coupling="symmetric", term_set="paper_code"),
        lambda T: 12 * MU * T / R**2 + 1 / 3 * MU * T**3 / R**4),
}


@pytest.mark.parametrize("case", sorted(SLOPES))
def test_imposed_volume_rate_slope(case):
    # A thick shell (T = 0.2) makes the T^3 difference between the couplings visible
    settings, numerator = SLOPES[case]
    T = 0.2
    mesh = sphere_mesh(0.1)
    terms = ash.Terms(**settings)
    p0 = ash.solve_step(mesh, T, ZETA, material=PAPER, terms=terms, volume_rate=0.0).pressure
    p1 = ash.solve_step(mesh, T, ZETA, material=PAPER, terms=terms, volume_rate=0.5).pressure
    slope = (p1 - p0) / 0.5
    exact = numerator(T) / (4 * np.pi * R**2)
    # the two couplings differ by T^2/12 = 0.33 %; the discretisation error is far below that
    assert slope == pytest.approx(exact, rel=3e-4)


@pytest.mark.parametrize("term_set", TERM_SETS)
@pytest.mark.parametrize(("formulation", "weight"), [("rayleighian", 2.0),
                                                      ("virtual_power", 1.0)])
def test_power_balance_and_residual(formulation, weight, term_set):
    # with the real velocity as test function: w × dissipation = Σ power inputs + P V̇, w = 2
    # under the rayleighian (its stationarity is (D + Dᵀ)E + σ_act = P g), 1 under virtual power
    mesh = sphere_mesh(0.1)
    band = ash.make_activity("gaussian_band", basal=1.0, overactivity=20.0, width=0.15,
                             axis=(0.0, 0.0, 1.0))
    res = ash.solve_step(mesh, 0.03, band, material=PAPER, volume_rate=0.2,
                         terms=ash.Terms(formulation=formulation, term_set=term_set))
    t = res.totals
    dissipation = t["D_stretch"] + t["D_bend"] + t["D_cross"] + t["D_shear"]
    inputs = sum(v for k, v in t.items() if k.startswith("P_") and k[2:] in
                 ash.model.operator.ACTIVE_TERMS) + t["P_pressure"]
    assert weight * dissipation == pytest.approx(inputs, rel=1e-9)
    assert res.residual < 1e-9
    assert res.volume_rate == pytest.approx(0.2, rel=1e-10)


def test_rayleighian_is_the_virtual_power_balance_with_halved_active_stresses():
    # Without the cross term D is symmetric, so the rayleighian's 2 D E + σ_act(ζ) = P g is
    # the virtual-power balance D E + σ_act(ζ/2) = (P/2) g: same velocity, twice the pressure.
    # (Contractility is linear in ζ; the turnover stresses are left out, ζ cannot halve them.)
    mesh = sphere_mesh(0.15)

    def band(scale):
        return ash.make_activity("gaussian_band", basal=scale, overactivity=20.0 * scale,
                                 width=0.15, axis=(0.0, 0.0, 1.0))

    kept = ("stretching", "bending", "shear_penalty", "contractility")
    ray = ash.solve_step(mesh, 0.03, band(1.0), material=PAPER,
                         terms=ash.Terms.only(*kept, formulation="rayleighian"))
    vp = ash.solve_step(mesh, 0.03, band(0.5), material=PAPER,
                        terms=ash.Terms.only(*kept, formulation="virtual_power"))
    # one linear system each, same matrix up to a factor 2: agreement to round-off
    assert np.abs(ray.velocity - vp.velocity).max() < 1e-9 * np.abs(vp.velocity).max()
    assert ray.pressure == pytest.approx(2 * vp.pressure, rel=1e-9)


@pytest.mark.parametrize("formulation", FORMULATIONS)
def test_quadrature_degree_5_gives_the_same_exact_pressure_at_its_own_points(formulation):
    # numerics.quadrature_degree = 5 (the 7-point rule) on the whole 3D sphere: the solve is
    # taken at 7 points per triangle, not 6, and meets the same exact pressure at rest with the
    # same tolerance as degree 4 (both measured 7.7e-6 from it at h = 0.2: the director's
    # curvature error dominates the quadrature's); the two degrees differ by their quadrature
    # errors of the curved P2 geometry alone (measured 2.5e-9 relative; asserted 2e-8), and
    # the force balance holds to round-off at degree 5 too (residual measured 2e-12)
    mesh = sphere_mesh(0.2)
    terms = ash.Terms(formulation=formulation)
    four, five = (ash.ShellSolver(PAPER, terms, quadrature_degree=q).solve(
        ash.SolveRequest(mesh, T0, ZETA, 0.0)) for q in (4, 5))
    assert (four.geometry.weights.shape[1], five.geometry.weights.shape[1]) == (6, 7)
    assert five.pressure == pytest.approx(sum(STEADY_TERMS.values()), rel=1e-4)
    assert five.pressure != four.pressure
    assert five.pressure == pytest.approx(four.pressure, rel=2e-8)
    assert five.residual < 1e-9
