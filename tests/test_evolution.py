"""Time evolution: the hypo-osmotic shock against eq:ode_T, volume programs, flat-sheet growth."""

import numpy as np
import pytest
from conftest import cos_mode_growth_rate, sphere_mesh
from scipy.integrate import solve_ivp

from activeshell.io.config import load_config, parse_config
from activeshell.simulation import Simulation

KD, VP = 4.0, 0.08


def _sigmoid(s):
    return 1.0 / (1.0 + np.exp(-s))


def _u_n(t):
    return 0.442 * 5 * np.exp(-5 * (t - 2)) / (1 + np.exp(-5 * (t - 2))) ** 2


#: the hypo-osmotic shock on each kind of cell: the eighth sphere at h = 0.1, and the mirrored
#: meridian at h = 0.05 (the expansion is uniform, so both are spheres at every step and the
#: error against eq:ode_T is the time error of the step; the meridian costs 25× less)
CELLS = {"eighth_sphere": ['geometry.shape="eighth_sphere"', "geometry.h=0.1"],
         "axisymmetric": ['geometry.shape="axisymmetric"', "geometry.mirror=true",
                          "geometry.h=0.05"]}


#: the paper's step (explicit Euler, semi-implicit thickness), which the tests vary from; the
#: example itself ships the BDF2 step at dt = 0.1 (docs/model.md §7.7)
PAPER_STEP = ["time.dt=0.05", 'time.scheme="euler"', 'time.implicit_tension="active"',
              'time.geometry_update="explicit"', 'time.thickness_scheme="semi_implicit"']


def _hypo(overrides, cell="eighth_sphere"):
    sim = Simulation(load_config("examples/hypo_osmotic.toml",
                                 [*CELLS[cell], *PAPER_STEP, "output.progress=false",
                                  *overrides]))
    rows = sim.run(None, progress=False).rows
    t = np.array([r["time"] for r in rows])
    V = np.array([r["volume"] for r in rows])
    T = np.array([r["thickness_mean"] for r in rows])
    R, ode = _radius_and_ode((3 * V[0] / (4 * np.pi)) ** (1 / 3))
    return rows, t, V, T, R, ode


def _radius_and_ode(R0):
    """R(t) of the hypo-osmotic shock from R0, and eq:ode_T solved along it."""
    # for a sphere the mean normal velocity is dR/dt, so R(t) is known in closed form
    R = lambda s: R0 + 0.442 * (_sigmoid(5 * (s - 2)) - _sigmoid(-10))  # noqa: E731
    ode = solve_ivp(lambda s, y: [-y[0] * (2 * _u_n(s) / R(s) + KD - VP / y[0] - VP / R(s))],
                    (0, 5), [0.0204], rtol=1e-11, atol=1e-14, dense_output=True)
    return R, ode


#: the long 3D runs (250 steps each) are slow: the meridian asserts the same in the default suite
CELL_DT_SCHEME = [pytest.param("eighth_sphere", 0.02, "semi_implicit", marks=pytest.mark.slow),
                  ("eighth_sphere", 0.05, "exponential"),
                  ("axisymmetric", 0.02, "semi_implicit"), ("axisymmetric", 0.05, "exponential")]


@pytest.mark.parametrize("formulation,update", [("rayleighian", "explicit"),
                                                ("virtual_power", "explicit"),
                                                ("rayleighian", "linearly_implicit")])
