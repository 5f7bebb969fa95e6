"""Frictionless contact with a rigid confiner (``[confinement]``, docs/confinement.md): exact
results of the penalty, the power balance with the contact's power, the plate force of a
slowly compressed drop against the liquid-drop solution, and the checks on bad input."""

from pathlib import Path

import numpy as np
import pytest
from conftest import PAPER, eighth_mesh

import activeshell as ash
from activeshell.activity import GaussianBand
from activeshell.analysis.liquid_drop import liquid_drop
from activeshell.errors import ParameterError, SolverError
from activeshell.geometry.meridian import ellipse_meridian
from activeshell.geometry.meshfile import load_mesh
from activeshell.geometry.obstacles import (
    EllipsoidObstacle,
    PlatesObstacle,
    SphereObstacle,
)
from activeshell.io.config import ConfigError, load_config
from activeshell.simulation import Simulation
from activeshell.solver.cells import cell_kind
from activeshell.solver.confinement import Confinement
from activeshell.solver.contact import ContactStep
from activeshell.solver.discretisation.meridian import AxisymmetricSolver
from activeshell.solver.discretisation.triangulated import ShellSolver
from activeshell.solver.solve.request import SolveRequest

FORMULATIONS = ("rayleighian", "virtual_power")
KINDS = ("axisymmetric", "eighth_sphere")
PASSIVE_WEIGHT = {"rayleighian": 2.0, "virtual_power": 1.0}
BAND = GaussianBand(kind="gaussian_band", basal=1.0, overactivity=20.0, width=0.15,
                    axis=(0.0, 0.0, 1.0), center=(0.0, 0.0, 0.0))
ORIGIN = np.zeros(3)
BENCHMARKS = Path(__file__).resolve().parents[1] / "benchmarks"


def _cell(kind: str, formulation: str):
    """A mirrored unit sphere: the half meridian of 100 elements, or the eighth sphere at
    h = 0.1, with a solver of the paper's cortex in ``formulation`` and its whole volume."""
    surface = (ellipse_meridian(1.0, 1.0, 100, True) if kind == "axisymmetric"
               else eighth_mesh(0.1))
    solver = AxisymmetricSolver if kind == "axisymmetric" else ShellSolver
    return (surface, solver(PAPER, ash.Terms(formulation=formulation)),
            cell_kind(kind).volume(surface))


# --- the obstacles' gaps ----------------------------------------------------------------------

def test_the_ellipsoid_gap_is_the_distance_to_its_closest_point():
    # points on rays from the centre at known offsets along the surface normal: the closest
    # point of x = y + s n(y) is y while |s| is below the smallest radius of curvature, so the
    # gap is -s (inside positive) and ν = -n (into the ellipsoid) to round-off
    rng = np.random.default_rng(1)
    axes = np.array([1.5, 1.0, 0.8])
    u = rng.normal(size=(400, 3))
    y = u / np.linalg.norm(u / axes, axis=1)[:, None]       # on the surface
    n = y / axes ** 2
    n /= np.linalg.norm(n, axis=1)[:, None]
    s = rng.uniform(-0.2, 0.2, size=400)
    ellipsoid = EllipsoidObstacle(ORIGIN, axes, inside=True)
    gap = ellipsoid.gap(y + s[:, None] * n, 0.0)
    assert np.abs(gap.gap + s).max() < 1e-12
    assert np.abs(gap.normal + n).max() < 1e-9
    outside = EllipsoidObstacle(ORIGIN, axes, inside=False).gap(y + s[:, None] * n, 0.0)
    assert np.array_equal(outside.gap, -gap.gap)


@pytest.mark.parametrize("point", [(0.3, 0.0, 0.0), (0.1, 0.0, 0.05), (0.0, 0.0, 0.01),
                                   (0.0, 0.0, 0.0), (0.5, 0.2, 0.9)])
def test_the_ellipsoid_gap_deep_inside_is_the_distance_to_the_surface(point):
    # far from the surface (where the start of the Newton iteration matters), on the long
    # axis of a prolate spheroid (the degenerate case: the closest points form a circle) and
    # at the centre: against the nearest of 1.3e6 surface samples (their spacing bounds the
    # error by 1e-5)
    axes = np.array([0.86, 0.86, 1.4333])
    theta, phi = np.meshgrid(np.linspace(0, np.pi, 801), np.linspace(0, 2 * np.pi, 1601))
    surface = np.stack([axes[0] * np.sin(theta) * np.cos(phi),
                        axes[1] * np.sin(theta) * np.sin(phi), axes[2] * np.cos(theta)], -1)
    exact = np.linalg.norm(surface.reshape(-1, 3) - np.array(point), axis=1).min()
    gap = EllipsoidObstacle(ORIGIN, axes).gap(np.array([point]), 0.0)
    assert gap.gap[0] == pytest.approx(exact, abs=1e-5)
    assert np.linalg.norm(gap.normal[0]) == pytest.approx(1.0, abs=1e-12)


