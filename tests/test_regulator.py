"""The regulator carried by the flow (docs/model.md §9): conservation, reactions, diffusion,
rigid motions, coupling, and a run's checkpoints, output and bad input."""

import numpy as np
import pytest
from conftest import cos_mode_growth_rate, interrupted_and_resumed

import activeshell as ash
from activeshell.errors import ParameterError
from activeshell.geometry.meridian import ellipse_meridian
from activeshell.io.config import ConfigError, load_config
from activeshell.model.regulator import Regulator
from activeshell.simulation import Simulation
from activeshell.solver.cells import cell_kind
from activeshell.solver.regulator_update import RegulatorUpdate

AXI = "examples/cytokinesis_axisymmetric.toml"
EIGHTH = "examples/cytokinesis_eighth.toml"
RING = "examples/self_organised_ring_axisymmetric.toml"
#: a regulator raised in a band about the equator, diffusing and raising ζ: it drives a flow
#: (the examples' band made uniform, ζ = 1, so that the regulator alone patterns ζ)
SEEDED = ["activity.overactivity=1.0",
          "regulator.initial=\"1 + 0.5*exp(-z**2/0.05)\"", "regulator.diffusion=0.01",
          "regulator.overactivity=10.0"]
SCHEMES = {"euler": ['time.scheme="euler"'], "bdf2": ['time.scheme="bdf2"'],
           "extrapolated": ['time.scheme="extrapolated"']}
CELLS = {"axisymmetric": (AXI, ["geometry.h=0.02", "time.t_end=1.0"]),
         "eighth_sphere": (EIGHTH, ["geometry.h=0.1", "remeshing.hmin=0.02",
                                    "time.t_end=0.6"])}


def _rows(config: str, sets: list[str], out=None) -> list[dict]:
    rows = []
    Simulation(load_config(config, sets)).run(
        out, (lambda record, row: rows.append(row),), progress=False)
    return rows


def _still_sphere(kind: str):
    if kind == "axisymmetric":
        return ellipse_meridian(1.0, 1.0, 24, False)
    return ash.sphere(h=0.15)


def _legendre(l: int, z: np.ndarray) -> np.ndarray:
    return {1: z, 2: 0.5 * (3 * z**2 - 1), 3: 0.5 * (5 * z**3 - 3 * z)}[l]


@pytest.mark.parametrize("scheme", SCHEMES)
@pytest.mark.parametrize("kind", CELLS)
def test_the_total_is_kept_to_round_off_under_flow_and_remeshing(kind, scheme):
    # no reactions: ∫c dA is a constant of the discrete motion (1ᵀ M c, 1ᵀ K = 0, a direct
    # solve) and the remesh rescales the carried c to its total. Measured ≤ 3e-15 relative
    # while the furrow moves and (eighth sphere) the mesh is remeshed every 4 steps
    config, sets = CELLS[kind]
    rows = _rows(config, [*sets, *SEEDED, *SCHEMES[scheme]])
    total = np.array([r["c_total"] for r in rows])
    assert rows[-1]["furrow_radius"] < 0.98            # the flow moved the cortex
    assert rows[-1]["c_max"] > 1.55                     # and gathered the regulator
    if kind == "eighth_sphere":
        assert sum(r["remeshed"] for r in rows) >= 3
    assert np.abs(total / total[0] - 1.0).max() < 1e-13


@pytest.mark.parametrize("kind", ["axisymmetric", "triangulated"])
def test_reactions_alone_relax_at_the_unbinding_rate_exactly(kind):
    # D = 0 on a still surface: c - k_on/k_off decays as e^{-k_off t} at every node, exactly
    # under the first-order update (the reactions are integrated exactly over each step)
    surface = _still_sphere(kind)
    cell = cell_kind("axisymmetric" if kind == "axisymmetric" else "sphere")
    update = RegulatorUpdate(Regulator(k_on=0.6, k_off=2.0), cell)
    c0 = 1.0 + 0.5 * cell.points(surface)[:, 2] ** 2
    c, dt = c0.copy(), 0.05
    for _ in range(10):
        c = update.first_order(surface, c, surface, dt)
    expected = 0.3 + (c0 - 0.3) * np.exp(-2.0 * 10 * dt)
    assert np.abs(c - expected).max() < 1e-13


