"""Sweeps on a two-worker local Dask cluster: table, plot, failed runs as rows, bisection."""

import math

import pytest
from matplotlib import colormaps
from pictures import near, pixels, shapes

from activeshell.cli import main
from activeshell.io.sweep_table import read_table
from activeshell.sweep import bisect

# a tiny division-like setting: "division completes" = furrow radius below 0.95 by t = 0.2.
# These tests check the sweep engine (table, outcomes, bisection), not the physics; their
# thresholds were set on the virtual-power balance, whose furrow ingresses about twice as fast
TINY = """
[model]
formulation = "virtual_power"
[geometry]
shape = "eighth_sphere"
h = 0.2
[material]
initial_thickness = 0.02
[activity]
kind = "gaussian_band"
basal = 1.0
overactivity = 20.0
width = 0.15
axis = [0.0, 0.0, 1.0]
[time]
dt = 0.02
t_end = 0.2
[output]
fields_every = 0
checkpoint_every = 0
[stop]
furrow_radius_below = 0.95
"""


@pytest.fixture
def tiny(tmp_path):
    path = tmp_path / "tiny.toml"
    path.write_text(TINY)
    return path


def test_sweep_table_plot_and_failed_row(tiny, tmp_path):
    out = tmp_path / "sweep"
    assert main(["sweep", str(tiny), "--param", "activity.overactivity=2,5,10,15,20,25",
                 "--out", str(out)]) == 0
    rows = read_table(out / "sweep.csv")
    assert len(rows) == 6
    # one marker per run and outcome, and one in the legend: open at t_end (matplotlib's first
    # colour, C0) twice, division completed (C1) four times
    picture = pixels(out / "bifurcation.png")
    assert (shapes(near(picture, "C0")), shapes(near(picture, "C1"))) == (3, 5)
    radius = [float(r["final_furrow_radius"]) for r in rows]
    divided = [r["divided"] == "true" for r in rows]
    assert divided == [False, False, True, True, True, True]
    assert [r["outcome"] for r in rows] == ["open_at_t_end"] * 2 + ["divided"] * 4
    # no division: the furrow stays open, more so for weaker over-activity
    assert radius[0] > radius[1] > 0.95
    assert all(0.9 < r < 0.95 for r in radius[2:])
    assert all(math.isnan(float(r["division_time"])) for r in rows[:2])
    assert float(rows[-1]["division_time"]) < float(rows[2]["division_time"])


def test_sweep_checks_every_variant_before_it_starts(tiny, tmp_path, capsys):
    # a bad value or a misspelled key stops the sweep before Dask starts, naming the variant
    bad = tmp_path / "bad"
    assert main(["sweep", str(tiny), "--param", "activity.width=0.15,-1", "--out",
                 str(bad)]) == 2
    err = capsys.readouterr().err
    assert "variant run_001 (activity.width=-1)" in err and "activity.width" in err
    assert main(["sweep", str(tiny), "--param", "activity.overactivty=2,5", "--out",
                 str(bad)]) == 2
    assert "activity.overactivty: unknown key" in capsys.readouterr().err
    assert main(["sweep", str(tiny), "--param", "activity.overactivity=2,5", "--set",
                 "time.dtt=0.1", "--out", str(bad)]) == 2
    assert "with --set time.dtt=0.1" in capsys.readouterr().err
    assert not bad.exists()


def test_sweep_exits_non_zero_and_says_why_when_runs_fail(tiny, tmp_path, capsys):
    # the volume formula turns non-finite at t = 0.1: every run fails at run time
    out = tmp_path / "failing"
    code = main(["sweep", str(tiny), "--param", "activity.overactivity=2,5", "--out", str(out),
                 "--set", 'volume.mode="rate"', "--set", 'volume.formula="log(0.1 - t)"'])
    assert code == 1
    captured = capsys.readouterr()
    assert "2 of 2 runs failed" in captured.err and "is not finite at t = " in captured.err
    assert "run_000 (activity.overactivity = 2): FAILED" in captured.out + captured.err
    rows = read_table(out / "sweep.csv")
    assert all(r["error"].startswith("ParameterError") for r in rows)
    # the failed members are drawn (red crosses), not left off an empty figure
    assert main(["plot", str(out), "--out", str(tmp_path / "failed.png")]) == 0
    picture = pixels(tmp_path / "failed.png")
    assert shapes(near(picture, "r", tolerance=60)) == 3   # two crosses and the legend's
    assert shapes(near(picture, "C0")) == 0                  # no successful run to draw