def test_the_plates_gap_follows_their_separation_in_time():
    plates = Confinement(shape="plates", gap="2 - 0.1*t", center=(0.0, 0.0, 0.5)).obstacle()
    assert isinstance(plates, PlatesObstacle)
    points = np.array([[0.3, 0.2, 1.2], [0.0, 0.0, -0.4], [5.0, 0.0, 0.5]])
    gap = plates.gap(points, 2.0)                  # plates at z = 0.5 ± 0.9
    assert gap.gap == pytest.approx([0.2, 0.0, 0.9], abs=1e-15)
    assert gap.part.tolist() == [0, 1, 0]
    assert gap.normal[:, 2].tolist() == [-1.0, 1.0, -1.0]


def _sphere_file(path: Path, radius: float, h: float, p2: bool = True) -> Path:
    """A sphere's surface written as a mesh file (6-node triangles, or its flat corners)."""
    import meshio

    from activeshell.fem.elements import P2_TO_VTK
    mesh = ash.sphere(radius, h)
    cells = ([("triangle6", mesh.triangles[:, P2_TO_VTK])] if p2
             else [("triangle", mesh.triangles[:, :3])])
    meshio.write(path, meshio.Mesh(mesh.nodes if p2 else mesh.nodes[:mesh.n_vertices], cells))
    return path


def test_a_whole_cell_in_a_cavity_keeps_its_free_rotations_free_under_a_two_step_solve():
    # A whole sphere in a cavity of radius 0.999 (all in contact), solved as BDF2 solves: on
    # the current surface, for a step that ends at a base surface plus Δt U, the base moved
    # tangentially (non-rigidly) by 1e-3. The rotations about the cavity's centre are left
    # free by the contact exactly (ν ∥ x̂ - c at the anchor x̂ where ν is taken), so they must
    # stay pinned and projected out: the solution has no rigid rotation (its L2 rotation part
    # measured <= 3e-14 of max|U|, asserted 1e-6; with the rigid stiffness taken on the
    # solve's own surface it was 0.40 against a flow of 0.007). Translations are held.
    from activeshell.solver.discretisation.triangulated_constraints import (
        rigid_modes,
        rigid_projector,
    )
    mesh = ash.sphere(1.0, 0.3)
    solver = ShellSolver(PAPER)
    d = solver.discretise(mesh, 0.02, 1.0)
    rotations = np.linalg.qr(rigid_modes(d.surface, d.topo.layout, d.d_edges, d.frames)
                             [:, 3:])[0]
    without_rotation = rigid_projector(d.geo, mesh, d.topo.layout, rotations)
    rng = np.random.default_rng(3)
    for offset in (1e-4, 1e-3):
        noise = rng.normal(size=mesh.nodes.shape)
        noise -= (noise * mesh.nodes).sum(1, keepdims=True) * mesh.nodes
        res = solver.solve(SolveRequest(
            mesh, 0.02, 1.0, volume_rate=0.0, implicit_dt=0.01,
            base_nodes=mesh.nodes + offset * noise,
            contact=ContactStep(SphereObstacle(ORIGIN, 0.999), 1000.0, 0.01)))
        x = np.zeros(d.n_dofs)
        x[:res.velocity.size] = res.velocity.ravel()
        rigid = np.abs(x - without_rotation(x)).max()
        assert rigid < 1e-6 * np.abs(x).max()