@pytest.mark.parametrize("cell,dt,scheme", CELL_DT_SCHEME)
def test_hypo_osmotic_shock_follows_the_thickness_ode(cell, dt, scheme, formulation, update):
    # The error is the time discretisation of the thickness update: the same scheme applied to
    # the scalar ODE predicts 0.22 % (semi-implicit, dt = 0.02) and 0.16 % (exponential,
    # dt = 0.05); with the paper's semi-implicit scheme at the example's dt = 0.05 it is 0.55 %.
    # The expansion is imposed by the volume program, so eq:ode_T holds in both formulations
    # and under both geometry updates (the implicit tension term changes the pressure of a
    # uniform expansion, not its velocity)
    rows, t, V, T, R, ode = _hypo([f"time.dt={dt}", f'time.thickness_scheme="{scheme}"',
                                   f'model.formulation="{formulation}"',
                                   f'time.geometry_update="{update}"'], cell)
    err_T = np.abs(T / ode.sol(t)[0] - 1).max()
    err_V = np.abs(V / (4 / 3 * np.pi * R(t) ** 3) - 1).max()
    spread = max(r["radius_spread"] for r in rows)
    assert t[-1] == pytest.approx(5.0)
    assert err_T < 5e-3, f"thickness error {err_T:.2e}"
    assert err_V < 1e-3, f"volume error {err_V:.2e}"
    assert spread < 1e-3, f"radius spread {spread:.2e}"
    assert V[-1] / V[0] == pytest.approx((1.442) ** 3, rel=2e-3)  # the cell swells 3×


@pytest.mark.parametrize("cell", CELLS)
def test_conservative_thickness_update_is_within_the_hypo_target(cell):
    # T dA is carried with the surface exactly (J from the two surfaces of each kind of cell),
    # so only the polymerisation term's H is held at H_n over a step. Measured max errors
    # against eq:ode_T on the eighth sphere at h = 0.1: 1.66e-3, 4.77e-4, 1.51e-4, 5.4e-5 for
    # dt = 0.1, 0.05, 0.025, 0.0125 (observed order 1.8, 1.7, 1.5: better than first order,
    # not second); on the meridian 4.73e-4 and 1.47e-4 at dt = 0.05 and 0.025. The 0.05 %
    # target at the example's dt = 0.05 holds (the exponential scheme gives 0.16 % there),
    # and halving dt divides the error by more than 2.5 (the 3D run halves from dt = 0.1)
    errors = []
    for dt in (0.1, 0.05) if cell == "eighth_sphere" else (0.05, 0.025):
        rows, t, V, T, R, ode = _hypo([f"time.dt={dt}", 'time.thickness_scheme="conservative"'],
                                      cell)
        errors.append(np.abs(T / ode.sol(t)[0] - 1).max())
    at_example_dt = errors[1] if cell == "eighth_sphere" else errors[0]
    assert at_example_dt < 5e-4, f"thickness error {at_example_dt:.2e} at dt = 0.05"
    assert errors[1] < 0.4 * errors[0], f"errors {errors}: no better than first order"


@pytest.mark.parametrize("cell", [pytest.param("eighth_sphere", marks=pytest.mark.slow),
                                  "axisymmetric"])
@pytest.mark.parametrize("formulation,update", [("rayleighian", "linearly_implicit"),
                                                ("virtual_power", "explicit")])
def test_extrapolated_scheme_is_second_order_on_the_hypo_osmotic_shock(formulation, update,
                                                                        cell):
    # time.scheme = "extrapolated": 2 × (two half steps) − (one step). The volume program fixes
    # the sphere's radius exactly, so the error against eq:ode_T is the time error of the
    # coupled thickness update alone. Measured to t = 5 (exponential thickness, eighth sphere
    # at h = 0.1): 1.42e-4 and 3.52e-5 at dt = 0.05 and 0.025, order 2.01 (the first-order
    # scheme: 1.6e-3 at dt = 0.05); on the meridian to t = 3: 1.46e-4 and 3.88e-5, order 1.91.
    # To t = 3, which holds the largest error, the target of 0.05 % at the example's
    # dt = 0.05 and an observed order within 0.3 of 2 are asserted (the 3D runs, 540 solves,
    # are slow; the stepper's extrapolation is the same code on both kinds of cell)
    errors = _hypo_errors_to_t3(['time.scheme="extrapolated"',
                                 'time.thickness_scheme="exponential"',
                                 f'model.formulation="{formulation}"',
                                 f'time.geometry_update="{update}"'], cell, volume_bound=1e-6)
    order = np.log2(errors[0] / errors[1])
    assert errors[0] < 5e-4, f"thickness error {errors[0]:.2e}"
    assert abs(order - 2.0) < 0.3, f"errors {errors}: observed order {order:.2f}"


