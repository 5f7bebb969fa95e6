"""`activity.kind = "formula"`: ζ(x, y, z, t) from a formula, on both kinds of cell."""

import tomllib
from pathlib import Path

import numpy as np
import pytest

import activeshell as ash
from activeshell.errors import ParameterError
from activeshell.geometry.meridian import ellipse_meridian
from activeshell.io.config import ConfigError, apply_override, parse_config
from activeshell.simulation import Simulation
from activeshell.solver.discretisation.meridian import AxisymmetricSolver
from activeshell.solver.solve.request import SolveRequest

BAND = dict(basal=1.0, overactivity=20.0, width=0.15, axis=(0.0, 0.0, 1.0))
#: the band of eq:cytokinesis_activity_signal written as a formula
BAND_FORMULA = "1 + 19*exp(-0.5*(z/0.15)**2)"
#: the same band switched on over a time of 0.5
RISING_BAND = "1 + 19*(1 - exp(-2*t))*exp(-0.5*(z/0.15)**2)"


@pytest.mark.parametrize("kind", ["triangulated", "axisymmetric"])
def test_a_formula_of_the_band_solves_as_the_band(kind):
    # the same ζ at every node, so the same system: equal to round-off (the two evaluate
    # exp(-s²/2w²) by different operation orders, ~1e-15 apart)
    band = ash.make_activity("gaussian_band", **BAND)
    formula = ash.make_activity("formula", formula=BAND_FORMULA)
    if kind == "axisymmetric":
        surface = ellipse_meridian(1.0, 1.0, 40, True)
        solver = AxisymmetricSolver()
    else:
        surface = ash.eighth_sphere(h=0.15)
        solver = ash.ShellSolver()
    a = solver.solve(SolveRequest(surface, 0.02, band, 0.0))
    b = solver.solve(SolveRequest(surface, 0.02, formula, 0.0))
    assert np.abs(a.velocity - b.velocity).max() < 1e-12 * np.abs(a.velocity).max()
    assert b.pressure == pytest.approx(a.pressure, rel=1e-12)


def test_the_formula_is_taken_at_the_time_and_about_the_centre():
    pattern = ash.make_activity("formula", formula="1 + t*z", center=(0.0, 0.0, 0.5))
    x = np.array([[0.0, 0.0, 0.5], [0.0, 0.0, 1.5]])
    assert pattern(x).tolist() == [1.0, 1.0]             # t = 0 unless told
    assert pattern.at(2.0)(x).tolist() == [1.0, 3.0]
    assert pattern.time_dependent and pattern.at(2.0).time == 2.0
    still = ash.make_activity("formula", formula="2 + x**2")
    assert not still.time_dependent and still.at(5.0) is still


def _config(tmp_path, shape: str, formula: str, extra: tuple[str, ...] = ()):
    """The axisymmetric cytokinesis example with its band replaced by ``formula``."""
    data = tomllib.loads(Path("examples/cytokinesis_axisymmetric.toml").read_text())
    data["activity"] = {"kind": "formula", "formula": formula}
    if shape != "axisymmetric":
        data["geometry"] = {"radius": 1.0, "h": 0.2}
    for item in (f'geometry.shape="{shape}"', "time.t_end=0.2", *extra):
        apply_override(data, item)
    return parse_config(data)


def test_runs_record_the_activity_of_each_frames_time(tmp_path):
    # the switched-on band: the field written at time t is ζ(t) (its peak 1 + 19(1 - e^{-2t}))
    from activeshell.io.results import read_run

    config = _config(tmp_path, "axisymmetric", RISING_BAND, ("output.fields_every=2",))
    Simulation(config).run(tmp_path / "run", ())
    run = read_run(tmp_path / "run")
    for frame in run.frames[1:]:
        peak = float(np.max(frame.node["activity"]))
        assert peak == pytest.approx(1 + 19 * (1 - np.exp(-2 * frame.time)), rel=1e-9)