def test_a_mesh_file_confinement_has_the_gap_of_the_surface_it_meshes(tmp_path):
    # a sphere of radius 1.2 read from a P2 mesh file against the exact sphere, at points
    # within 0.1 of it: the gap and the normal are those of the P2 surface, O(h⁴) and O(h³)
    # off the sphere; measured 7.3e-7 / 5.7e-5 at h = 0.1 and 5.5e-8 / 6.4e-6 at h = 0.05
    # (asserted 2e-6 / 1e-4 at h = 0.1); flat triangles of the same vertices: 1.5e-3 / 0.047
    from activeshell.geometry.obstacles import MeshObstacle
    rng = np.random.default_rng(0)
    u = rng.normal(size=(2000, 3))
    points = u / np.linalg.norm(u, axis=1)[:, None] * rng.uniform(1.1, 1.3, 2000)[:, None]
    exact = SphereObstacle(ORIGIN, 1.2).gap(points, 0.0)
    read = Confinement(shape="file", path=str(_sphere_file(tmp_path / "s.vtu", 1.2, 0.1)),
                       center=(0.0, 0.0, 0.0)).obstacle()
    assert isinstance(read, MeshObstacle)
    gap = read.gap(points, 0.0)
    assert np.abs(gap.gap - exact.gap).max() < 2e-6
    assert np.abs(gap.normal - exact.normal).max() < 1e-4
    far = SphereObstacle(ORIGIN, 1.2).gap(0.5 * points, 0.0)   # deep inside: sign and size
    assert np.all(read.gap(0.5 * points, 0.0).gap >= far.gap - 1e-12)


def test_a_mesh_file_cavity_adds_k_times_the_overlap_to_the_pressure_of_a_whole_cell(tmp_path):
    # the cavity test on the whole sphere (h = 0.2), the cavity of radius 0.99 read from a P2
    # file (h = 0.05): the pressure of the exact cavity to 3.3e-6 (asserted 1e-5: the file
    # surface's distance from the sphere, 5e-8, over δ = 0.01, and its normals), and P_free +
    # kδ to the coarse cell's O(h⁴) surface error (7.7e-4 at h = 0.2, as the eighth sphere's
    # 4.9e-5 at h = 0.1 predicts; asserted 1e-3). The whole cell's rotations stay free
    # (pinned and projected out), its translations are held by the contact.
    from activeshell.geometry.obstacles import MeshObstacle
    cell = ash.sphere(1.0, 0.2)
    solver = ShellSolver(PAPER)
    volume = cell_kind("sphere").volume(cell)
    common = dict(volume_rate=0.0, volume_target=(volume, 0.04), implicit_dt=0.04)
    obstacle = MeshObstacle(ORIGIN, load_mesh(_sphere_file(tmp_path / "c.vtu", 0.99, 0.05)))
    free = solver.solve(SolveRequest(cell, 0.02, 1.0, **common))
    res = solver.solve(SolveRequest(cell, 0.02, 1.0, contact=ContactStep(obstacle, 100.0, 0.04),
                                    **common))
    exact = solver.solve(SolveRequest(
        cell, 0.02, 1.0, **common, contact=ContactStep(SphereObstacle(ORIGIN, 0.99), 100.0, 0.04)))
    assert (res.pressure - free.pressure) / (100.0 * 0.01) == pytest.approx(1.0, abs=1e-3)
    assert res.pressure == pytest.approx(exact.pressure, rel=1e-5)


def test_a_mesh_file_confinement_needs_a_whole_cell_and_a_valid_mesh(tmp_path):
    import meshio

    from activeshell.errors import MeshError
    good = _sphere_file(tmp_path / "shell.vtu", 1.3, 0.2)
    sets = ['confinement.shape="file"', "confinement.radius=default",
            f'confinement.path="{good}"']
    with pytest.raises(ParameterError, match="needs a whole 3D cell"):
        Simulation(load_config(SWELLING, sets)).initial_state()
    whole = Simulation(load_config(SWELLING, [*sets, 'geometry.shape="sphere"',
                                              "geometry.mirror=default", "geometry.h=0.3",
                                              "geometry.profile=default"]))
    assert whole.initial_state().step == 0
    mesh = ash.sphere(1.3, 0.3)
    open_surface = tmp_path / "open.vtu"
    meshio.write(open_surface, meshio.Mesh(mesh.nodes[:mesh.n_vertices],
                                           [("triangle", mesh.triangles[1:, :3])]))
    with pytest.raises(MeshError, match="open|boundary"):
        Simulation(load_config(SWELLING, [*sets[:2], f'confinement.path="{open_surface}"',
                                          'geometry.shape="sphere"', "geometry.mirror=default",
                                          "geometry.profile=default"]))


# --- exact results of one solve ---------------------------------------------------------------

