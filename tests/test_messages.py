"""What the command line says is true: the activity `check` prints, the state `info` gives a
killed run, the resume of an interrupted run to a later end, messages that name a key without
pydantic's branches or numpy's reprs and never echo a huge value, mesh and profile mistakes
named for what they are, and times written round."""

import csv
import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from activeshell.cli import main
from activeshell.errors import MeshError
from activeshell.geometry.mesh import from_linear

QUICK = ["geometry.h=0.05", "time.t_end=0.2", "time.adaptive=false", "time.dt=0.02",
         "output.fields_every=0", "output.checkpoint_every=1"]


def _sets(*items: str) -> list[str]:
    return [arg for s in items for arg in ("--set", s)]


def _error(capsys) -> str:
    err = capsys.readouterr().err
    assert "Traceback" not in err and err.startswith("activeshell: error:"), err[:2000]
    return err


def test_check_prints_the_activity_the_first_solve_takes(capsys):
    # the regulator example: ζ = 1 + 50 c / (c + 1) with c = 1 - 0.01 P2(z), so from
    # 1 + 50·0.99/1.99 at the poles to 1 + 50·1.005/2.005 at the equator (it printed the
    # pattern alone, "1 to 1")
    assert main(["check", "examples/self_organised_ring_axisymmetric.toml"]) == 0
    line = next(x for x in capsys.readouterr().out.splitlines() if x.startswith("activity"))
    low, high = 1 + 50 * 0.99 / 1.99, 1 + 50 * 1.005 / 2.005
    assert line.startswith(f"activity on the cell at t = 0: {low:.4g} to {high:.4g}"), line


def test_check_costs_one_solve(monkeypatch, capsys):
    # its estimate comes from one solve at t = 0 (it took five steps: 25 s on the 3D
    # hypo-osmotic example), three solves a step for step doubling
    from activeshell.solver.stepper import Stepper

    calls = []
    original = Stepper.snapshot

    def counted(self, state, dt, at=None):
        calls.append(dt)
        return original(self, state, dt, at)

    monkeypatch.setattr(Stepper, "snapshot", counted)
    assert main(["check", "examples/cytokinesis_axisymmetric.toml"]) == 0
    assert len(calls) == 1
    out = capsys.readouterr().out
    assert "first step: dt = 0.04" in out and "from one solve at t = 0" in out


def test_info_says_when_no_process_holds_a_running_run(tmp_path, capsys):
    # after a SIGKILL the manifest still says "running"; the lock says whether anyone is
    out = tmp_path / "run"
    assert main(["run", "examples/cytokinesis_axisymmetric.toml", "--out", str(out),
                 "--quiet", *_sets(*QUICK)]) == 0
    manifest = json.loads((out / "manifest.json").read_text())
    manifest["status"] = "running"
    del manifest["stop_reason"]
    (out / "manifest.json").write_text(json.dumps(manifest))
    capsys.readouterr()
    assert main(["info", str(out)]) == 0
    status = capsys.readouterr().out.splitlines()[1]
    assert status == (f"status: running, but no process holds its lock: it was killed without "
                      f"closing (SIGKILL, a lost node); 'activeshell resume {out}' continues it")
    hold = ("import sys, time\nfrom activeshell.io.lock import DirectoryLock\n"
            "lock = DirectoryLock(sys.argv[1])\nlock.acquire()\n"
            "print('held', flush=True)\ntime.sleep(60)")
    proc = subprocess.Popen([sys.executable, "-c", hold, str(out)], stdout=subprocess.PIPE,
                            text=True)
    try:
        assert proc.stdout.readline().strip() == "held"
        assert main(["info", str(out)]) == 0
        status = capsys.readouterr().out.splitlines()[1]
        assert re.fullmatch(rf"status: running \(written by process {proc.pid} on .+\)", status)
    finally:
        proc.kill()
        proc.wait()


def test_resume_extends_an_interrupted_run_to_a_later_end(tmp_path, capsys):
    # it said a later t_end "would not change how it ends" of a run that had not ended
    out = tmp_path / "run"
    assert main(["run", "examples/cytokinesis_axisymmetric.toml", "--out", str(out),
                 "--quiet", *_sets(*QUICK)]) == 0
    manifest = json.loads((out / "manifest.json").read_text())
    manifest["status"] = "interrupted"
    (out / "manifest.json").write_text(json.dumps(manifest))
    assert main(["resume", str(out), "--quiet", "--set", "time.t_end=0.3"]) == 0
    with (out / "timeseries.csv").open() as f:
        times = [float(r["time"]) for r in csv.DictReader(f)]
    assert times[-1] == 0.3 and len(times) == 16
    assert json.loads((out / "manifest.json").read_text())["status"] == "completed"
    # a run that ended before its t_end is still not extended, and says why
    manifest = json.loads((out / "manifest.json").read_text())
    manifest["status"] = "divided"
    (out / "manifest.json").write_text(json.dumps(manifest))
    capsys.readouterr()
    assert main(["resume", str(out), "--quiet", "--set", "time.t_end=0.4"]) == 2
    assert "ended with status 'divided' before its t_end" in _error(capsys)