def test_bisection_finds_the_threshold(tiny, tmp_path, capsys):
    out = tmp_path / "bisect"
    low, high, returned = bisect(tiny, "activity.overactivity=2:20", out, tol=0.5)
    assert high - low <= 0.5
    rows = read_table(out / "sweep.csv")
    assert len(rows) == len(returned)
    below = [float(r["activity.overactivity"]) for r in rows if r["divided"] == "false"]
    above = [float(r["activity.overactivity"]) for r in rows if r["divided"] == "true"]
    assert max(below) == pytest.approx(low) and min(above) == pytest.approx(high)
    assert len(rows) <= 12
    # the bracket is kept in a file of its own
    import json

    bracket = json.loads((out / "bracket.json").read_text())
    assert (bracket["low"], bracket["high"]) == (low, high)
    assert bracket["key"] == "activity.overactivity" and bracket["criterion"] == "divided"
    # and the figure can be redrawn with the final value of another column
    assert main(["plot", str(out), "--quantity", "thickness_max"]) == 0
    # both outcomes drawn, open (C0) and divided (C1), each with its legend marker (near the
    # threshold the bisection's markers overlap, so they are not counted one by one)
    picture = pixels(out / "bifurcation_thickness_max.png")
    assert min(shapes(near(picture, "C0")), shapes(near(picture, "C1"))) >= 2
    assert main(["plot", str(out), "--quantity", "thickness_maxx"]) == 2
    assert "no time-series column 'thickness_maxx'" in capsys.readouterr().err


def test_sweep_on_an_existing_scheduler(tiny, tmp_path):
    # a scheduler started elsewhere (here: a local cluster on loopback) is used by address
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster:
        out = tmp_path / "remote"
        assert main(["sweep", str(tiny), "--param", "activity.overactivity=2,25",
                     "--scheduler", cluster.scheduler_address, "--out", str(out)]) == 0
    rows = read_table(out / "sweep.csv")
    assert [r["divided"] for r in rows] == ["false", "true"]


def test_thin_shell_limit_runs_and_the_stopped_early_bisection(tiny, tmp_path, capsys):
    # T κ in this setting rises from 0.0203 to at most 0.0223 (δζ = 2) and 0.0263 (δζ = 5) by
    # t = 0.2, and past 0.0275 for δζ >= 8: with that stop threshold the strong bands reach the
    # "thin-shell limit" and the weak ones stay open at t_end; the stopped_early bisection
    # brackets the change between 5 and 8
    sets = ["--set", "stop.thickness_curvature_above=0.0275", "--set",
            "stop.furrow_radius_below=0.1"]
    out = tmp_path / "crease"
    assert main(["sweep", str(tiny), "--param", "activity.overactivity=2,5,8,20", "--out",
                 str(out), *sets]) == 0
    rows = read_table(out / "sweep.csv")
    assert [r["outcome"] for r in rows] == ["open_at_t_end"] * 2 + ["thin_shell_limit"] * 2
    assert [r["divided"] for r in rows] == ["false"] * 4
    assert all(float(r["final_time"]) < 0.2 for r in rows[2:])
    low, high, _ = bisect(tiny, "activity.overactivity=2:20", tmp_path / "b", sets[1::2], 1.0,
                          criterion="stopped_early")
    assert 5.0 <= low < high <= 8.0 and high - low <= 1.0


def test_two_parameter_sweep_of_axisymmetric_runs_draws_a_phase_diagram(tmp_path):
    # the sweep takes axisymmetric runs unchanged; over two parameters it draws the phase
    # diagram. Physics: the furrow ingresses faster with more over-activity and with a wider
    # band, so the final radius falls along both axes
    out = tmp_path / "phase"
    sets = ["time.t_end=0.5", "geometry.h=0.03", "output.fields_every=0",
            "output.checkpoint_every=0"]
    args = ["sweep", "examples/cytokinesis_axisymmetric.toml", "--out", str(out),
            "--param", "activity.overactivity=5,20", "--param", "activity.width=0.1,0.2"]
    for s in sets:
        args += ["--set", s]
    assert main(args) == 0
    rows = read_table(out / "sweep.csv")
    # the final radius in colour (viridis, from its smallest to its largest value over the
    # runs) on a marker per run, and the colour bar: each end of the map on the bar and on the
    # run that reaches it (the legend's marker takes a run's colour: measured on the largest)
    picture = pixels(out / "phase_diagram.png")
    low, high = (shapes(near(picture, [255 * c for c in colormaps["viridis"](v)[:3]], 20))
                 for v in (0.0, 1.0))
    assert low == 2 and high >= 2
    radius = {(float(r["activity.overactivity"]), float(r["activity.width"])):
              float(r["final_furrow_radius"]) for r in rows}
    assert len(radius) == 4 and all(r["outcome"] == "open_at_t_end" for r in rows)
    assert radius[(20, 0.1)] < radius[(5, 0.1)] and radius[(20, 0.2)] < radius[(5, 0.2)]
    assert radius[(20, 0.2)] < radius[(20, 0.1)]