@pytest.mark.parametrize("kind", ["axisymmetric", "triangulated"])
def test_a_spherical_harmonic_diffuses_at_its_eigenvalue(kind):
    # Δ_s Y_l = -l(l+1)/R² Y_l: the mode decays at D l(l+1). Measured over 20 backward-Euler
    # steps of Δt = 0.01 (D = 0.02): 0.020 / 0.060 / 0.12 % low for l = 1, 2, 3 on either cell
    # (the time error λΔt/2); asserted 1 %, the bound
    cell = cell_kind("axisymmetric" if kind == "axisymmetric" else "sphere")
    D, dt, n = 0.02, 0.01, 20
    update = RegulatorUpdate(Regulator(diffusion=D), cell)
    surface = _still_sphere(kind)
    z = cell.points(surface)[:, 2]
    K, M = cell.scalar_matrices(surface)
    for l in (1, 2, 3):
        c0 = _legendre(l, z)
        c = c0.copy()
        for _ in range(n):
            c = update.first_order(surface, c, surface, dt)
        ratio = float(c @ (M @ c0)) / float(c0 @ (M @ c0))
        rate = -np.log(ratio) / (n * dt)
        assert rate == pytest.approx(D * l * (l + 1), rel=1e-2)


@pytest.mark.parametrize("kind", ["axisymmetric", "triangulated"])
def test_the_laplacian_of_a_harmonic_converges_at_fourth_order(kind):
    # the Rayleigh quotient cᵀKc / cᵀMc of the interpolated Y_3 against l(l+1) = 12: measured
    # 4.3e-4, 2.8e-5, 1.8e-6 for 12, 24, 48 meridian elements (order 3.96, 3.99) and 5.5e-4,
    # 3.7e-5, 7.0e-6 on spheres of h = 0.3, 0.15, 0.1 (order 3.9, 4.1); asserted above 3.5
    cell = cell_kind("axisymmetric" if kind == "axisymmetric" else "sphere")
    sizes = (12, 24) if kind == "axisymmetric" else (0.3, 0.15)
    errors = []
    for size in sizes:
        surface = (ellipse_meridian(1.0, 1.0, size, False) if kind == "axisymmetric"
                   else ash.sphere(h=size))
        c = _legendre(3, cell.points(surface)[:, 2])
        K, M = cell.scalar_matrices(surface)
        errors.append(abs(float(c @ (K @ c)) / float(c @ (M @ c)) - 12.0) / 12.0)
    order = np.log2(errors[0] / errors[1])
    assert order > 3.5, f"errors {errors}, order {order:.2f}"


def test_a_rigid_rotation_carries_the_pattern_unchanged():
    # the mass and the stiffness of a rotated surface are those of the surface: c moves with
    # its nodes and diffuses exactly as on the cell at rest (to round-off)
    cell = cell_kind("sphere")
    mesh = ash.sphere(h=0.2)
    update = RegulatorUpdate(Regulator(diffusion=0.05, k_on=0.2, k_off=0.5), cell)
    angle = 0.4
    turn = np.array([[np.cos(angle), -np.sin(angle), 0.0], [np.sin(angle), np.cos(angle), 0.0],
                     [0.0, 0.0, 1.0]]) @ np.array([[1.0, 0.0, 0.0],
                                                   [0.0, np.cos(1.1), -np.sin(1.1)],
                                                   [0.0, np.sin(1.1), np.cos(1.1)]])
    c0 = 1.0 + mesh.nodes[:, 0] * mesh.nodes[:, 2] + 0.3 * mesh.nodes[:, 1] ** 3
    rotated = mesh.with_nodes(mesh.nodes @ turn.T)
    at_rest = update.first_order(mesh, c0, mesh, 0.1)
    carried = update.first_order(mesh, c0, rotated, 0.1)
    assert np.abs(carried - at_rest).max() < 1e-12


def test_the_coupling_raises_the_activity():
    linear = Regulator(overactivity=4.0)
    saturating = Regulator(overactivity=4.0, coupling="saturating", saturation=0.5)
    c = np.array([0.0, 0.5, 2.0])
    assert linear.activity(np.ones(3), c).tolist() == [1.0, 3.0, 9.0]
    assert saturating.activity(np.ones(3), c).tolist() == pytest.approx([1.0, 3.0, 4.2])


def test_a_run_checkpoints_resumes_and_writes_the_regulator(tmp_path):
    # interrupted at step 5 and resumed: the rows are those of an uninterrupted run, and the
    # frames carry c and the activity it raises
    from activeshell.io.results import read_run

    sets = [*CELLS["axisymmetric"][1], *SEEDED, "output.checkpoint_every=2",
            "output.fields_every=5"]
    whole = _rows(AXI, sets)
    _, resumed = interrupted_and_resumed(AXI, sets, 5, tmp_path / "run")
    for a, b in zip(whole, resumed, strict=True):
        for key in ("furrow_radius", "c_total", "c_max", "c_min"):
            assert b[key] == pytest.approx(a[key], rel=1e-12, abs=1e-15)
    frame = read_run(tmp_path / "run").frames[-1]
    c, zeta = frame.node["c"], frame.node["activity"]
    assert np.allclose(zeta, 1.0 + 10.0 * c, rtol=1e-12)


