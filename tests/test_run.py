"""Run directories: files written, atomic writes, resume after a kill, the CLI."""

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import EXPLICIT_ADAPTIVE, interrupted_and_resumed
from pictures import colour_map_ends, drawn, near, pixels, shapes, side_by_side

from activeshell.cli import main
from activeshell.io.atomic import atomic_write_text

SMALL = ['geometry.shape="eighth_sphere"', "geometry.h=0.2", "time.t_end=1.0", "time.dt=0.05",
         "output.fields_every=5", "output.checkpoint_every=3"]


def _rows(path: Path) -> list[dict]:
    with (path / "timeseries.csv").open() as f:
        return [{k: float(v) for k, v in r.items()} for r in csv.DictReader(f)]


def _run_cli(out: Path, extra=()) -> int:
    args = ["run", "examples/hypo_osmotic.toml", "--out", str(out), "--quiet"]
    for s in (*SMALL, *extra):
        args += ["--set", s]
    return main(args)


def test_run_directory_contents(tmp_path):
    out = tmp_path / "run"
    assert _run_cli(out) == 0
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["status"] == "completed" and manifest["steps"] == 20
    assert manifest["versions"]["numpy"] and manifest["solver"] in ("pardiso", "scipy")
    assert manifest["timings"]["factor"] > 0
    # every phase of the loop is timed, and the phases are parts of the loop's wall time
    phases = ("geometry", "assemble", "factor", "solve", "update", "record", "output")
    assert all(manifest["timings"][p] > 0 for p in phases)
    assert sum(manifest["timings"].values()) <= manifest["wall_time"]
    assert manifest["formulation"] == "rayleighian"  # the default force balance, recorded
    rows = _rows(out)
    required = ("time, dt, volume, area, pressure, thickness_mean, thickness_min, thickness_max, "
                "D_stretch, D_bend, D_shear, P_turnover, P_contractility, P_active_bending, "
                "max_speed").split(", ")
    assert all(c in rows[0] for c in required)
    assert [r["step"] for r in rows] == list(range(21))
    assert rows[-1]["time"] == pytest.approx(1.0)
    text = (out / "config.toml").read_text()
    assert 'shape = "eighth_sphere"' in text and "shear_penalty = 100.0" in text
    assert '[model]\nformulation = "rayleighian"' in text
    xdmf = (out / "fields.xdmf").read_text()
    assert xdmf.count("<Grid Name=\"step") == 5  # steps 0, 5, 10, 15, 20
    import h5py

    with h5py.File(out / "fields_000010.h5") as f:
        n = f["geometry"].shape[0]
        assert f["node/velocity"].shape == (n, 3) and f["node/thickness"].shape == (n,)
        assert f["topology"].shape[1] == 6 and "cell/D_bend" in f
    # a second run into the same directory is refused rather than overwriting it
    assert _run_cli(out) == 2


def test_atomic_write_leaves_old_file_on_failure(tmp_path):
    target = tmp_path / "f.txt"
    atomic_write_text(target, "old")

    def failing(tmp):
        tmp.write_text("half")
        raise RuntimeError("killed")

    from activeshell.io.atomic import atomic_write

    with pytest.raises(RuntimeError):
        atomic_write(target, failing)
    assert target.read_text() == "old"
    assert list(tmp_path.iterdir()) == [target]  # no temporary left behind


def test_resume_after_kill_matches_uninterrupted_run(tmp_path):
    longer = ["time.dt=0.025"]  # 40 steps: time to kill it mid-way
    ref = tmp_path / "ref"
    assert _run_cli(ref, longer) == 0
    killed = tmp_path / "killed"
    cmd = [sys.executable, "-m", "activeshell.cli", "run", "examples/hypo_osmotic.toml",
           "--out", str(killed), "--quiet"]
    for s in (*SMALL, *longer):
        cmd += ["--set", s]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    while time.time() < deadline:
        ck = sorted((killed / "checkpoints").glob("step_*.npz")) if killed.exists() else []
        if ck and int(ck[-1].stem.split("_")[1]) >= 9:
            break
        time.sleep(0.05)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    partial = _rows(killed)
    assert 9 <= len(partial) < 41, "the run should have been killed mid-way"
    assert main(["resume", str(killed), "--quiet"]) == 0
    a, b = _rows(ref), _rows(killed)
    assert len(a) == len(b) == 41
    for key in ("time", "volume", "pressure", "thickness_mean", "D_stretch", "max_speed"):
        x, y = np.array([r[key] for r in a]), np.array([r[key] for r in b])
        assert np.allclose(x, y, rtol=1e-8, atol=1e-14), key
    manifest = json.loads((killed / "manifest.json").read_text())
    assert manifest["status"] == "completed" and manifest["resumed"]


