"""Cytokinesis (eighth sphere, as shipped) with the linearly implicit geometry update at fixed
steps: stability and convergence in Δt, against the explicit update.

    python benchmarks/implicit_stability.py OUT [t_end]     # default t_end = 4
    python benchmarks/implicit_stability.py OUT --analyse   # re-read the runs in OUT

For Δt = 0.04, 0.02, 0.01, 0.005, 0.0025 (remeshing every 0.05 time units in each) it prints
the steps and wall time; the largest gap of the largest speed to the Δt = 0.0025 run at matched
times (relative), over the whole run and after t = 0.2; the furrow radius at the last time all
runs reach (a multiple of 0.04: the runs stop where T·κ = 3/2) and the observed order of
convergence in Δt; and the explicit update's largest speed at Δt = 0.02 for comparison.
Writes OUT/stability.png.
"""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import numpy as np

STEPS = (0.04, 0.02, 0.01, 0.005, 0.0025)


def run(out: Path, dt: float, update: str, t_end: float) -> tuple[dict, float]:
    every = max(1, round(0.05 / dt))
    sets = [f"time.dt={dt}", "time.adaptive=false", f"time.t_end={t_end}",
            f"time.geometry_update=\"{update}\"", f"remeshing.every={every}",
            "output.fields_every=0", "output.checkpoint_every=0"]
    args = [sys.executable, "-m", "activeshell.cli", "run", "examples/cytokinesis_eighth.toml",
            "--out", str(out), "--quiet", "--overwrite"]
    for s in sets:
        args += ["--set", s]
    t0 = time.perf_counter()
    done = subprocess.run(args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    wall = time.perf_counter() - t0
    path = out / "timeseries.csv"
    if not path.exists():
        return {}, wall
    data = np.genfromtxt(path, delimiter=",", names=True)
    if done.returncode:
        print(f"  {update} Δt = {dt}: stopped with {done.stderr.strip().splitlines()[-1]}")
    return {k: np.atleast_1d(data[k]) for k in data.dtype.names}, wall


def _read(path: Path) -> dict:
    data = np.genfromtxt(path / "timeseries.csv", delimiter=",", names=True)
    return {k: np.atleast_1d(data[k]) for k in data.dtype.names}


def main() -> None:
    out = Path(sys.argv[1])
    analyse = "--analyse" in sys.argv
    t_end = float(sys.argv[2]) if len(sys.argv) > 2 and not analyse else 4.0
    series = {}
    for dt in STEPS:
        if analyse:
            series[dt] = _read(out / f"implicit_{dt}")
            continue
        series[dt], wall = run(out / f"implicit_{dt}", dt, "linearly_implicit", t_end)
        s = series[dt]
        print(f"implicit Δt = {dt:<7g} steps {len(s['time']) - 1:5d}  wall {wall:7.1f} s  "
              f"t_final {s['time'][-1]:.3f}", flush=True)
    explicit = (_read(out / "explicit_0.02") if analyse
                else run(out / "explicit_0.02", 0.02, "explicit", t_end)[0])
    ref = series[STEPS[-1]]
    t_cmp = np.floor(min(s["time"][-1] for s in series.values()) / 0.04 + 1e-9) * 0.04
    print(f"\n{'Δt':>7s} {'speed gap: all t':>17s} {'t >= 0.2':>9s} "
          f"{'furrow radius at t = ' + format(t_cmp, '.2f'):>26s} {'order':>6s}")
    radii = []
    for dt in STEPS:
        s = series[dt]
        keep = s["time"] <= min(s["time"][-1], ref["time"][-1]) + 1e-9
        t = s["time"][keep]
        gap = np.abs(s["max_speed"][keep] / np.interp(t, ref["time"], ref["max_speed"]) - 1)
        radii.append(np.interp(t_cmp, s["time"], s["furrow_radius"]))
        order = ""
        if len(radii) >= 3:
            e1, e2 = radii[-3] - radii[-2], radii[-2] - radii[-1]
            order = f"{np.log2(abs(e1 / e2)):.2f}" if e2 != 0 else ""
        print(f"{dt:7g} {gap.max():17.4f} {gap[t >= 0.2].max():9.4f} {radii[-1]:26.6f} "
              f"{order:>6s}")
    if explicit:
        print(f"\nexplicit Δt = 0.02: largest speed {explicit['max_speed'].max():.3g} "
              f"(implicit: {series[0.02]['max_speed'].max():.3g}); reached "
              f"t = {explicit['time'][-1]:.3f}")
    _figure(out / "stability.png", series, explicit)


def _figure(path: Path, series: dict, explicit: dict) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 3.8))
    for dt, s in series.items():
        a.plot(s["time"], s["max_speed"], label=f"implicit Δt = {dt:g}")
        b.plot(s["time"], s["furrow_radius"], label=f"Δt = {dt:g}")
    if explicit:
        a.plot(explicit["time"], explicit["max_speed"], "k:", label="explicit Δt = 0.02")
    a.set_ylim(0, 2.0 * max(s["max_speed"].max() for s in series.values()))
    a.set_xlabel("t")
    a.set_ylabel("largest speed")
    b.set_xlabel("t")
    b.set_ylabel("furrow radius")
    a.legend(fontsize=7)
    b.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    main()