@pytest.mark.parametrize("formulation", FORMULATIONS)
@pytest.mark.parametrize("kind", KINDS)
def test_a_sphere_in_a_smaller_cavity_adds_k_times_the_overlap_to_its_pressure(kind,
                                                                                formulation):
    # docs/confinement.md §1.6 item 2: a uniform sphere of radius 1 in a cavity of radius
    # R_s = 0.99 is in contact everywhere, with penetration δ = 0.01, so at conserved volume
    # it stays at rest (U = 0) and Laplace's law takes the uniform contact pressure kδ on top
    # of the free pressure: P = P_free + kδ. The free and the contacted solve share the
    # discretisation, so the difference is exact up to the P2 surface's distance from the
    # sphere at the points, O(h⁴): measured 6e-9 on the meridian of 100 elements; 4.9e-5,
    # 1.2e-5, 3.2e-6 on the eighth sphere at h = 0.1, 0.07, 0.05 (order 4.0); asserted 1e-4.
    # Both formulations alike (the contact enters once in either, as the pressure does).
    cell, solver, volume = _cell(kind, formulation)
    k, radius, dt = 100.0, 0.99, 0.04
    common = dict(volume_rate=0.0, volume_target=(volume, dt), implicit_dt=dt)
    free = solver.solve(SolveRequest(cell, 0.02, 1.0, **common))
    contact = ContactStep(SphereObstacle(ORIGIN, radius), k, dt)
    res = solver.solve(SolveRequest(cell, 0.02, 1.0, contact=contact, **common))
    overlap = 1.0 - radius
    assert (res.pressure - free.pressure) / (k * overlap) == pytest.approx(1.0, abs=1e-4)
    area = res.geometry.weights.sum()
    assert res.contact.force == pytest.approx(k * overlap * area, rel=1e-4)
    assert res.contact.area == pytest.approx(area, rel=1e-12)
    assert res.contact.penetration == pytest.approx(overlap, rel=1e-4)
    assert np.abs(res.velocity).max() < 1e-5
    assert res.contact.solves == 1


def _balance(res, formulation: str) -> tuple[float, float]:
    """``(w ΣD, ΣP)``: the passive dissipation and every power input, the contact's among
    them (docs/confinement.md §1.5)."""
    t = res.totals
    dissipation = t["D_stretch"] + t["D_bend"] + t["D_cross"] + t["D_shear"]
    return (PASSIVE_WEIGHT[formulation] * dissipation,
            sum(v for k, v in t.items() if k.startswith("P_")))


@pytest.mark.parametrize("formulation", FORMULATIONS)
@pytest.mark.parametrize("kind", KINDS)
def test_the_power_balance_closes_with_a_cortex_sliding_over_the_contact(kind, formulation):
    # The cytokinesis band inside a cavity of radius 0.995 that the whole cell touches, V̇ = 0.2:
    # the band drives a cortical flow along the wall. With the real velocity as test function
    # w ΣD = ΣP_term + P V̇ + P_contact (P_contact = ∫ t_c·U dA with the traction the solve
    # used), to round-off: measured <= 1e-12, asserted 1e-9. The cortex slides along the wall
    # towards the band (tangential speed at the contact points up to 3.7 % of the largest,
    # the furrow's inward, speed; asserted > 1 %), and the traction has no tangential part,
    # so no friction power can hide in the balance.
    cell, solver, _ = _cell(kind, formulation)
    contact = ContactStep(SphereObstacle(ORIGIN, 0.995), 100.0, 0.0)
    res = solver.solve(SolveRequest(cell, 0.03, BAND, 0.2, contact=contact))
    assert res.contact.area == pytest.approx(res.geometry.weights.sum(), rel=1e-12)
    dissipation, inputs = _balance(res, formulation)
    assert dissipation == pytest.approx(inputs, rel=1e-9)
    assert abs(res.totals["P_contact"]) > 1e-3 * abs(inputs)
    assert res.residual < 1e-9
    geo = res.geometry
    u = geo.interpolate(res.velocity)
    radial = geo.points / np.linalg.norm(geo.points, axis=-1, keepdims=True)
    sliding = np.linalg.norm(u - (u * radial).sum(-1, keepdims=True) * radial, axis=-1)
    assert sliding.max() > 0.01 * np.linalg.norm(res.velocity, axis=1).max()