def _hypo_errors_to_t3(sets, cell, volume_bound):
    """The largest thickness errors against eq:ode_T to t = 3 at dt = 0.05 and 0.025, each
    run's volume checked against R(t) to ``volume_bound``."""
    errors = []
    for dt in (0.05, 0.025):
        rows, t, V, T, R, ode = _hypo([f"time.dt={dt}", "time.t_end=3.0", *sets], cell)
        errors.append(np.abs(T / ode.sol(t)[0] - 1).max())
        err_V = np.abs(V / (4 / 3 * np.pi * R(t) ** 3) - 1).max()
        assert err_V < volume_bound, f"volume error {err_V:.2e}"
    return errors


@pytest.mark.parametrize("cell", [pytest.param("eighth_sphere", marks=pytest.mark.slow),
                                  "axisymmetric"])
@pytest.mark.parametrize("formulation", ["rayleighian", "virtual_power"])
def test_bdf2_scheme_is_second_order_on_the_hypo_osmotic_shock(formulation, cell):
    # time.scheme = "bdf2": one solve per step, on the surface extrapolated from the last two
    # steps. Against eq:ode_T to t = 3 on the meridian: 8.69e-4 and 2.23e-4 at dt = 0.05 and
    # 0.025, order 1.96, both formulations (the extrapolated scheme: 1.46e-4 at 0.05 for three
    # solves a step; to t = 5, 3.29e-3 / 8.69e-4 / 2.23e-4 / 5.79e-5 from dt = 0.1, ratios
    # 3.8-3.9). The volume is the programmed one to round-off: the pressure is chosen for the
    # step's end surface. Asserted: 1e-3 at dt = 0.05 and an order within 0.3 of 2
    errors = _hypo_errors_to_t3(['time.scheme="bdf2"', 'time.geometry_update="linearly_implicit"',
                                 f'model.formulation="{formulation}"'], cell, volume_bound=1e-9)
    order = np.log2(errors[0] / errors[1])
    assert errors[0] < 1e-3, f"thickness error {errors[0]:.2e}"
    assert abs(order - 2.0) < 0.3, f"errors {errors}: observed order {order:.2f}"


def _conservative_bdf2_on_the_ode(dt, t_end=3.0):
    """The largest error against eq:ode_T of the conservative two-step thickness form applied
    to the sphere's own ODE: J = (R(t)/R_n)² exact at the three surfaces and quadratic between,
    H = -1/R from the surfaces BDF2 solves on (extrapolated from the last two radii), halved
    between two steps; what the solver should give when its geometry is exact."""
    R, ode = _radius_and_ode(1.0)
    phi = lambda z: (np.expm1(z) / z, (np.expm1(z) - z) / z**2,  # noqa: E731
                     (np.expm1(z) - z - z * z / 2) / z**3)
    T, errors, H_prev = 0.0204, [], -1 / R(0.0)
    for n, t in enumerate(np.arange(0.0, t_end - 1e-9, dt)):
        J_next, J_prev = (R(t + dt) / R(t)) ** 2, (R(t - dt) / R(t)) ** 2
        c2 = ((J_next - 1) + (J_prev - 1)) / (2 * dt * dt) if n else 0.0
        c1 = (J_next - 1) / dt - c2 * dt
        H = -1 / (2 * R(t) - R(t - dt)) if n else H_prev
        z = -(KD + VP * (H + H_prev) / 2) * dt
        p1, p2, p3 = phi(z)
        T = (T * np.exp(z) + VP * dt * (p1 + c1 * dt * p2 + 2 * c2 * dt * dt * p3)) / J_next
        H_prev = H if n else -1 / R(dt)  # the start (an extrapolated step) keeps H about t_1
        errors.append(abs(T / ode.sol(t + dt)[0] - 1))
    return max(errors)


