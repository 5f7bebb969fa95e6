"""The linearly implicit surface update: the tension stiffness is the Hessian of ∫τ dA, leaves
rest states alone, and lifts the explicit update's step limit (docs/model.md §7.4)."""

import numpy as np
import pytest
import scipy.sparse as sp
from conftest import EXPLICIT_ADAPTIVE, PAPER, eighth_mesh, interrupted_and_resumed, sphere_mesh

import activeshell as ash
from activeshell.fem.element_geometry import element_geometry
from activeshell.geometry.measures import surface_area
from activeshell.model.tension_stiffness import tension_stiffness
from activeshell.solver.solve.request import SolveRequest


def _global(mesh, K_e):
    dofs = (3 * mesh.triangles[:, :, None] + np.arange(3)).reshape(-1, 18)
    rows = np.repeat(dofs, 18, axis=1).ravel()
    cols = np.tile(dofs, (1, 18)).ravel()
    n = 3 * mesh.n_nodes
    return sp.coo_matrix((K_e.ravel(), (rows, cols)), shape=(n, n)).tocsr()


def test_tension_stiffness_is_the_hessian_of_the_discrete_area():
    # τ = 1: uᵀ K_τ v is the mixed second derivative of the (quadrature) area of the P2
    # surface. Central differences converge to it as h² (measured error 5.5e-2 then 5.5e-4,
    # relative 7e-6): the formula is the exact Hessian, not an approximation of it
    mesh = ash.ellipsoid((1.2, 1.0, 0.8), 0.3)
    geo = element_geometry(mesh, 4)
    K = _global(mesh, tension_stiffness(geo, np.ones(geo.weights.shape)))
    rng = np.random.default_rng(0)
    a, b = rng.standard_normal((2, mesh.n_nodes, 3))
    exact = a.ravel() @ (K @ b.ravel())
    errors = []
    for h in (1e-3, 1e-4):
        def area(s, t):
            return surface_area(mesh, mesh.nodes + s * a + t * b)
        fd = (area(h, h) - area(h, -h) - area(-h, h) + area(-h, -h)) / (4 * h * h)
        errors.append(abs(fd - exact))
    assert 50 < errors[0] / errors[1] < 200
    assert errors[1] < 2e-5 * abs(exact)
    assert abs(K - K.T).max() < 1e-12 * abs(K).max()
    # a translation changes no area to any order: it is in the kernel
    shift = np.tile([0.3, -0.2, 0.5], mesh.n_nodes)
    assert np.abs(K @ shift).max() < 1e-12 * abs(K).max()


@pytest.mark.parametrize("formulation", ["rayleighian", "virtual_power"])
def test_implicit_tension_leaves_the_rest_state_unchanged(formulation):
    # the added term is Δt K_τ U: it vanishes with U, so the sphere at rest keeps its pressure.
    # The discrete sphere (h = 0.2) has a spurious flow of 9e-5 (6.5e-6 at h = 0.1); the
    # implicit term can only damp it, and moves the pressure by 1.2e-8 (relative), far below
    # its discretisation error (test_sphere_pressure)
    mesh = sphere_mesh(0.2)
    terms = ash.Terms(formulation=formulation)
    solver = ash.ShellSolver(PAPER, terms)
    T = PAPER.steady_thickness(1.0)
    explicit = solver.solve(SolveRequest(mesh, T, 2.0))
    implicit = solver.solve(SolveRequest(mesh, T, 2.0, implicit_dt=0.05))
    spurious = np.abs(explicit.velocity).max()
    assert spurious < 2e-4
    assert np.abs(implicit.velocity).max() <= spurious
    assert implicit.pressure == pytest.approx(explicit.pressure, rel=1e-7)


@pytest.mark.slow
def test_cytokinesis_band_is_stable_at_large_steps_under_the_implicit_update():
    # the shipped cytokinesis case at fixed steps, remeshing every 0.05 time units. Explicit at
    # Δt = 0.02 blows up near t = 0.6 (largest speed 0.23 -> 2.4, 9× the converged one); the
    # linearly implicit update at Δt = 0.02 stays within 4.8 % of the Δt = 0.0025 run for
    # t in [0.2, 1] (first order; 25 % at t = 0, where the band switches on and the first step
    # cannot resolve the fast relaxation). Benchmarks/implicit_stability.py runs it to t = 3.7.
    from activeshell.io.config import load_config
    from activeshell.simulation import Simulation

    def run(dt, update):
        sets = [*EXPLICIT_ADAPTIVE, f"time.dt={dt}", "time.adaptive=false", "time.t_end=1.0",
                f'time.geometry_update="{update}"', f"remeshing.every={round(0.05 / dt)}",
                "output.progress=false"]
        rows = Simulation(load_config("examples/cytokinesis_eighth.toml", sets)).run(
            None, progress=False).rows
        return (np.array([r["time"] for r in rows]), np.array([r["max_speed"] for r in rows]))

    t_ref, u_ref = run(0.0025, "linearly_implicit")
    t, u = run(0.02, "linearly_implicit")
    window = t >= 0.2
    gap = np.abs(u[window] / np.interp(t[window], t_ref, u_ref) - 1)
    assert gap.max() < 0.05, f"largest-speed gap {gap.max():.3f}"
    t_ex, u_ex = run(0.02, "explicit")
    assert u_ex.max() > 3 * u_ref[t_ref >= 0.2].max()


