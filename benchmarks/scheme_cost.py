"""Accuracy against wall time of the time schemes, on a shipped example (default: the
eighth-sphere cytokinesis), to t = 2.

    python benchmarks/scheme_cost.py OUT                    # run every scheme, then analyse
    python benchmarks/scheme_cost.py OUT --analyse          # re-read the runs in OUT
    python benchmarks/scheme_cost.py OUT --example examples/cytokinesis_axisymmetric.toml

Each scheme runs the example with the settings below (``--set`` overrides of the example); the
fixed-step runs of an example that remeshes every so many steps remesh every ~0.08 time units
(``--remesh-interval``), as the shipped adaptive eighth sphere did every 20 steps.
The reference is the extrapolated scheme at Δt = 0.005. For each run it prints the steps to
t = 2, the wall time (the whole command, idle machine), the seconds per step, the furrow radius
at t = 2, its relative error, the largest relative error of the furrow radius over t ≤ 2, and
the largest jump of the largest speed between consecutive steps after t = 0.1. Writes
OUT/scheme_cost.png (error at t = 2 against wall time).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import numpy as np

T_END = 2.0
REMESH_INTERVAL = 0.08

#: name -> (time-step settings, fixed Δt or None for adaptive)
SCHEMES: dict[str, tuple[tuple[str, ...], float | None]] = {
    "explicit_adaptive_cfl0.5": (("time.adaptive=true", "time.tension_cfl=0.5"), None),
    "explicit_adaptive_cfl0.25": (("time.adaptive=true", "time.tension_cfl=0.25"), None),
    "implicit_euler_0.02": (("time.geometry_update=\"linearly_implicit\"",), 0.02),
    "implicit_euler_0.01": (("time.geometry_update=\"linearly_implicit\"",), 0.01),
    "implicit_extrapolated_0.04": (("time.geometry_update=\"linearly_implicit\"",
                                    "time.scheme=\"extrapolated\""), 0.04),
    "implicit_extrapolated_0.02": (("time.geometry_update=\"linearly_implicit\"",
                                    "time.scheme=\"extrapolated\""), 0.02),
    "implicit_extrapolated_0.01": (("time.geometry_update=\"linearly_implicit\"",
                                    "time.scheme=\"extrapolated\""), 0.01),
    "implicit_extrapolated_total_0.04": (("time.geometry_update=\"linearly_implicit\"",
                                          "time.scheme=\"extrapolated\"",
                                          "time.implicit_tension=\"total\""), 0.04),
    "implicit_extrapolated_total_0.02": (("time.geometry_update=\"linearly_implicit\"",
                                          "time.scheme=\"extrapolated\"",
                                          "time.implicit_tension=\"total\""), 0.02),
    **{f"implicit_bdf2_{dt}": (("time.geometry_update=\"linearly_implicit\"",
                                "time.scheme=\"bdf2\"",
                                "time.thickness_scheme=\"semi_implicit\""), dt)
       for dt in (0.04, 0.02, 0.01)},
    **{f"implicit_bdf2_total_{dt}": (("time.geometry_update=\"linearly_implicit\"",
                                      "time.scheme=\"bdf2\"",
                                      "time.thickness_scheme=\"semi_implicit\"",
                                      "time.implicit_tension=\"total\""), dt)
       for dt in (0.04, 0.02)},
    **{f"implicit_bdf2_total_conservative_{dt}": (("time.geometry_update=\"linearly_implicit\"",
                                                   "time.scheme=\"bdf2\"",
                                                   "time.thickness_scheme=\"conservative\"",
                                                   "time.implicit_tension=\"total\""), dt)
       for dt in (0.04, 0.02)},
}
REFERENCE = ("reference_extrapolated_0.005",
             (("time.geometry_update=\"linearly_implicit\"", "time.scheme=\"extrapolated\""),
              0.005))


def run(example: Path, out: Path, settings: tuple[str, ...], dt: float | None,
        remesh_interval: float = REMESH_INTERVAL) -> float:
    """Run ``example`` into ``out`` with ``settings``; the wall time of the whole command."""
    sets = list(settings) + [f"time.t_end={T_END}", "output.fields_every=0",
                             "output.checkpoint_every=0"]
    if dt is not None:
        sets += ["time.adaptive=false", f"time.dt={dt}"]
        if _remeshes(example):  # at the same interval in time, whatever the step
            sets.append(f"remeshing.every={max(1, round(remesh_interval / dt))}")
    args = [sys.executable, "-m", "activeshell", "run", str(example), "--out", str(out),
            "--quiet", "--overwrite"]
    for s in sets:
        args += ["--set", s]
    t0 = time.perf_counter()
    done = subprocess.run(args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    wall = time.perf_counter() - t0
    if done.returncode:
        print(f"  {out.name}: {done.stderr.strip().splitlines()[-1]}", flush=True)
    (out / "wall_seconds.txt").write_text(f"{wall}\n")
    return wall


def _remeshes(example: Path) -> bool:
    """The example remeshes every so many steps."""
    with example.open("rb") as f:
        return bool(tomllib.load(f).get("remeshing", {}).get("every", 0))


def read(out: Path) -> tuple[dict, float] | None:
    path, wall_file = out / "timeseries.csv", out / "wall_seconds.txt"
    if not (path.exists() and wall_file.exists()):  # not run, or still running
        return None
    data = np.genfromtxt(path, delimiter=",", names=True)
    wall = float(wall_file.read_text())
    return {k: np.atleast_1d(data[k]) for k in data.dtype.names}, wall


def speed_jump(s: dict) -> float:
    """The largest relative change of the largest speed between consecutive steps, t ≥ 0.1."""
    keep = s["time"] >= 0.1
    v = s["max_speed"][keep]
    return float(np.abs(v[1:] / v[:-1] - 1.0).max()) if v.size > 1 else float("nan")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", type=Path)
    parser.add_argument("--example", type=Path, default=Path("examples/cytokinesis_eighth.toml"))
    parser.add_argument("--analyse", action="store_true", help="re-read the runs in OUT")
    parser.add_argument("--only", nargs="*", default=None, help="run only these schemes")
    parser.add_argument("--remesh-interval", type=float, default=REMESH_INTERVAL,
                        help="time between remeshes of the fixed-step runs (the name of each "
                        "run gets it as a suffix when it is not the default)")
    args = parser.parse_args()
    runs = dict(SCHEMES)
    runs[REFERENCE[0]] = REFERENCE[1]
    todo = dict(runs)
    if args.remesh_interval != REMESH_INTERVAL:
        todo = {f"{name}_every{args.remesh_interval:g}": spec
                for name, spec in SCHEMES.items() if spec[1] is not None}
        runs.update(todo)
    if not args.analyse:
        for name, (settings, dt) in todo.items():
            if args.only is not None and name.split("_every")[0] not in args.only:
                continue
            wall = run(args.example, args.out / name, settings, dt, args.remesh_interval)
            print(f"ran {name}: {wall:.1f} s", flush=True)
    ref = read(args.out / REFERENCE[0])
    if ref is None:
        sys.exit(f"no reference run in {args.out / REFERENCE[0]}")
    r_ref = ref[0]
    print(f"\nreference {REFERENCE[0]}: furrow radius at t = {T_END}: "
          f"{np.interp(T_END, r_ref['time'], r_ref['furrow_radius']):.6f}\n")
    print(f"{'scheme':30s} {'steps':>6s} {'wall s':>7s} {'s/step':>7s} {'r(2)':>9s} "
          f"{'err r(2)':>9s} {'max err':>9s} {'speed jump':>10s}")
    points = {}
    for name in runs:
        got = read(args.out / name)
        if got is None:
            continue
        s, wall = got
        steps = int(np.count_nonzero(s["dt"] > 0))
        t = s["time"]
        if t[-1] < T_END - 1e-9:
            print(f"{name:30s} stopped at t = {t[-1]:.3f}")
            continue
        r2 = float(np.interp(T_END, t, s["furrow_radius"]))
        r2_ref = float(np.interp(T_END, r_ref["time"], r_ref["furrow_radius"]))
        err = abs(r2 / r2_ref - 1.0)
        curve = np.abs(s["furrow_radius"] / np.interp(t, r_ref["time"], r_ref["furrow_radius"])
                       - 1.0).max()
        print(f"{name:30s} {steps:6d} {wall:7.1f} {wall / steps:7.2f} {r2:9.6f} {err:9.2e} "
              f"{curve:9.2e} {speed_jump(s):10.3f}")
        if name != REFERENCE[0]:
            points[name] = (wall, err, curve)
    figure(args.out / "scheme_cost.png", points)


def figure(path: Path, points: dict[str, tuple[float, float, float]]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), sharex=True)
    families = {"explicit_adaptive": ("o", "explicit, adaptive (tension_cfl)"),
                "implicit_euler": ("s", "linearly implicit, Euler"),
                "implicit_extrapolated": ("^", "linearly implicit, extrapolated"),
                "implicit_extrapolated_total": ("v", "linearly implicit (total tension), "
                                                "extrapolated"),
                "implicit_bdf2": ("D", "linearly implicit, BDF2"),
                "implicit_bdf2_total": ("d", "linearly implicit (total tension), BDF2")}
    for ax, column, title in ((axes[0], 1, "at t = 2"), (axes[1], 2, "largest over t ≤ 2")):
        for family, (marker, label) in families.items():
            pts = sorted((p[0], p[column], n) for n, p in points.items()
                         if n.rsplit("_", 1)[0] == family)
            if not pts:
                continue
            ax.loglog([p[0] for p in pts], [max(p[1], 1e-7) for p in pts], marker=marker,
                      label=label)
            for w, e, n in pts:
                ax.annotate(n.rsplit("_", 1)[-1], (w, max(e, 1e-7)), fontsize=7,
                            textcoords="offset points", xytext=(4, 4))
        ax.axhline(5e-3, color="grey", ls=":", lw=1, label="0.5 %")
        ax.set_xlabel("wall time to t = 2 (s, 2 cores)")
        ax.set_title(f"relative error of the furrow radius, {title}", fontsize=9)
    axes[1].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    print(f"\nwrote {path}")


if __name__ == "__main__":
    main()