def test_the_conservative_two_step_form_integrates_its_quadratic_exactly_at_unequal_steps():
    # the quadratic J(t) through J_{n-1}, 1 and J_{n+1} at steps Δt_{n-1} ≠ Δt, and
    # Θ' = -μΘ + v_p J(t) integrated exactly along it (φ1-φ3, across the series switch of φ3
    # at |z| = 0.01), against adaptive quadrature: both to round-off
    from scipy.integrate import quad

    from activeshell.solver.thickness import cortex_after_step, quadratic_in_step

    dt, dt_prev, vp, T = 0.1, 0.07, 0.08, 0.02
    J_prev, J_next = np.array([0.97]), np.array([1.05])
    j1, j2 = quadratic_in_step(J_prev, J_next, dt_prev, dt)
    J = lambda s: 1 + j1[0] * s / dt + j2[0] * (s / dt) ** 2  # noqa: E731
    assert J(dt) == pytest.approx(J_next[0], abs=1e-15)
    assert J(-dt_prev) == pytest.approx(J_prev[0], abs=1e-15)
    for mu in (4.0, 0.2, 0.099, 0.05, 1e-6, -3.0):
        z = np.array([-mu * dt])
        exact = T * np.exp(-mu * dt) + vp * quad(lambda s, m=mu: np.exp(-m * (dt - s)) * J(s),
                                                 0, dt, epsabs=1e-15, epsrel=1e-13)[0]
        got = cortex_after_step(np.array([T]), z, vp * dt, j1, j2)[0]
        assert got == pytest.approx(exact, rel=1e-12), mu


@pytest.mark.parametrize("cell", [pytest.param("eighth_sphere", marks=pytest.mark.slow),
                                  "axisymmetric"])
@pytest.mark.parametrize("formulation", ["rayleighian", "virtual_power"])
def test_bdf2_with_the_conservative_thickness_meets_the_ode_at_dt_0_1(formulation, cell):
    # time.scheme = "bdf2" with thickness_scheme = "conservative": T dA carried with the three
    # surfaces of the two-step scheme (J quadratic in time through them, H halfway), one solve
    # per step. The volume program fixes the sphere, so the error against eq:ode_T is the
    # thickness form's alone, and the same form applied to the sphere's ODE predicts it:
    # 2.54e-4 and 4.80e-5 at dt = 0.1 and 0.05. Measured to t = 5: 2.543e-4 / 4.80e-5 (eighth
    # sphere, h = 0.1), 2.507e-4 / 4.43e-5 (meridian, h = 0.05; 6.6e-6 at 0.025), in both
    # formulations; the semi-implicit two-step form: 3.29e-3 / 8.69e-4. Asserted: the
    # issue's 0.05 % at dt = 0.1, the prediction to 1e-5 (what remains is the mesh's own
    # error, the same at both steps: 3.5e-6 on the meridian, under 1e-6 on the eighth
    # sphere), and an order above 2 (2.4-2.5 measured: the geometry adds no error here)
    errors = []
    for dt in (0.1, 0.05):
        rows, t, V, T, R, ode = _hypo([f"time.dt={dt}", "time.t_end=3.0", 'time.scheme="bdf2"',
                                       'time.geometry_update="linearly_implicit"',
                                       'time.implicit_tension="total"',
                                       'time.thickness_scheme="conservative"',
                                       f'model.formulation="{formulation}"'], cell)
        errors.append(np.abs(T / ode.sol(t)[0] - 1).max())
        assert np.abs(V / (4 / 3 * np.pi * R(t) ** 3) - 1).max() < 1e-9
        predicted = _conservative_bdf2_on_the_ode(dt)
        assert abs(errors[-1] - predicted) < 1e-5, f"dt = {dt}: predicted {predicted:.3e}"
    assert errors[0] < 5e-4, f"thickness error {errors[0]:.2e} at dt = 0.1"
    assert np.log2(errors[0] / errors[1]) > 2.0, f"errors {errors}"