@pytest.mark.parametrize("formulation", FORMULATIONS)
@pytest.mark.parametrize("kind", KINDS)
def test_the_power_balance_closes_with_the_contact_implicit_in_the_step(kind, formulation):
    # A swelling (V̇ = 0.3) towards a cavity of radius 1.0005 the cell does not touch yet: only
    # the predicted end-of-step gap g_n + Δt ν·U is negative, so the contact is all implicit
    # (the Δt k ν νᵀ block). At T = 0.02 and ζ = 0 the isotropic tension of the linearly
    # implicit update vanishes (v_p = k_d T), so the balance is w ΣD = P V̇ + P_contact, to
    # round-off (measured <= 1e-13, asserted 1e-9), and the contact holds the surface at the
    # wall (below).
    cell, solver, _ = _cell(kind, formulation)
    contact = ContactStep(SphereObstacle(ORIGIN, 1.0005), 1000.0, 0.04)
    res = solver.solve(SolveRequest(cell, 0.02, 0.0, 0.3, implicit_dt=0.04, contact=contact))
    assert res.contact.solves >= 2         # found from the prediction, not from the start
    dissipation, inputs = _balance(res, formulation)
    assert dissipation == pytest.approx(inputs, rel=1e-9)
    assert res.totals["P_contact"] < 0     # the wall takes power out of the swelling
    # The volume rate is imposed, so the wall cannot stop the swelling: the step still ends
    # Δt V̇/A - 5e-4 = 4.5e-4 past the wall, which is what the contact's pressure over k
    # holds (measured to 5e-7 on the meridian and 3e-4 on the eighth sphere, whose P2
    # surface is not exactly the sphere; asserted 1e-3)
    overshoot = 0.04 * 0.3 / (res.geometry.weights.sum() * cell.multiplicity) - 5e-4
    assert res.contact.penetration == pytest.approx(overshoot, rel=1e-3)


# --- runs -------------------------------------------------------------------------------------

EXAMPLES = Path(ash.__file__).parent / "examples"
#: the liquid-drop limit (docs/confinement.md §1.1 case B): turnover tension off, T0 = v_p/k_d
#: small (T0 |H| = 0.2 % non-uniformity of γ = ζT/2 = 0.01) and turnover fast against the
#: compression (k_d = 4 ≫ ḣ)
LIQUID_DROP = ["material.polymerization=0.008", "material.initial_thickness=0.002",
               "activity.basal=10.0", 'numerics.terms_off=["turnover_tension"]',
               "geometry.h=0.02", "output.fields_every=0", "output.checkpoint_every=0"]


def _compressed(speed: float, extra: list[str] = ()) -> tuple[list, list]:
    """The axisymmetric plate compression at ``speed`` (each plate) from a gap of 2.004 to
    1.6: its rows, and at every step the largest penetration of a node and the penalty
    length p_max/k of that solve."""
    sets = [*LIQUID_DROP, f'confinement.gap="2*minimum(1.0, 1.002 - {speed}*t)"',
            f"time.t_end={0.2004 / speed:.6g}", *extra]
    sim = Simulation(load_config(EXAMPLES / "plate_compression_axisymmetric.toml", sets))
    depths = []

    def penetration(rec, row):
        points = sim.cell.points(rec.state.mesh)
        gap = sim.stepper.obstacle.gap(points, rec.state.time).gap
        depths.append((max(-gap.min(), 0.0),
                       row["contact_pressure_max"] / sim.config.confinement.stiffness))

    summary = sim.run(None, callbacks=(penetration,), progress=False)
    return summary.rows, depths


def test_the_plate_force_of_a_slow_compression_is_the_liquid_drop_force():
    # docs/confinement.md §1.3–1.5. A cortex of uniform tension γ = ζT/2 compressed slowly
    # between frictionless plates is the liquid drop of activeshell.analysis.liquid_drop,
    # F = γ R f(h/R). The viscous shell adds a force linear in the plate speed, so two speeds
    # (0.006 and 0.003 per plate) extrapolate to the quasi-static force 2F(v/2) - F(v).
    # Compared at the gap each row's solve ends its step at. Measured at h = 0.9, 0.85, 0.81:
    # F(v)/F_drop - 1 = 0.88 / 0.60 / 0.52 %, F(v/2) 0.44 / 0.33 / 0.27 % (halved: linear in
    # speed), extrapolated -0.004 / +0.050 / +0.021 %: within the penalty's ½F′P/k (0.09 %)
    # and the 0.2 % non-uniformity of T. Asserted: extrapolated within 0.3 % (the issue asks 1 %),
    # the slow run alone within 1 %, each excess positive and halved with the speed to 25 %.
    forces = {}
    for speed in (0.006, 0.003):
        rows, depths = _compressed(speed)
        t = np.array([r["time"] + r["dt"] for r in rows])
        h = np.minimum(1.0, 1.002 - speed * t)
        force = np.array([r["plate_force"] for r in rows])
        gamma = 10.0 * np.array([r["thickness_mean"] for r in rows]) / 2.0
        forces[speed] = (h[::-1], (force / gamma)[::-1])
        # no node ever deeper in the plates than the penalty length p_max/k of the solve that
        # moved it there (+ 10 %: the nodes lie between the quadrature points where the
        # penalty acts; measured up to +4.1 %, asserted 10 %)
        depth = np.array(depths)
        assert np.all(depth[1:, 0] <= 1.1 * depth[:-1, 1] + 1e-12)
    for h in (0.9, 0.85, 0.81):
        exact = liquid_drop(h).force
        fast, slow = (np.interp(h, *forces[s]) / exact - 1.0 for s in (0.006, 0.003))
        assert abs(2.0 * slow - fast) < 3e-3 * (1 + fast)
        assert 0.0 < slow < 1e-2 and 0.0 < fast
        assert fast / slow == pytest.approx(2.0, rel=0.25)


