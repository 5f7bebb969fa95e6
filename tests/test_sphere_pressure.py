"""Uniform sphere: U = 0 and the pressure derived from the weak form (docs/model.md, §3).

For isotropic resultants N = n a, M = m a on a sphere of radius R, the radial virtual velocity
gives P = 2n/R - 2m/R^2. At the steady thickness T0 = R v_p/(k_d R - v_p), k_d - v_p/T0 = v_p/R,
and every term contributes as listed in STEADY_TERMS.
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
PASSIVE = ("stretching", "bending", "cross", "shear_penalty")


def test_steady_thickness_value():
    assert T0 == pytest.approx(0.020408163, rel=1e-7)


def test_uniform_sphere_at_rest_pressure_all_terms():
    mesh = sphere_mesh(0.05)
    res = ash.solve_step(mesh, T0, ZETA, material=PAPER, volume_rate=0.0)
    expected = sum(STEADY_TERMS.values())
    # tolerance 0.5 % (issue); measured ~1e-5, the O(h^2) curvature error of the director
    assert res.pressure == pytest.approx(expected, rel=5e-3)
    assert res.pressure == pytest.approx(expected, rel=1e-4)
    # U = 0 exactly for the continuum; discretely it is driven by the O(h^2) curvature error
    # of the director field: bounded by 1e-4 of the membrane velocity scale ζ R / μ
    assert np.abs(res.velocity).max() < 1e-4 * ZETA * R / MU
    assert res.residual < 1e-9


@pytest.mark.parametrize("term", sorted(STEADY_TERMS))
def test_each_active_term_gives_its_own_pressure(term):
    # the problem is linear in the forcing: each term alone must give its own share of P;
    # the T^3 terms are ~1e-5 of the total, so checking them alone is the only way to see them
    mesh = sphere_mesh(0.1)
    terms = ash.Terms.only(term, *PASSIVE)
    res = ash.solve_step(mesh, T0, ZETA, material=PAPER, terms=terms, volume_rate=0.0)
    assert res.pressure == pytest.approx(STEADY_TERMS[term], rel=2e-3)


@pytest.mark.parametrize("coupling", ["paper", "symmetric"])
def test_imposed_volume_rate_slope(coupling):
    # U = Rdot n with Rdot = V̇/(4πR^2): dP/dV̇ = 12μT/(4πR^4) with the paper's laws (the T^3
    # cross and bending contributions cancel), and (12μT/R^2 - μT^3/R^4)/(4πR^2) when M also has
    # the transposed coupling. A thick shell (T = 0.2) makes the T^3 difference visible.
    T = 0.2
    mesh = sphere_mesh(0.1)
    terms = ash.Terms(coupling=coupling)
    p0 = ash.solve_step(mesh, T, ZETA, material=PAPER, terms=terms, volume_rate=0.0).pressure
    p1 = ash.solve_step(mesh, T, ZETA, material=PAPER, terms=terms, volume_rate=0.5).pressure
    slope = (p1 - p0) / 0.5
    exact = (12 * MU * T / R**2 - (MU * T**3 / R**4 if coupling == "symmetric" else 0.0)) / (
        4 * np.pi * R**2)
    # the two laws differ by T^2/12 = 0.33 %; the discretisation error is far below that
    assert slope == pytest.approx(exact, rel=3e-4)


def test_power_balance_and_weak_form_residual():
    # with the real velocity as test function: total dissipation = Σ power inputs + P V̇
    mesh = sphere_mesh(0.1)
    band = ash.make_activity("gaussian_band", basal=1.0, overactivity=20.0, width=0.15,
                             axis=(0.0, 0.0, 1.0))
    res = ash.solve_step(mesh, 0.03, band, material=PAPER, volume_rate=0.2)
    t = res.totals
    dissipation = t["D_stretch"] + t["D_bend"] + t["D_cross"] + t["D_shear"]
    inputs = sum(v for k, v in t.items() if k.startswith("P_") and k[2:] in
                 ash.model.operator.ACTIVE_TERMS) + t["P_pressure"]
    assert dissipation == pytest.approx(inputs, rel=1e-9)
    assert res.residual < 1e-9
    assert res.volume_rate == pytest.approx(0.2, rel=1e-10)