@pytest.mark.parametrize(("sets", "message"), [
    (["regulator.diffusion=-1"], "regulator.diffusion"),
    (["regulator.k_off=-0.5"], "regulator.k_off"),
    (['regulator.initial="1 + w"'], "name 'w' is not allowed"),
    (["regulator.initial=-2"], "regulator.initial"),
])
def test_bad_regulator_settings_are_refused_at_load_time(sets, message):
    with pytest.raises(ConfigError, match=message):
        load_config(AXI, sets)


@pytest.mark.parametrize(("config", "initial", "message"), [
    (AXI, "z - 0.5", "regulator.initial gives c = -"),
    (AXI, "1 + 0.5*y + x", "regulator.initial must be symmetric about the z axis"),
    (EIGHTH, "1 + x", "not symmetric about the mirror plane x = 0"),
])
def test_an_initial_regulator_the_cell_cannot_take_is_refused(config, initial, message):
    sim = Simulation(load_config(config, [f'regulator.initial="{initial}"', "geometry.h=0.2"]
                                 if config == EIGHTH else [f'regulator.initial="{initial}"']))
    with pytest.raises(ParameterError, match=message):
        sim.initial_state()


def test_without_a_section_nothing_changes():
    rows = _rows(AXI, CELLS["axisymmetric"][1][:1] + ["time.t_end=0.2"])
    assert "c_total" not in rows[0]


def test_a_regulator_that_does_not_couple_leaves_the_mechanics_alone():
    # δζ = 0: the same flow, thickness and furrow as without the section, to the last bit
    sets = [*CELLS["axisymmetric"][1][:1], "time.t_end=0.4"]
    without = _rows(AXI, sets)
    carried = _rows(AXI, [*sets, "regulator.diffusion=0.01", "regulator.k_on=1.0",
                          "regulator.k_off=1.0"])
    for a, b in zip(without, carried, strict=True):
        for key in ("furrow_radius", "thickness_max", "pressure", "D_stretch"):
            assert b[key] == a[key]


# -- the linear stability of the uniform state on a flat sheet (docs/model.md §9.1) ----------
MU, KD, VP = 1.0, 4.0, 0.08      # the default material; T0 = v_p / k_d = 0.02
T0 = VP / KD
WEIGHT = {"rayleighian": 2.0, "virtual_power": 1.0}


def _stability_matrix(dzeta: float, formulation: str, basal=1.0, c0=1.0, D=0.01, k_off=1.0,
                      q=np.pi) -> np.ndarray:
    """d/dt (δc, δT) = A (δc, δT) for the mode cos(qx) about (c0, T0), §9.1."""
    w = WEIGHT[formulation]
    g = 2 * MU * KD + (basal + dzeta * c0) / 2
    return np.array([[c0 * dzeta / (8 * w * MU) - D * q * q - k_off, c0 * g / (4 * w * MU * T0)],
                     [T0 * dzeta / (8 * w * MU), g / (4 * w * MU) - KD]])


def _measured_rate(dzeta: float, formulation: str) -> tuple[float, float]:
    """The growth rate of the mode on a flat patch 1 × 0.5 (BDF2, Δt = 0.02, to t = 1), seeded
    along the theory's unstable eigenvector; and the theory's rate."""
    from activeshell.io.config import parse_config

    values, vectors = np.linalg.eig(_stability_matrix(dzeta, formulation))
    k = int(np.argmax(values.real))
    dc, dT = 1e-3, 1e-3 * vectors[1, k].real / vectors[0, k].real
    cfg = parse_config({
        "model": {"formulation": formulation},
        "geometry": {"shape": "flat_patch", "size": [1.0, 0.5], "h": 0.1},
        "material": {"initial_thickness": f"{T0}*(1 + {dT / T0}*cos(pi*x))"},
        "activity": {"kind": "uniform", "basal": 1.0}, "volume": {"mode": "none"},
        "regulator": {"initial": f"1 + {dc}*cos(pi*x)", "diffusion": 0.01, "k_on": 1.0,
                      "k_off": 1.0, "overactivity": dzeta},
        "time": {"dt": 0.02, "t_end": 1.0, "scheme": "bdf2",
                 "geometry_update": "linearly_implicit"},
        "output": {"progress": False}})
    return cos_mode_growth_rate(cfg, "regulator"), float(values.real[k])


