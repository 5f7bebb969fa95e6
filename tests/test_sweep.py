"""Sweeps on a two-worker local Dask cluster: table, plot, failed runs as rows, bisection."""

import math

import pytest

from activeshell.cli import main
from activeshell.sweep import read_table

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
    assert len(rows) == 6 and (out / "bifurcation.png").stat().st_size > 5000
    radius = [float(r["final_furrow_radius"]) for r in rows]
    completed = [r["completed"] == "true" for r in rows]
    assert completed == [False, False, True, True, True, True]
    assert [r["outcome"] for r in rows] == ["stalled"] * 2 + ["divided"] * 4
    # no division: the furrow stays open, more so for weaker over-activity
    assert radius[0] > radius[1] > 0.95
    assert all(0.9 < r < 0.95 for r in radius[2:])
    assert all(math.isnan(float(r["completion_time"])) for r in rows[:2])
    assert float(rows[-1]["completion_time"]) < float(rows[2]["completion_time"])
    bad = tmp_path / "bad"
    assert main(["sweep", str(tiny), "--param", "activity.width=0.15,-1", "--out",
                 str(bad)]) == 0
    rows = read_table(bad / "sweep.csv")
    assert rows[0]["error"].startswith("ConfigError") and "activity.width" in rows[0]["error"]
    assert rows[1]["error"] == ""


def test_bisection_finds_the_threshold(tiny, tmp_path, capsys):
    out = tmp_path / "bisect"
    assert main(["sweep", str(tiny), "--bisect", "activity.overactivity=2:20", "--tol", "0.5",
                 "--out", str(out)]) == 0
    message = capsys.readouterr().out
    low, high = (float(v) for v in message.split("between ")[1].split(" (")[0].split(" and "))
    assert high - low <= 0.5
    rows = read_table(out / "sweep.csv")
    below = [float(r["activity.overactivity"]) for r in rows if r["completed"] == "false"]
    above = [float(r["activity.overactivity"]) for r in rows if r["completed"] == "true"]
    assert max(below) == pytest.approx(low) and min(above) == pytest.approx(high)
    assert len(rows) <= 12


def test_sweep_on_an_existing_scheduler(tiny, tmp_path):
    # a scheduler started elsewhere (here: a local cluster on loopback) is used by address
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster:
        out = tmp_path / "remote"
        assert main(["sweep", str(tiny), "--param", "activity.overactivity=2,25",
                     "--scheduler", cluster.scheduler_address, "--out", str(out)]) == 0
    rows = read_table(out / "sweep.csv")
    assert [r["completed"] for r in rows] == ["false", "true"]


def test_creased_runs_and_the_not_stalled_bisection(tiny, tmp_path, capsys):
    # T κ in this setting rises from 0.0203 to at most 0.0223 (δζ = 2) and 0.0263 (δζ = 5) by
    # t = 0.2, and past 0.0275 for δζ >= 8: with that stop threshold the strong bands "crease"
    # and the weak ones stall; the not_stalled bisection brackets the change between 5 and 8
    sets = ["--set", "stop.thickness_curvature_above=0.0275", "--set",
            "stop.furrow_radius_below=0.1"]
    out = tmp_path / "crease"
    assert main(["sweep", str(tiny), "--param", "activity.overactivity=2,5,8,20", "--out",
                 str(out), *sets]) == 0
    rows = read_table(out / "sweep.csv")
    assert [r["outcome"] for r in rows] == ["stalled", "stalled", "creased", "creased"]
    assert [r["completed"] for r in rows] == ["false"] * 4
    assert all(float(r["final_time"]) < 0.2 for r in rows[2:])
    assert main(["sweep", str(tiny), "--bisect", "activity.overactivity=2:20", "--tol", "1.0",
                 "--criterion", "not_stalled", "--out", str(tmp_path / "b"), *sets]) == 0
    message = capsys.readouterr().out
    low, high = (float(v) for v in message.split("between ")[1].split(" (")[0].split(" and "))
    assert 5.0 <= low < high <= 8.0 and high - low <= 1.0
