"""The furrow's rate of change, and a run that ends when the furrow has stopped (status
``stalled``): the outcome below the threshold of division."""

import numpy as np
import pytest
from conftest import EXPLICIT_ADAPTIVE

import activeshell as ash
from activeshell.enums import RunStatus, StopReason

AXI_CYTO = "examples/cytokinesis_axisymmetric.toml"
DIVISION = "examples/cytokinesis_division_axisymmetric.toml"
RING = "examples/self_organised_ring_axisymmetric.toml"


def _rows(config: str, sets: list[str]):
    sim = ash.Simulation.from_file(config, [*sets, "output.progress=false"])
    return sim.run(None, progress=False)


def _forward_gap(config: str, sets: list[str]) -> float:
    """Largest relative gap between the recorded furrow rate and the forward difference of
    the recorded radii, on a run without remeshing."""
    rows = _rows(config, [*EXPLICIT_ADAPTIVE, *sets, "remeshing.every=0"]).rows
    t = np.array([r["time"] for r in rows])
    radius = np.array([r["furrow_radius"] for r in rows])
    rate = np.array([r["furrow_rate"] for r in rows])
    assert np.abs(rate).min() > 0.05
    return float(np.abs((radius[1:] - radius[:-1]) / (t[1:] - t[:-1]) / rate[:-1] - 1).max())


# The recorded rate is dr/dt at the start of a step, from its solved velocity. The explicit
# geometry update moves the nodes by Δt U, and the furrow radius is linear in the nodes here
# (the section is the mirror plane, or a vertex on the equator of a symmetric cell), so the
# forward difference of the recorded radii equals the rate up to the rate's own one-sided
# difference round-off (measured 5e-10 mirrored, 8e-10 whole, 5e-9 on the eighth sphere).
@pytest.mark.parametrize("mirror", ["true", "false"])
def test_furrow_rate_is_the_derivative_of_the_furrow_radius_axisymmetric(mirror):
    assert _forward_gap(AXI_CYTO, [f"geometry.mirror={mirror}", "time.t_end=0.3"]) < 1e-7


def test_furrow_rate_is_the_derivative_of_the_furrow_radius_3d():
    assert _forward_gap("examples/cytokinesis_eighth.toml",
                        ["geometry.h=0.12", "time.t_end=0.1", "output.fields_every=0"]) < 1e-7


def test_a_weak_band_stalls_at_a_steady_open_furrow():
    # δζ = 5 under the neck model stops constricting near r ≈ 0.9; with the stall rate 2e-3
    # the run ends there, status stalled. The furrow is steady: its rate is below the bound,
    # and it had been slowing for the last time unit (a stall, not a pause)
    summary = _rows(DIVISION, ["geometry.mirror=true", "geometry.h=0.032",
                               "activity.overactivity=5", "stop.furrow_stall_rate=2e-3"])
    assert summary.stop_reason is StopReason.FURROW_STALLED
    assert summary.stop_reason.status is RunStatus.STALLED
    rows = summary.rows
    last = rows[-1]
    assert abs(last["furrow_rate"]) < 2e-3
    assert 0.06 < last["furrow_radius"] < 1.0
    t = np.array([r["time"] for r in rows])
    speed = np.abs([r["furrow_rate"] for r in rows])
    late = t > t[-1] - 1.0
    assert np.all(np.diff(speed[late]) <= 1e-12)


def test_a_stall_rate_that_is_not_positive_is_refused():
    from activeshell.io.config import ConfigError

    with pytest.raises(ConfigError, match="furrow_stall_rate"):
        ash.Simulation.from_file(DIVISION, ["stop.furrow_stall_rate=0"])


def test_a_furrow_at_rest_is_not_stalled_before_the_stall_rule_applies():
    # a uniform cell with a regulator seeded at noise level: the furrow starts at rest
    # (|dr/dt| ~ 1e-5), so the stall rule alone ends the run at its first step; from
    # stop.furrow_stall_after on it applies, and not before
    sets = ["geometry.h=0.032", "regulator.initial=1.0", "regulator.noise=1e-4",
            "regulator.noise_degree=6", "stop.furrow_stall_rate=1e-4", "time.t_end=3"]
    at_once = _rows(RING, sets)
    assert at_once.stop_reason is StopReason.FURROW_STALLED and at_once.steps == 0
    later = _rows(RING, [*sets, "stop.furrow_stall_after=1.5"])
    assert later.stop_reason is StopReason.FURROW_STALLED
    assert 1.5 <= later.rows[-1]["time"] < 1.5 + 0.05
    off = _rows(RING, [*sets, "stop.furrow_stall_rate=default"])  # the rule switched off
    assert off.stop_reason is StopReason.T_END


def test_a_step_that_falls_to_dt_min_ends_the_run_with_its_reason():
    # the CFL bound asks for a step far below dt_min: the run stops at once with the reason,
    # rather than going on at a step its own limits reject
    summary = _rows(AXI_CYTO, ["geometry.h=0.04", "time.cfl=1e-9", "time.dt_min=1e-3"])
    assert summary.stop_reason is StopReason.STEP_AT_MINIMUM
    assert summary.stop_reason.status is RunStatus.STEP_AT_MINIMUM
    assert summary.steps == 1


@pytest.mark.slow
def test_the_threshold_of_division_lies_between_a_stalled_and_a_dividing_band():
    # the neck model's threshold (k_b = 1e-4 alone, docs/paper.md §3.1), from the bisection's
    # runs of the division example with a stall rate of 1e-5: δζ = 17 + 4/9 settles at
    # r = 0.5410 (measured, t = 142.7) and 17 + 5/9 divides at t = 167.1 after crawling through
    # the saddle-node bottleneck near r ≈ 0.52. Bounds: the outcomes, the stalled radius to 1 %,
    # the division time to 2 % (near the threshold t_div ~ (δζ - δζ_c)^(-1/2), so 2 % of
    # t_div here is a shift of δζ_c by about 0.003)
    outcomes = {}
    for delta in (17 + 4 / 9, 17 + 5 / 9):
        outcomes[delta] = _rows(DIVISION, [f"activity.overactivity={delta}", "time.t_end=400",
                                           "stop.furrow_stall_rate=1e-5"])
    below, above = outcomes[17 + 4 / 9], outcomes[17 + 5 / 9]
    assert below.stop_reason is StopReason.FURROW_STALLED
    assert below.rows[-1]["furrow_radius"] == pytest.approx(0.5410, rel=0.01)
    assert above.stop_reason is StopReason.FURROW_CLOSED
    assert above.time == pytest.approx(167.1, rel=0.02)