SWELLING = EXAMPLES / "hypo_osmotic_in_sphere_axisymmetric.toml"


def _rows(config: Path, sets: list[str]) -> list[dict]:
    return Simulation(load_config(config, sets)).run(None, progress=False).rows


def _without_confinement(config: Path, tmp_path: Path) -> Path:
    """The same configuration file without its ``[confinement]`` section."""
    import tomllib

    import tomli_w
    data = tomllib.loads(config.read_text())
    del data["confinement"]
    free = tmp_path / "free.toml"
    free.write_text(tomli_w.dumps(data))
    return free


def test_swelling_in_a_sphere_is_the_free_swelling_until_contact_then_held_at_the_wall(
        tmp_path):
    # The hypo-osmotic example: a cell swelling to radius 1.2012 inside a sphere of 1.2.
    # * Before the first contact the run is the free run bit for bit (the contact adds nothing
    #   to a system with no active point): 30 rows here.
    # * Every step follows the volume program exactly (V_{n+1} its target from V_n and A_n):
    #   the wall holds the shape, not the volume (asserted 1e-12, the volume solve's
    #   tolerance).
    # * In contact the cell's pressure minus the mean contact pressure is the free cell's
    #   pressure at the same time, 2γ/R of the same sphere: measured 6e-12 relative at t = 5,
    #   asserted 1e-6; the penetration is the volume's excess, 0.00119 of 0.0012 (the
    #   program's tail still to come).
    end = _swelling_held_at_the_wall(SWELLING, tmp_path)
    assert end["contact_area"] == pytest.approx(end["area"], rel=1e-12)
    assert 1.15e-3 < end["penetration_max"] < 1.2e-3


def _swelling_held_at_the_wall(config, tmp_path):
    """The swelling's three assertions (the free run until contact, the volume program at
    every step, the wall taking the excess pressure at the end); the last confined row."""
    confined = _rows(config, [])
    free = _rows(_without_confinement(config, tmp_path), [])
    touched = next(i for i, r in enumerate(confined) if r["contact_area"] > 0)
    assert touched >= 25
    for a, b in zip(confined[:touched], free[:touched], strict=True):
        assert all(a[k] == b[k] for k in b if k != "wall_time")
    program = Simulation(load_config(config, [])).stepper.volume
    for a, b in zip(confined[:-1], confined[1:], strict=True):
        target = program.target(a["time"], b["time"], a["volume"], a["area"])
        assert b["volume"] == pytest.approx(target, rel=1e-12)
    end, end_free = confined[-1], free[-1]
    mean_contact = end["contact_force"] / end["contact_area"]
    assert end["pressure"] - mean_contact == pytest.approx(end_free["pressure"], rel=1e-6)
    return end


def test_a_run_in_contact_resumes_exactly_and_writes_the_contact_pressure(tmp_path):
    # interrupted at step 40 of the plate compression (in contact since step 2) and resumed:
    # the rows are those of the uninterrupted run to round-off (the penalty carries no state),
    # and the
    # frames carry the contact pressure (element means), zero off the plates and close to P
    # at the middle of the contact disk (measured 2.5 % below: the cortical flow off the
    # plates of docs/confinement.md §1.1; asserted 5 %)
    from conftest import interrupted_and_resumed

    from activeshell.io.results import read_run
    config = EXAMPLES / "plate_compression_axisymmetric.toml"
    sets = ["time.t_end=6", "output.checkpoint_every=5", "output.fields_every=20"]
    whole = _rows(config, sets)
    _, resumed = interrupted_and_resumed(str(config), sets, 40, tmp_path / "run")
    assert len(resumed) == len(whole)
    for a, b in zip(whole, resumed, strict=True):
        for key in ("plate_force", "pressure", "furrow_radius", "penetration_max"):
            assert b[key] == pytest.approx(a[key], rel=1e-10, abs=1e-15)
    frame = read_run(tmp_path / "run").frames[-1]
    p = frame.cell["contact_pressure"]
    assert p[0] == pytest.approx(whole[-1]["pressure"], rel=0.05)
    assert np.sum(p > 0) < 0.2 * p.size