def test_step_doubling_holds_the_tolerance_and_records_rejected_steps():
    # hypo-osmotic shock from Δt = 0.2 with error control by step doubling. Each accepted
    # step's estimate is at most the tolerance; rejected attempts are counted in the row. For
    # first-order steps the local error is O(Δt²), so Δt ∝ √tol and the global error ∝ √tol:
    # measured 1.63e-3 (29 steps, 4 rejected) and 5.4e-4 (50 steps, 10 rejected) for
    # tol = 1e-3 and 1e-4, a ratio of 3.0 against √10 = 3.16
    results = {}
    for tol in (1e-3, 1e-4):
        rows, t, V, T, R, ode = _hypo(["time.dt=0.2", f"time.tolerance={tol}",
                                       'time.thickness_scheme="exponential"'])
        assert t[-1] == pytest.approx(5.0)
        assert max(r["error_estimate"] for r in rows) <= 1.0
        results[tol] = (np.abs(T / ode.sol(t)[0] - 1).max(),
                        sum(r["rejected_steps"] for r in rows), len(rows))
    (coarse, rejected, n_coarse), (fine, _, n_fine) = results[1e-3], results[1e-4]
    assert 2.0 < coarse / fine < 4.5, f"errors {coarse:.2e}, {fine:.2e}"
    assert rejected > 0 and n_fine > n_coarse


@pytest.mark.parametrize("scheme", ["euler", "extrapolated", "bdf2"])
@pytest.mark.parametrize("mode,formula,expected", [
    ("conserved", None, lambda t, V0: V0),
    ("rate", "0.3*cos(t)", lambda t, V0: V0 + 0.3 * np.sin(t)),
    ("target", "4.18879*(1 + 0.1*t)", lambda t, V0: 4.18879 * (1 + 0.1 * t)),
])
def test_volume_programs_are_followed_exactly(mode, formula, expected, scheme):
    data = {"geometry": {"shape": "eighth_sphere", "h": 0.2},
            "activity": {"kind": "gaussian_band", "axis": [0, 0, 1], "overactivity": 5.0},
            "volume": {"mode": mode} | ({"formula": formula} if formula else {}),
            "time": {"dt": 0.05, "t_end": 0.5, "scheme": scheme}, "output": {"progress": False}}
    if scheme == "bdf2":  # the two-step scheme needs the linearly implicit update
        data["time"]["geometry_update"] = "linearly_implicit"
    rows = Simulation(parse_config(data)).run(None, progress=False).rows
    V0 = rows[0]["volume"]
    assert [r["step"] for r in rows] == list(range(len(rows)))  # one row per accepted step
    assert rows[-1]["time"] == 0.5
    for r in rows[1:]:
        # exact: the pressure is chosen so that the moved P2 surface encloses the target (the
        # extrapolated surface is dilated back onto it; the BDF2 step's end surface is the
        # one the pressure is chosen for)
        assert r["volume"] == pytest.approx(expected(r["time"], V0), rel=1e-9)


def _growth_rate(zeta: float, diffusion: float = 0.0, formulation: str = "rayleighian",
                 geometry_update: str = "explicit", scheme: str = "euler",
                 dt: float = 0.004) -> float:
    cfg = parse_config({
        "model": {"formulation": formulation},
        "geometry": {"shape": "flat_patch", "size": [1.0, 0.5], "h": 0.1},
        "material": {"initial_thickness": "0.02*(1 + 1e-3*cos(pi*x))",
                     "thickness_diffusion": diffusion},
        "activity": {"kind": "uniform", "basal": zeta}, "volume": {"mode": "none"},
        "time": {"dt": dt, "t_end": 0.4, "geometry_update": geometry_update,
                 "scheme": scheme},
        "output": {"progress": False}})
    return cos_mode_growth_rate(cfg, "thickness")


# flat-sheet growth rate σ(ζ, D) with D ∇²T and q = π (docs/model.md §6): the passive tension
# counts w times (w = 2 rayleighian, 1 virtual power), so σ = (2μk_d + ζ/2)/(4wμ) - k_d - Dq²
FLAT_SHEET = {  # formulation -> (σ(ζ, D), the four ζ straddling the threshold)
    "virtual_power": (lambda z, d=0.0: z / 8 - KD / 2 - d * np.pi**2, (8.0, 12.0, 20.0, 24.0)),
    "rayleighian": (lambda z, d=0.0: z / 16 - 3 * KD / 4 - d * np.pi**2,
                    (24.0, 36.0, 60.0, 72.0)),
}