@pytest.mark.parametrize("formulation", sorted(WEIGHT))
def test_the_uniform_state_loses_stability_at_the_derived_threshold(formulation):
    # The threshold det A = 0 is δζ = 10.128 (rayleighian) and 3.232 (virtual power) for
    # c0 = 1, k_off = 1, D = 0.01, q = π, ζ0 = 1: the thickness the flow gathers lowers it from
    # the 17.58 and 8.79 of a held thickness (A_cc = 0). One unit either side the measured rates
    # are -0.11462 / 0.11541 (theory -0.11460 / 0.11543) and -0.30151 / 0.28900 (-0.30146 /
    # 0.28908): within 3e-4. Asserted: the signs, and 2 % (the bound). (The first-order
    # step misses σ by 7 % at Δt = 0.01 and 3.4 % at 0.005: the thickness coupling A_cT ≈ 60
    # amplifies its error; BDF2 is the scheme for this)
    from scipy.optimize import brentq

    threshold = brentq(lambda x: np.linalg.det(_stability_matrix(x, formulation)), 0.1, 30.0)
    assert threshold == pytest.approx({"rayleighian": 10.128, "virtual_power": 3.232}[
        formulation], abs=1e-3)
    below, theory_below = _measured_rate(threshold - 1.0, formulation)
    above, theory_above = _measured_rate(threshold + 1.0, formulation)
    assert below < 0 < above
    assert below == pytest.approx(theory_below, rel=0.02)
    assert above == pytest.approx(theory_above, rel=0.02)


# -- the smooth random seed (regulator.noise_degree) ----------------------------------------
def _fibonacci_sphere(n: int) -> np.ndarray:
    """``n`` nearly uniform points on the unit sphere (each carries the area 4π/n)."""
    i = np.arange(n) + 0.5
    z = 1.0 - 2.0 * i / n
    phi = np.pi * (1.0 + np.sqrt(5.0)) * i
    r = np.sqrt(1.0 - z * z)
    return np.column_stack([r * np.cos(phi), r * np.sin(phi), z])


@pytest.mark.parametrize(("axisymmetric", "planes"), [
    (False, ()), (True, ()), (True, ((2, 0.0),)), (False, ((0, 0.0), (1, 0.0), (2, 0.0)))])
def test_the_harmonic_seed_has_mean_zero_rms_one_and_the_cells_symmetries(axisymmetric, planes):
    # exact by construction: no l = 0 term (mean 0), Σa² = 1 over harmonics of unit mean
    # square (RMS 1, Parseval); the quadrature of 2e5 nearly uniform points is good to ~1e-7
    # for a field of degree 10
    from activeshell.geometry.symmetry import CellSymmetry
    from activeshell.model.regulator import harmonic_noise

    symmetry = CellSymmetry(axisymmetric, planes)
    points = _fibonacci_sphere(200_000)
    u = harmonic_noise(points, 10, 7, symmetry)
    assert abs(u.mean()) < 1e-6
    assert np.sqrt(np.mean(u**2)) == pytest.approx(1.0, abs=1e-6)
    for axis, _ in planes:  # even about every mirror plane, to round-off
        image = points.copy()
        image[:, axis] *= -1.0
        assert np.abs(harmonic_noise(image, 10, 7, symmetry) - u).max() < 1e-12
    if axisymmetric:  # unchanged by any rotation about the z axis
        turn = np.random.default_rng(0).uniform(0.0, 2.0 * np.pi, len(points))
        x, y = points[:, 0].copy(), points[:, 1].copy()
        turned = points.copy()
        turned[:, 0], turned[:, 1] = x * np.cos(turn) - y * np.sin(turn), \
            x * np.sin(turn) + y * np.cos(turn)
        assert np.abs(harmonic_noise(turned, 10, 7, symmetry) - u).max() < 1e-12


def test_a_run_seeded_by_harmonics_converges_in_h():
    # the seed is a function of the surface, not of its nodes, so the seeded pattern is the
    # same on every mesh and grows the same: the c profile at t = 2 converges at second order
    # or better in h (a seed drawn node by node does not: its projection on the growing modes
    # changes with every mesh). Fixed steps, so that only h differs.
    from scipy.interpolate import interp1d

    sets = ["geometry.mirror=false", "regulator.initial=1.0", "regulator.noise=0.01",
            "regulator.noise_degree=8", "regulator.seed=3", "time.adaptive=false",
            "time.t_end=2.0", "stop.furrow_stall_rate=default"]
    profiles = {}
    for h in (0.04, 0.02, 0.01):
        sim = Simulation(load_config(RING, [*sets, f"geometry.h={h}"]))
        state = sim.initial_state()
        while state.time < 2.0 - 1e-9:
            state, record = sim.stepper.step(state)
            assert record.stop is None
        r, z = state.mesh.nodes.T
        s = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(r), np.diff(z)))])
        profiles[h] = interp1d(s / s[-1], state.regulator - 1.0, kind="cubic")
    grid = np.linspace(0.0, 1.0, 401)
    ref = profiles[0.01](grid)
    assert np.abs(ref).max() > 0.02  # the seed (RMS 0.01) has grown
    e_coarse = np.abs(profiles[0.04](grid) - ref).max()
    e_fine = np.abs(profiles[0.02](grid) - ref).max()
    assert e_fine < 1e-3 * np.abs(ref).max()
    assert e_coarse / e_fine > 4.0, (e_coarse, e_fine)