def test_a_3d_run_in_contact_resumes_exactly_through_a_remesh(tmp_path):
    # the quarter-ellipsoid eggshell at h = 0.15, remeshed every 4 steps at that size (the
    # example's curvature and furrow sizes off), interrupted at step 6 (in contact since step
    # 3, after a remesh) and resumed: the rows are those of the uninterrupted run to round-off
    from conftest import interrupted_and_resumed
    config = EXAMPLES / "cytokinesis_eggshell.toml"
    sets = ["geometry.h=0.15", "time.t_end=0.48", "output.checkpoint_every=2",
            "output.fields_every=0", "remeshing.points_per_radius=0",
            "remeshing.furrow_size=default", "remeshing.hmin=default", "remeshing.hausd=0.05"]
    whole = _rows(config, sets)
    _, resumed = interrupted_and_resumed(str(config), sets, 6, tmp_path / "run")
    assert sum(r["remeshed"] for r in whole) >= 2 and whole[6]["contact_area"] > 0
    assert len(resumed) == len(whole)
    for a, b in zip(whole, resumed, strict=True):
        for key in ("contact_force", "pressure", "furrow_radius", "volume"):
            assert b[key] == pytest.approx(a[key], rel=1e-9, abs=1e-14), key


@pytest.mark.parametrize(("sets", "message"), [
    (["confinement.radius=0.9"], "starts outside its confinement: it overlaps it by 0.1"),
    (["confinement.center=[0.0, 0.0, 0.05]"], "does not have the cell's symmetry"),
    (["confinement.side=\"outside\""], "starts inside its obstacle"),
    (['geometry.mirror=false', "confinement.center=[0.0, 0.0, 0.05]"],
     "is off the cell's initial centroid .* differ by up to 0.05"),
])
def test_a_cell_overlapping_its_confinement_is_refused_in_one_line(sets, message):
    sim = Simulation(load_config(SWELLING, sets))
    with pytest.raises(ParameterError, match=message):
        sim.initial_state()


@pytest.mark.parametrize(("sets", "message"), [
    (["confinement.radius=default"], "needs confinement.radius"),
    (["confinement.gap=1.5"], "confinement.gap does not apply to shape = 'sphere'"),
    (['confinement.shape="plates"', "confinement.radius=default", "confinement.gap=-1"],
     "confinement.gap: must be > 0"),
    (['confinement.shape="plates"', "confinement.radius=default", 'confinement.gap="2 - x"'],
     "name 'x' is not allowed"),
    (['confinement.shape="ellipsoid"', "confinement.radius=default",
      "confinement.semi_axes=[1.0, 0.0, 1.0]"], "must all be > 0"),
    (["confinement.stiffness=0"], "confinement.stiffness: must be > 0"),
    (["confinement.stifness=10"], "stiffness"),
    (['confinement.shape="plates"', "confinement.radius=default", 'confinement.gap="2 - t"'],
     "is 0 at t = 2: the plates. separation must stay positive"),
    (["confinement.axis=[1.0, 0.0, 0.0]"], "confinement.axis"),
    (['time.geometry_update="explicit"', 'time.implicit_tension="active"',
      'time.scheme="euler"'], "needs time.geometry_update = 'linearly_implicit'"),
])
def test_bad_confinement_settings_are_refused_at_load_time(sets, message):
    with pytest.raises(ConfigError, match=message):
        load_config(SWELLING, sets)


@pytest.mark.slow
def test_swelling_in_a_sphere_on_the_eighth_sphere_is_held_at_the_wall(tmp_path):
    # the 3D example (h = 0.05) under the swelling test's three assertions; the first contact
    # comes at row 30 here too, and P - <p_c> is the free cell's pressure to 5e-10 (asserted
    # 1e-6)
    end = _swelling_held_at_the_wall(EXAMPLES / "hypo_osmotic_in_sphere_eighth.toml", tmp_path)
    assert end["contact_area"] == pytest.approx(end["area"], rel=1e-9)


def test_check_describes_the_confinement():
    from activeshell.inspection import describe_config
    lines = describe_config(load_config(EXAMPLES / "plate_compression_axisymmetric.toml", []))
    assert any(line.startswith("confinement: plates") and "nearest gap 0.002" in line
               for line in lines)