def test_resume_is_exact_on_a_closed_surface_under_the_implicit_update(tmp_path):
    # on a closed surface the implicit operator does not annihilate rotations, so the pins that
    # fix the rigid modes shape the solution (docs/model.md §7.4). They are chosen from the
    # current surface at every step, so a resumed run equals the uninterrupted one
    from activeshell.io.config import load_config
    from activeshell.simulation import Simulation

    sets = ["geometry.h=0.3", "time.dt=0.02", "time.adaptive=false", "time.t_end=0.2",
            'time.geometry_update="linearly_implicit"', "remeshing.every=0",
            "remeshing.min_quality=0.0", "output.checkpoint_every=0", "output.fields_every=0",
            "output.progress=false"]
    ref = Simulation(load_config("examples/cytokinesis.toml", sets)).run(
        tmp_path / "ref", progress=False).rows

    cut, rows = interrupted_and_resumed("examples/cytokinesis.toml", sets, 6, tmp_path / "cut")
    assert cut.steps == ref[-1]["step"]
    for a, b in zip(ref, rows, strict=True):
        for key in ("pressure", "max_speed", "furrow_radius", "D_stretch", "thickness_max"):
            assert b[key] == pytest.approx(a[key], rel=1e-10, abs=1e-14), (a["step"], key)


@pytest.mark.parametrize("formulation", ["rayleighian", "virtual_power"])
def test_passive_tension_of_a_swelling_sphere_is_the_laplace_tension(formulation):
    # A sphere swelling at Ṙ/R = e has Δ = e a, so N_p = 4μT 𝒜:Δ = 6μT e a, counted w times
    # in the force balance (w = 2 under the rayleighian): τ_p = 6 w μ T e. Laplace's law for
    # the whole tension, P R / 2 = τ_a + τ_p, then holds up to the O(T²κ²) share of the
    # bending terms (T = 0.02: 4e-4); the quadrature spread of τ_p is the P2 sphere's (5e-5
    # at h = 0.2), so 1e-3 bounds both
    from activeshell.geometry.measures import enclosed_volume

    mesh = eighth_mesh(0.2)
    terms = ash.Terms(formulation=formulation)
    T, zeta, e = 0.02, 1.0, 0.1
    volume = enclosed_volume(mesh)   # the whole cell's
    result = ash.ShellSolver(PAPER, terms).solve(
        ash.SolveRequest(mesh, T, zeta, volume_rate=3 * e * volume))
    tau_p = result.passive_tension
    expected = 6 * terms.passive_weight * PAPER.viscosity * T * e
    assert tau_p.min() == pytest.approx(expected, rel=1e-3)
    assert tau_p.max() == pytest.approx(expected, rel=1e-3)
    radius = (3 * volume / (4 * np.pi)) ** (1 / 3)
    tau_a = zeta * T / 2 + 2 * PAPER.viscosity * (PAPER.depolymerization * T
                                                 - PAPER.polymerization)
    assert result.pressure * radius / 2 == pytest.approx(tau_a + tau_p.mean(), rel=1e-3)


@pytest.mark.parametrize("scheme,thickness", [("euler", "semi_implicit"),
                                              ("bdf2", "semi_implicit"),
                                              ("bdf2", "conservative")])
@pytest.mark.parametrize("config", ["examples/cytokinesis_eighth.toml",
                                    "examples/cytokinesis_axisymmetric.toml"])
def test_resume_is_exact_with_the_lagged_passive_tension_through_a_remesh(tmp_path, config,
                                                                          scheme, thickness):
    # with time.implicit_tension = "total" the state carries the previous solve's passive
    # tension, and under "bdf2" the previous step as well (with the conservative thickness,
    # its solve's mean curvature too): the checkpoint saves them and a remesh carries them
    # over, so a run interrupted right after a remesh and resumed equals the uninterrupted
    # one in every column
    from activeshell.io.config import load_config
    from activeshell.simulation import Simulation

    h = "geometry.h=0.25" if "eighth" in config else "geometry.h=0.05"
    sets = [h, "time.t_end=0.2", "time.dt=0.02", "time.adaptive=false",
            'time.geometry_update="linearly_implicit"', 'time.implicit_tension="total"',
            f'time.scheme="{scheme}"', f'time.thickness_scheme="{thickness}"',
            "remeshing.every=3", "output.checkpoint_every=3", "output.fields_every=0",
            "output.progress=false"]
    ref = Simulation(load_config(config, sets)).run(tmp_path / "ref", progress=False).rows
    assert ref[9]["remeshed"] == 1.0  # step 9 starts from a new mesh

    _, cut = interrupted_and_resumed(config, sets, 9, tmp_path / "cut")
    assert len(cut) == len(ref)
    for a, b in zip(ref, cut, strict=True):
        for key in a:
            if key != "wall_time":
                assert b[key] == pytest.approx(a[key], rel=1e-10, abs=1e-14), (a["step"], key)