def test_cli_examples_and_errors(tmp_path, capsys):
    assert main(["examples"]) == 0
    listed = capsys.readouterr().out
    assert "hypo_osmotic" in listed and "hyper_osmotic_eighth" in listed
    assert main(["examples", "hyper_osmotic", "--to", str(tmp_path)]) == 0
    assert (tmp_path / "hyper_osmotic.toml").exists()
    assert main(["examples", "nope", "--to", str(tmp_path)]) == 2
    bad = tmp_path / "bad.toml"
    bad.write_text("[time]\ndt = -1\n")
    assert main(["run", str(bad), "--out", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err
    assert "time.dt: must be > 0" in err


def test_plot_and_render(tmp_path):
    out = tmp_path / "run"
    assert _run_cli(out, ["time.t_end=0.2", "output.fields_every=2"]) == 0
    assert main(["plot", str(out)]) == 0
    assert main(["render", str(out), "--frames", "2"]) == 0
    _check_time_series_figure(out / "timeseries.png")
    _check_two_frame_render(out / "render_thickness.png", "viridis")
    assert main(["render", str(out), "--field", "nope"]) == 2
    assert main(["render", str(out), "--frames", "0"]) == 2
    assert main(["render", str(out), "--field", "velocity"]) == 0  # a vector: its magnitude
    for fmt, magic in (("pdf", b"%PDF"), ("svg", b"<?xml")):
        assert main(["plot", str(out), "--format", fmt]) == 0
        assert (out / f"timeseries.{fmt}").read_bytes()[:5].startswith(magic)
    assert main(["render", str(out), "--times", "0.1,0.2", "--out",
                 str(tmp_path / "at.png")]) == 0
    # called from Python, plotting and rendering leave the caller's global state alone
    check = """if True:
        import os, sys
        import matplotlib, pyvista
        env, off = dict(os.environ), pyvista.OFF_SCREEN
        backend = matplotlib.rcParams._get("backend")
        from activeshell.analysis.plots import plot_run
        from activeshell.analysis.render import render_run
        plot_run(sys.argv[1], sys.argv[2] + "/lib.png")
        assert "matplotlib.pyplot" not in sys.modules, "pyplot used"
        render_run(sys.argv[1], count=1)  # (pyvista itself imports pyplot)
        assert dict(os.environ) == env, "os.environ changed"
        assert matplotlib.rcParams._get("backend") is backend, "matplotlib backend chosen"
        assert pyvista.OFF_SCREEN == off, "pyvista.OFF_SCREEN changed"
    """
    done = subprocess.run([sys.executable, "-c", check, str(out), str(tmp_path)],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    _check_time_series_figure(tmp_path / "lib.png")


def _check_time_series_figure(path: Path) -> None:
    """The six panels of ``activeshell plot``: lines and text on white (measured 7 % of the
    picture drawn; asserted 2-30 %), and a first, blue, curve in each panel (>= 6 separate
    shapes of matplotlib's C0, measured 9 with the legends)."""
    picture = pixels(path)
    assert tuple(picture[0, 0]) == (255, 255, 255)
    assert 0.02 < drawn(picture).mean() < 0.3
    assert shapes(near(picture, "C0")) >= 6


def _check_two_frame_render(path: Path, cmap: str) -> None:
    """Two cells side by side above a colour bar that spans ``cmap``: above the bar, two
    separate drawings, each covering 30-80 % of its half (a disk and its title: measured 61 %),
    and the bar's lowest and highest colours present."""
    picture = pixels(path)
    above = drawn(picture)[: int(0.8 * picture.shape[0])]
    assert side_by_side(above) == 2
    half = above.shape[1] // 2
    assert all(0.3 < part.mean() < 0.8 for part in (above[:, :half], above[:, half:]))
    low, high = colour_map_ends(picture, cmap)
    assert low > 0 and high > 0

@pytest.mark.parametrize("lo,hi", [(0.027, 0.0337), (0.0299, 0.0301), (0.0, 5.06),
                                   (1e-5, 3e-5), (12000.0, 12000.5), (-0.2, 0.3)])
def test_colour_bar_labels_never_repeat(lo, hi):
    from activeshell.analysis.render import _label_format

    fmt = _label_format(lo, hi)
    labels = [fmt % v for v in np.linspace(lo, hi, 5)]
    assert len(set(labels)) == 5, labels


def test_render_picks_frames_evenly_in_time_or_nearest_to_given_times():
    # output steps need not be evenly spaced: frames are chosen by time, not by file index
    from activeshell.analysis.render import pick_frames

    times = np.array([0.0, 0.1, 0.2, 0.5, 1.0, 2.0])
    assert pick_frames(times, 3).tolist() == [0, 4, 5]          # nearest to 0, 1, 2
    assert pick_frames(times, at=[0.45, 1.9, 2.0]).tolist() == [3, 5]  # duplicates merged
    # a time past the frames by more than their mean spacing (0.4) is refused, not clamped
    assert pick_frames(times, at=[2.3]).tolist() == [5]
    with pytest.raises(ValueError, match=r"no frame near t = 2.5: the frames span t = 0 to 2"):
        pick_frames(times, at=[1.0, 2.5])


def test_run_stops_cleanly_when_it_leaves_the_thin_shell_regime(tmp_path):
    # the hyper-osmotic shock thickens the cortex and (at h = 0.2) T κ rises from 0.020 past
    # 0.03 within 0.3 time units: the run ends with its own status, the last row is the first
    # one above the threshold, and nothing is marked failed
    args = ["run", "examples/hyper_osmotic.toml", "--out", str(tmp_path / "thin"), "--quiet"]
    for s in (*SMALL, "stop.thickness_curvature_above=0.03"):
        args += ["--set", s]
    assert main(args) == 0
    manifest = json.loads((tmp_path / "thin" / "manifest.json").read_text())
    assert manifest["status"] == "left_thin_shell_regime"
    rows = _rows(tmp_path / "thin")
    assert rows[-1]["thickness_curvature_max"] > 0.03
    assert all(r["thickness_curvature_max"] <= 0.03 for r in rows[:-1])
    assert 1 < len(rows) < 21


def test_read_run_round_trips_the_time_series_and_each_frames_geometry(tmp_path):
    import activeshell as ash
    from activeshell.io.config import load_config
    from activeshell.simulation import Simulation

    cfg = load_config("examples/cytokinesis_eighth.toml",
                      ["geometry.h=0.25", "time.t_end=0.06", "time.adaptive=false",
                       "time.dt=0.02", "output.fields_every=1", "remeshing.every=2",
                       "output.progress=false"])
    meshes = {}

    def keep(rec, row):
        meshes[rec.state.step] = rec.state.mesh.nodes.copy()

    Simulation(cfg).run(tmp_path / "run", callbacks=(keep,), progress=False)
    run = ash.read_run(tmp_path / "run")
    assert run.config.activity.kind == "gaussian_band" and run.manifest["status"] == "completed"
    with (tmp_path / "run" / "timeseries.csv").open() as f:
        rows = list(csv.DictReader(f))
    table = run.timeseries
    for column in ("time", "furrow_radius", "P_contractility"):
        # the CSV holds repr(float): read back bit for bit
        assert np.array_equal(np.asarray(table[column], dtype=float),
                              [float(r[column]) for r in rows])
    assert [fr.step for fr in run.frames] == sorted(meshes) == [0, 1, 2, 3]
    for frame in run.frames:  # remeshed at step 2: the geometry follows the mesh of the time
        assert np.array_equal(frame.nodes, meshes[frame.step])
        assert frame.time == pytest.approx(0.02 * frame.step, abs=1e-12)
    whole = run.frames[-1].mirrored()
    assert whole.nodes.shape[0] == 8 * run.frames[-1].nodes.shape[0]
    assert whole.triangles.shape[0] == 8 * run.frames[-1].triangles.shape[0]
    # the reflected copies cover the whole cell; vector fields flip along each plane normal
    assert np.allclose(whole.nodes.mean(axis=0), 0.0, atol=1e-12)
    u = whole.node["velocity"]  # the images cancel exactly; the sum carries round-off only
    assert np.abs(u.sum(axis=0)).max() < 1e-14 * len(u) * np.abs(u).max()
    assert "RunResults(" in repr(run) and "Frame(step=" in repr(run.frames[0])


def test_the_time_series_reader_keeps_the_columns_and_drops_a_torn_line(tmp_path):
    from activeshell.io.results import read_timeseries

    path = tmp_path / "timeseries.csv"
    path.write_text("time,step,volume\n0.0,0,4.1\n0.1,1,0.30000000000000004\n0.2,2\n")
    data = read_timeseries(tmp_path)  # the run directory or the file
    assert list(data) == ["time", "step", "volume"] and data["step"].tolist() == [0.0, 1.0]
    assert read_timeseries(path)["volume"][1] == 0.1 + 0.2
    path.write_text("time,step,volume\n")
    assert read_timeseries(path)["time"].shape == (0,)


def test_band_follows_a_cell_that_is_moved_and_turned(tmp_path):
    # the band's plane goes through the initial cell's centroid by default, so the same mesh
    # translated and rotated (with the band axis turned alike) gives the same time series
    import meshio
    from scipy.spatial.transform import Rotation

    import activeshell as ash
    from activeshell.io.config import parse_config
    from activeshell.simulation import Simulation

    mesh = ash.sphere(1.0, 0.25)
    turn = Rotation.from_rotvec([0.3, -0.5, 0.8])
    shift = np.array([2.0, -1.0, 0.5])
    inv = np.argsort([0, 1, 2, 4, 5, 3])  # ours -> meshio's triangle6 order
    series = []
    for name, nodes, axis in (("here", mesh.nodes, [0.0, 0.0, 1.0]),
                              ("moved", turn.apply(mesh.nodes) + shift,
                               turn.apply([0.0, 0.0, 1.0]).tolist())):
        path = tmp_path / f"{name}.vtu"
        meshio.write(path, meshio.Mesh(nodes, [("triangle6", mesh.triangles[:, inv])]))
        cfg = parse_config({"geometry": {"shape": "file", "path": str(path), "h": 0.25},
                            "material": {"initial_thickness": 0.02},
                            "activity": {"kind": "gaussian_band", "axis": axis},
                            "time": {"dt": 0.02, "t_end": 0.06}, "output": {"progress": False}})
        series.append(Simulation(cfg).run(None, progress=False).rows)
    for a, b in zip(*series, strict=True):
        for key in ("pressure", "furrow_radius", "D_stretch", "P_contractility", "max_speed"):
            # same discrete problem in moved coordinates: equal to round-off
            assert a[key] == pytest.approx(b[key], rel=1e-8, abs=1e-12), key


def test_resume_with_adaptive_steps_and_remeshing_is_exact(tmp_path):
    # interrupted mid-way (right after a remesh and its checkpoint), then resumed: every column
    # but the wall time equals the uninterrupted run. Before the fix the first-step check on Δt
    # fired again at each resume, and the remeshing columns of the resumed row were lost
    from activeshell.io.config import load_config
    from activeshell.simulation import Simulation

    sets = [*EXPLICIT_ADAPTIVE, "geometry.h=0.25", "time.t_end=0.08", "remeshing.every=3",
            "output.checkpoint_every=3", "output.fields_every=0", "output.progress=false"]
    ref = Simulation(load_config("examples/cytokinesis_eighth.toml", sets)).run(
        tmp_path / "ref", progress=False).rows
    assert len(ref) > 10 and ref[9]["remeshed"] == 1.0  # step 9 starts from a new mesh

    _, cut = interrupted_and_resumed("examples/cytokinesis_eighth.toml", sets, 9,
                                     tmp_path / "cut")
    assert len(cut) == len(ref)
    for a, b in zip(ref, cut, strict=True):
        for key in a:
            if key != "wall_time":
                assert b[key] == pytest.approx(a[key], rel=1e-10, abs=1e-14), (a["step"], key)