@pytest.mark.parametrize(("shape", "formula", "message"), [
    ("axisymmetric", "1 + x", "symmetric about the z axis"),
    ("axisymmetric", "1 + 20*exp(-((z - 0.3*t*y)/0.15)**2)", "t = 0.2"),
    ("eighth_sphere", "1 + t*x", "not symmetric about the mirror plane x = 0"),
    ("eighth_sphere", "1 + y", "not symmetric about the mirror plane y = 0"),
])
def test_a_pattern_the_cell_cannot_carry_is_refused(tmp_path, shape, formula, message):
    # "1 + t*x" and the tilting band are symmetric at t = 0 only: the check samples times
    with pytest.raises(ParameterError, match=message):
        Simulation(_config(tmp_path, shape, formula)).initial_state()


@pytest.mark.parametrize(("formula", "message"), [
    ("1 + w", "name 'w' is not allowed"),
    ("1 + __import__('os')", "function"),
    ("1 +", "does not parse"),
])
def test_a_bad_formula_is_one_line_at_load_time(tmp_path, formula, message):
    with pytest.raises(ConfigError, match=message) as err:
        _config(tmp_path, "axisymmetric", formula)
    header, *lines = str(err.value).strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("activity.formula: ")


def test_a_formula_that_is_not_finite_on_the_cell_is_refused(tmp_path):
    with pytest.raises(ParameterError, match="not finite"):
        Simulation(_config(tmp_path, "eighth_sphere", "1/(z - z)")).initial_state()


def _furrow_curve(config) -> np.ndarray:
    rows = []
    Simulation(config).run(None, (lambda record, row: rows.append(
        (row["time"], row["furrow_radius"])),), progress=False)
    return np.array(rows)


def test_a_switched_on_band_closes_alike_on_the_meridian_and_the_eighth_sphere(tmp_path):
    # the same axisymmetric formula on two independent discretisations (BDF2 at Δt = 0.04,
    # to t = 1.5, r falls to 0.81): the eighth sphere at h = 0.1 follows the meridian at
    # h = 0.016 to 2.7e-4 of r (8.9e-5 at h = 0.07). The bound is 1 %; asserted 1e-3
    axi = _furrow_curve(_config(tmp_path, "axisymmetric", RISING_BAND, ("time.t_end=1.5",
                                                                          "geometry.h=0.016")))
    eighth = _furrow_curve(_config(tmp_path, "eighth_sphere", RISING_BAND,
                                   ("time.t_end=1.5", "geometry.h=0.1")))
    r_axi = np.interp(eighth[:, 0], axi[:, 0], axi[:, 1])
    assert eighth[-1, 1] < 0.82
    assert np.abs(eighth[:, 1] - r_axi).max() < 1e-3 * r_axi.min()


def test_only_the_times_of_the_run_are_sampled(tmp_path):
    # the checks sample t in [0, t_end]: a formula that holds until the end is accepted
    config = _config(tmp_path, "eighth_sphere", "1 + 0.5*sqrt(0.3 - t)")   # t_end = 0.2
    Simulation(config).initial_state()


@pytest.mark.parametrize(("scheme", "lead"), [("euler", 0), ("bdf2", 1)])
def test_each_scheme_takes_the_activity_at_the_time_its_solve_stands(tmp_path, scheme, lead):
    # a still sphere at its steady thickness under ζ(t) = 1 + 10 t: its pressure follows ζ of
    # the solve's time alone. Euler solves at t_n; BDF2 (after its first, extrapolated step) at
    # t_{n+1}, so its row n has the pressure the uniform state has at t_{n+1}
    steady = 0.08 / (4.0 - 0.08)

    def pressures(scheme):
        config = _config(tmp_path, "axisymmetric", "1 + 10*t", (
            f"material.initial_thickness={steady!r}", f'time.scheme="{scheme}"',
            "time.adaptive=false", "time.dt=0.05", "time.t_end=0.4", "geometry.h=0.05"))
        rows = []
        Simulation(config).run(None, (lambda record, row: rows.append(row),), progress=False)
        return {round(r["time"], 9): r["pressure"] for r in rows}

    at_start = pressures("extrapolated")  # its rows are its solves at t_n
    got = pressures(scheme)
    times = sorted(got)[1:-1]  # after the first step, before the final instantaneous solve
    for t in times:
        # the meridian's sphere is still to discretisation error: the pressures agree to
        # 1e-6 (measured) at the right time, and differ by 10-27 % one step off
        assert got[t] == pytest.approx(at_start[round(t + lead * 0.05, 9)], rel=1e-4)
    assert at_start[times[1]] > 1.05 * at_start[times[0]]  # the pressure does follow ζ(t)