@pytest.mark.parametrize("formulation", sorted(FLAT_SHEET))
def test_flat_sheet_thickness_instability_threshold(formulation):
    # thresholds ζ = 4μk_d = 16 (virtual power, the paper's footnote) and 12μk_d = 48
    # (rayleighian). Measured errors are 1.4-1.8 % at dt = 0.004 (first order in dt: 3.4-4.3 %
    # at dt = 0.01), so 5 %
    sigma, zetas = FLAT_SHEET[formulation]
    rates = [_growth_rate(z, formulation=formulation) for z in zetas]
    for z, s in zip(zetas, rates, strict=True):
        exact = sigma(z)
        assert s == pytest.approx(exact, rel=0.05), f"ζ = {z}: σ = {s:.4f}, theory {exact}"
    assert rates[1] < 0 < rates[2]


def test_flat_sheet_growth_rate_is_the_same_under_the_linearly_implicit_update():
    # a flow along x alone has no second variation of area (d²(dA) = 2 t11 t22 - 2 t12 t21
    # = 0, docs/model.md §7.4), so the implicit update must measure the same rate, on both
    # sides of the threshold, and the theory within the 5 % of the test above
    sigma, zetas = FLAT_SHEET["rayleighian"]
    for zeta in zetas[1:3]:
        implicit = _growth_rate(zeta, geometry_update="linearly_implicit")
        assert implicit == pytest.approx(_growth_rate(zeta), rel=1e-9)
        assert implicit == pytest.approx(sigma(zeta), rel=0.05)


@pytest.mark.parametrize("formulation", sorted(FLAT_SHEET))
def test_flat_sheet_growth_rate_is_second_order_in_dt_under_the_extrapolated_scheme(formulation):
    # the first-order step misses σ by 1.3-1.9 % at dt = 0.004; the extrapolated one by at most
    # 0.40 % at dt = 0.02 and 0.11 % at dt = 0.01 (measured on all four ζ of both formulations,
    # a ratio of 3.6-4: second order). Asserted: within 1 % at dt = 0.02 on both sides of the
    # threshold, and an error ratio of second order (3 to 5) on the unstable side
    sigma, zetas = FLAT_SHEET[formulation]
    errors = {}
    for zeta in zetas[1:3]:
        rate = _growth_rate(zeta, formulation=formulation, scheme="extrapolated", dt=0.02)
        errors[zeta] = abs(rate / sigma(zeta) - 1)
        assert errors[zeta] < 0.01, f"ζ = {zeta}: σ = {rate:.4f}, theory {sigma(zeta)}"
    zeta = zetas[2]
    fine = abs(_growth_rate(zeta, formulation=formulation, scheme="extrapolated", dt=0.01)
               / sigma(zeta) - 1)
    assert 3.0 < errors[zeta] / fine < 5.0, f"errors {errors[zeta]:.2e}, {fine:.2e}"


@pytest.mark.parametrize("formulation", sorted(FLAT_SHEET))
def test_flat_sheet_growth_rate_is_second_order_in_dt_under_the_bdf2_scheme(formulation):
    # the two-step scheme misses σ by 0.07-0.14 % at dt = 0.02 and by 0.022-0.037 % at
    # dt = 0.01 (all four ζ of both formulations), ratios 3.1-3.8: second order. Asserted:
    # within 1 % at dt = 0.02 on both sides of the threshold, a ratio above 3 on the unstable
    # side (measured 3.8 and 3.6; a first-order scheme gives 2)
    sigma, zetas = FLAT_SHEET[formulation]
    errors = {}
    for zeta in zetas[1:3]:
        rate = _growth_rate(zeta, formulation=formulation, geometry_update="linearly_implicit",
                            scheme="bdf2", dt=0.02)
        errors[zeta] = abs(rate / sigma(zeta) - 1)
        assert errors[zeta] < 0.01, f"ζ = {zeta}: σ = {rate:.4f}, theory {sigma(zeta)}"
    zeta = zetas[2]
    fine = abs(_growth_rate(zeta, formulation=formulation, geometry_update="linearly_implicit",
                            scheme="bdf2", dt=0.01) / sigma(zeta) - 1)
    assert errors[zeta] / fine > 3.0, f"errors {errors[zeta]:.2e}, {fine:.2e}"