def test_times_are_written_round(tmp_path):
    # steps of 0.02 sum to 0.06000000000000001, 0.18000000000000002, ... in floats; the time
    # series writes each time to 12 significant digits (the run keeps the exact sum)
    out = tmp_path / "run"
    assert main(["run", "examples/cytokinesis_axisymmetric.toml", "--out", str(out),
                 "--quiet", *_sets(*QUICK)]) == 0
    with (out / "timeseries.csv").open() as f:
        written = [r["time"] for r in csv.DictReader(f)]
    exact = np.cumsum([0.0] + [0.02] * 10)
    assert any(len(repr(float(t))) > 15 for t in exact)   # the noise is there to round
    assert written == [repr(float(f"{t:.12g}")) for t in exact]
    assert written[3] == "0.06" and written[9] == "0.18"


def test_a_union_key_is_named_without_pydantic_s_branches(capsys):
    # `confinement.gap` is a number or a formula: a NaN printed "confinement.gap.float: ..."
    # and "confinement.gap.str: ..."
    assert main(["check", "examples/plate_compression_axisymmetric.toml", "--set",
                 "confinement.gap=nan"]) == 2
    err = _error(capsys)
    assert err.splitlines()[1] == "confinement.gap: must be a finite number (got nan)"
    assert main(["check", "examples/plate_compression_axisymmetric.toml", "--set",
                 'confinement.gap="1+"']) == 2
    assert "confinement.gap: formula '1+' does not parse" in _error(capsys)


@pytest.mark.parametrize("item", ["time.{big}=1", "time.t_end={big}", "{big}",
                                  'geometry.h="{big}"', "{big}.x=default",
                                  'activity.kind="{big}"'])
def test_a_huge_value_is_not_echoed_whole(capsys, item):
    big = "x" * 100_000
    assert main(["check", "examples/cytokinesis_axisymmetric.toml", "--set",
                 item.format(big=big)]) == 2
    err = _error(capsys)
    assert len(err) < 1000 and "(100" in err, err[:1000]   # its length is said instead


def test_a_mesh_error_names_corners_as_numbers():
    # three triangles on one edge: the message listed (np.int64(0), np.int64(1))
    vertices = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1.0]])
    with pytest.raises(MeshError, match=r"first: corners \[0, 1\], 3 triangles\)") as info:
        from_linear(vertices, [[0, 1, 2], [1, 0, 3], [0, 1, 4]])
    assert "np." not in str(info.value)


def _sphere_stl(path: Path, keep: int | None = None) -> None:
    import meshio

    import activeshell as ash

    mesh = ash.sphere(radius=1.0, h=0.3)
    tri = mesh.triangles[:, :3][:keep]
    used = np.unique(mesh.triangles[:, :3])
    remap = -np.ones(mesh.nodes.shape[0], dtype=int)
    remap[used] = np.arange(used.size)
    meshio.write(path, meshio.Mesh(mesh.nodes[used], [("triangle", remap[tri])]), binary=False)


def test_a_cut_short_mesh_file_is_called_open(tmp_path, capsys):
    # a surface file that lost its last triangles: it was "non-manifold ... separate sheets"
    # or "2 disjoint pieces", after which sheets and pieces the missing triangles left
    _sphere_stl(tmp_path / "cut.stl", keep=150)
    config = tmp_path / "cell.toml"
    config.write_text('[geometry]\nshape = "file"\npath = "cut.stl"\nh = 0.3\n'
                      "[time]\ndt = 0.05\nt_end = 0.1\n")
    assert main(["run", str(config), "--out", str(tmp_path / "run"), "--quiet"]) == 2
    err = _error(capsys)
    assert "open surface:" in err and "is the file cut short" in err, err
    assert not (tmp_path / "run").exists()


def test_a_profile_given_from_the_south_pole_says_so(tmp_path, capsys):
    # it failed at the first step with "volume target needs dt > 0 and a positive volume",
    # leaving a failed run directory
    angle = np.linspace(np.pi, 0.0, 40)
    np.savetxt(tmp_path / "south.txt", np.column_stack([np.sin(angle), np.cos(angle)]))
    config = tmp_path / "cell.toml"
    config.write_text('[geometry]\nshape = "axisymmetric"\nprofile = "file"\n'
                      'path = "south.txt"\nh = 0.05\n[time]\ndt = 0.05\nt_end = 0.1\n')
    assert main(["run", str(config), "--out", str(tmp_path / "run"), "--quiet"]) == 2
    err = _error(capsys)
    assert "the profile runs upwards (from z = -1 to z = 1)" in err
    assert "give its points from the north pole (top) down" in err
    assert not (tmp_path / "run").exists()
