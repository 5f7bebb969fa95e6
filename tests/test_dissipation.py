"""The dissipation of a solved flow computed without the assembled system: against an exact
flow, and by a quadrature of its own from the velocity field.

The power-balance tests elsewhere check ``w ΣD = ΣP + P V̇``, an identity of the assembled
system that holds whatever its strain rates are; these compute D_s = ∫ 4μT 𝒜Δ:Δ dA (the
paper's, docs/model.md §3) from the velocity alone, with 𝒜:Δ = ½Δ + ½(tr Δ) a, so that
𝒜Δ:Δ = ½(|Δ|² + (tr Δ)²)."""

import numpy as np
import pytest
from conftest import PAPER

import activeshell as ash
from activeshell.fem.meridian_elements import gauss_rule, p2_derivatives_1d, p2_values_1d
from activeshell.geometry.meridian import ellipse_meridian
from activeshell.solver.discretisation.meridian import AxisymmetricSolver
from activeshell.solver.solve.request import SolveRequest

T0 = 0.03
BAND = ash.make_activity("gaussian_band", basal=1.0, overactivity=20.0, width=0.15)


@pytest.mark.parametrize("formulation", ["rayleighian", "virtual_power"])
@pytest.mark.parametrize("kind", ["axisymmetric", "sphere"])
def test_a_swelling_sphere_dissipates_what_its_exact_dilation_does(kind, formulation):
    # A uniformly active sphere of radius 1 whose volume grows at V̇ = 0.4: by symmetry the flow
    # is the uniform dilation U = Ṙ n, Ṙ = V̇/(4π), whatever the laws (every term is
    # isotropic), so Δ = (Ṙ/R) a and D_s = 4μT·3(Ṙ/R)²·4πR² exactly. The discrete flow is that
    # dilation to the accuracy of the P2 surface, which is not quite a sphere: measured
    # 1.6e-7 (meridian, 40 elements) and 8e-5 (whole sphere, h = 0.25) in either formulation;
    # asserted 1e-6 and 1e-3.
    rate, radius = 0.4, 1.0
    terms = ash.Terms(formulation=formulation)
    if kind == "axisymmetric":
        surface, solver, tol = ellipse_meridian(radius, radius, 40), AxisymmetricSolver(
            PAPER, terms), 1e-6
    else:
        surface, solver, tol = ash.sphere(radius, 0.25), ash.ShellSolver(PAPER, terms), 1e-3
    res = solver.solve(SolveRequest(surface, T0, 1.0, rate))
    strain = rate / (4.0 * np.pi * radius**3)
    exact = 4.0 * PAPER.viscosity * T0 * 3.0 * strain**2 * 4.0 * np.pi * radius**2
    assert res.totals["D_stretch"] == pytest.approx(exact, rel=tol)


def _meridian_stretching(meridian, velocity: np.ndarray, thickness: float, points: int
                         ) -> float:
    """D_s = ∫ 2μT (Δ_ss² + Δ_φφ² + (Δ_ss + Δ_φφ)²) 2πr ds of the P2 velocity ``(u_r, u_z)``
    on the P2 meridian, with the axisymmetric strain rates Δ_ss = t·∂_s U along the meridian
    and Δ_φφ = u_r / r around the axis, by Gauss–Legendre with ``points`` per element."""
    s, w = gauss_rule(points)
    shape, dshape = p2_values_1d(s), p2_derivatives_1d(s)
    e = np.arange(meridian.n_elements)
    nodes = np.stack([2 * e, 2 * e + 1, 2 * e + 2], axis=1)
    x, u = meridian.nodes[nodes], velocity[nodes]              # (ne, 3, 2)
    dx = np.einsum("qa,eac->eqc", dshape, x)
    length = np.linalg.norm(dx, axis=-1)                       # ds/dξ
    tangent = dx / length[..., None]
    r = np.einsum("qa,ea->eq", shape, x[..., 0])
    du = np.einsum("qa,eac->eqc", dshape, u) / length[..., None]
    along = (tangent * du).sum(-1)
    around = np.einsum("qa,ea->eq", shape, u[..., 0]) / r
    density = 2.0 * PAPER.viscosity * thickness * (along**2 + around**2
                                                   + (along + around) ** 2)
    return float((density * 2.0 * np.pi * r * length * w).sum())


@pytest.mark.parametrize("formulation", ["rayleighian", "virtual_power"])
def test_the_furrows_stretching_dissipation_is_that_of_its_velocity_field(formulation):
    # The cytokinesis band on a whole meridian (60 elements): D_s recomputed from the solved
    # velocity with the textbook strain rates of an axisymmetric flow and 8 Gauss points per
    # element (the solve's kinematics use the element's B map and 4 points). Measured 7e-13
    # relative (12 points give the same; with the solve's 4 points they agree to 2e-16, so
    # the strain rates of the solve are these); asserted 1e-10.
    meridian = ellipse_meridian(1.0, 1.0, 60)
    res = AxisymmetricSolver(PAPER, ash.Terms(formulation=formulation)).solve(
        SolveRequest(meridian, T0, BAND, 0.0))
    independent = _meridian_stretching(meridian, res.velocity, T0, 8)
    assert independent == pytest.approx(res.totals["D_stretch"], rel=1e-10)
    assert res.totals["D_stretch"] > 1e-3 * sum(abs(v) for k, v in res.totals.items()
                                                if k.startswith("P_"))