@pytest.mark.parametrize("formulation", sorted(FLAT_SHEET))
def test_thickness_diffusion_selects_the_wavelength(formulation):
    # with D ∇²T in eq:thickness, σ(q) = σ(0) - D q² (docs/model.md §7.2); q = π here.
    # Same discretisation error as above (first order in dt, ~1.5 %), so the same 5 % bound
    sigma, zetas = FLAT_SHEET[formulation]
    diffusion = 0.02
    for zeta in zetas[1:3]:
        exact = sigma(zeta, diffusion)
        rate = _growth_rate(zeta, diffusion, formulation)
        assert rate == pytest.approx(exact, rel=0.05), f"ζ = {zeta}: σ = {rate:.4f}, {exact}"
    # D = 0.1 stabilises the unstable ζ at this wavelength (σ(0) = 0.5 or 0.75 < 0.1 π²)
    assert _growth_rate(zetas[2], 0.1, formulation) < 0


def test_mesh_distortion_time_ignores_rigid_motion_and_sees_stretching():
    # a translation never tangles a Lagrangian mesh; a uniform dilation U = s x moves every
    # node pair apart at rate s, so the distortion time is exactly 1/s
    from activeshell.solver.cells import mesh_distortion_time

    mesh = sphere_mesh(0.3)
    assert mesh_distortion_time(mesh, np.tile([0.3, -1.0, 2.0], (mesh.n_nodes, 1))) == np.inf
    assert mesh_distortion_time(mesh, 2.5 * mesh.nodes) == pytest.approx(1 / 2.5, rel=1e-12)


HYPO_LARGE_STEP = ["time.dt=0.1", 'time.geometry_update="linearly_implicit"',
                   'time.scheme="extrapolated"', 'time.thickness_scheme="exponential"']


@pytest.mark.parametrize("formulation", ["rayleighian", "virtual_power"])
@pytest.mark.parametrize("cell", [pytest.param("eighth_sphere", marks=pytest.mark.slow),
                                  "axisymmetric"])
def test_hypo_osmotic_shock_is_stable_at_large_steps_with_the_passive_tension_implicit(
        cell, formulation):
    # Near the peak of the swelling a shape mode is relaxed by the passive (viscous) tension at
    # a rate of ~51, beyond the explicit limit at Δt = 0.1 (docs/model.md §7.4). With only the
    # active tension implicit (here clipped to 0: turnover makes it compressive) the second-order
    # step amplifies round-off (meridian) or a seeded 1e-4 perturbation (3D) to a radius spread
    # of 1e-2 .. 1e-1; with the previous solve's passive tension in the implicit term the
    # sphere stays a sphere (spread 1.5e-7 on the meridian; the seed's own 4.5e-4 in 3D). The
    # thickness then follows eq:ode_T to 5.8e-4 (measured; second order: the same runs at
    # Δt = 0.05 give 1.4e-4), bounded here by 1e-3
    seed = ["geometry.noise=1e-4"] if cell == "eighth_sphere" else []
    sets = [*HYPO_LARGE_STEP, *seed, f'model.formulation="{formulation}"']
    spreads = {}
    for tension in ("active", "total"):
        rows, t, V, T, R, ode = _hypo([*sets, f'time.implicit_tension="{tension}"'], cell)
        spreads[tension] = max(r["radius_spread"] for r in rows)
    err_T = np.abs(T / ode.sol(t)[0] - 1).max()
    floor = 1e-3 if cell == "eighth_sphere" else 1e-5
    assert spreads["total"] < floor, spreads
    assert spreads["active"] > 5 * floor, spreads
    assert err_T < 1e-3, f"thickness error {err_T:.2e}"