def _series(rows: list[dict], key: str, solve: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """(time, column) of the rows before the last (whose solve, at Δt = 0, takes the contact
    explicitly); the time of a solve's column is its step's end (``solve``), where the plates
    stand, that of a shape column the row's own."""
    return (np.array([r["time"] + (r["dt"] if solve else 0.0) for r in rows[:-1]]),
            np.array([r[key] for r in rows[:-1]]))


@pytest.mark.slow
def test_plate_compression_on_the_eighth_sphere_follows_the_axisymmetric_plate_force():
    # The plate-compression examples, compared at the same gap (each solve's step end): the
    # eighth sphere at h = 0.05 against the meridian at h = 0.01, itself converged (h/2 moves
    # its force by <= 0.05 %, Δt/2 by <= 0.1 % once the disk is in contact). Measured: within
    # 0.73 % for t in [2, 3], 0.27 % after t = 3, 0.054 % once held; asserted 1 % from t = 2.
    # Before that the contact disk spans a few 3D elements (radius 0.2 at t = 2) and the 3D
    # force is 4 % off at t < 1, 2 % at t < 2: not asserted, under-resolved in 3D.
    axi = _rows(EXAMPLES / "plate_compression_axisymmetric.toml", ["output.fields_every=0"])
    cell = _rows(EXAMPLES / "plate_compression_eighth.toml", ["output.fields_every=0"])
    t, f = _series(cell, "plate_force")
    t_axi, f_axi = _series(axi, "plate_force")
    resolved = t > 2.0
    gap = np.abs(f[resolved] / np.interp(t[resolved], t_axi, f_axi) - 1.0)
    assert gap.max() < 1e-2


@pytest.mark.slow
def test_eggshell_cytokinesis_on_the_quarter_ellipsoid_follows_the_axisymmetric_furrow():
    # the eggshell examples to t = 2: the quarter ellipsoid at h = 0.05 against the meridian
    # at h = 0.008; measured: furrow radius within 0.037 % and contact force within 0.04 %
    # (asserted 1 %), the remeshed 3D cell in contact through 10 remeshes
    sets = ["time.t_end=2", "output.fields_every=0"]
    axi = _rows(EXAMPLES / "cytokinesis_eggshell_axisymmetric.toml", sets)
    cell = _rows(EXAMPLES / "cytokinesis_eggshell.toml", sets)
    assert sum(r["remeshed"] for r in cell) >= 5
    for key, solve in (("furrow_radius", False), ("contact_force", True)):
        t, v = _series(cell, key, solve)
        t_axi, v_axi = _series(axi, key, solve)
        touching = t > 0.2
        gap = np.abs(v[touching] / np.interp(t[touching], t_axi, v_axi) - 1.0)
        assert gap.max() < 1e-2, key


def test_a_relative_confinement_path_is_relative_to_the_configuration_file(tmp_path):
    _sphere_file(tmp_path / "shell.vtu", 1.3, 0.3)
    text = (EXAMPLES / "plate_compression_eighth.toml").read_text()
    text = (text[:text.index("[confinement]")]
            + '[confinement]\nshape = "file"\npath = "shell.vtu"\n')
    text = text.replace('shape = "eighth_sphere"', 'shape = "sphere"')
    (tmp_path / "run.toml").write_text(text)
    config = load_config(tmp_path / "run.toml")
    assert config.confinement.path == str((tmp_path / "shell.vtu").resolve())


@pytest.mark.parametrize("kind", KINDS)
def test_an_active_set_that_does_not_settle_within_the_limit_is_refused(kind, monkeypatch):
    # The swelling towards the cavity above settles its active set in a known number of
    # solves (the first from the points that penetrate where the solve stands: none; then the
    # predicted ones); allowed one solve fewer, the same step is refused with the message
    # that says what to do, rather than returning a solve on an unsettled set.
    from activeshell.solver.solve import active_set

    cell, solver, _ = _cell(kind, "rayleighian")
    request = SolveRequest(cell, 0.02, 0.0, 0.3, implicit_dt=0.04,
                           contact=ContactStep(SphereObstacle(ORIGIN, 1.0005), 1000.0, 0.04))
    needed = solver.solve(request).contact.solves
    assert needed >= 2
    monkeypatch.setattr(active_set, "MAX_ACTIVE_SET_SOLVES", needed - 1)
    with pytest.raises(SolverError, match=rf"the contact's active set did not settle in "
                       rf"{needed - 1} solves: reduce time\.dt"):
        solver.solve(request)
