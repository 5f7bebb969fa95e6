"""Cytokinesis (eighth sphere, as shipped) with the linearly implicit geometry update at fixed
steps: stability and convergence in Δt, against the explicit update.

    python benchmarks/implicit_stability.py OUT [--t-end 4]     # first-order steps
    python benchmarks/implicit_stability.py OUT --scheme extrapolated   # second order
    python benchmarks/implicit_stability.py OUT --analyse       # re-read the runs in OUT

The extrapolated scheme is run at Δt = 0.04 ... 0.005 and compared with the first-order runs
(run those first); its speed gap is measured against the first-order Δt = 0.0025 run.

For Δt = 0.04, 0.02, 0.01, 0.005, 0.0025 (remeshing every 0.05 time units in each) it prints
the steps and wall time; the largest gap of the largest speed to the Δt = 0.0025 run at matched
times (relative), over the whole run and after t = 0.2; the furrow radius at the last time all
runs reach (a multiple of 0.04: the runs stop where T·κ = 3/2) and the observed order of
convergence in Δt; and the explicit update's largest speed at Δt = 0.02 for comparison.
Writes OUT/stability.png.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

STEPS = (0.04, 0.02, 0.01, 0.005, 0.0025)


def run(out: Path, dt: float, update: str, t_end: float, scheme: str = "euler"
        ) -> tuple[dict, float]:
    every = max(1, round(0.05 / dt))
    sets = [f"time.dt={dt}", "time.adaptive=false", f"time.t_end={t_end}",
            f"time.geometry_update=\"{update}\"", f"time.scheme=\"{scheme}\"",
            f"remeshing.every={every}",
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
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", type=Path)
    parser.add_argument("--t-end", type=float, default=4.0)
    parser.add_argument("--scheme", choices=("euler", "extrapolated"), default="euler")
    parser.add_argument("--analyse", action="store_true", help="re-read the runs in OUT")
    args = parser.parse_args()
    out, analyse = args.out, args.analyse
    series = {scheme: _series(out, scheme, args.t_end, analyse or scheme != args.scheme)
              for scheme in ("euler", "extrapolated")}
    series = {scheme: runs for scheme, runs in series.items() if runs}
    explicit = (_read(out / "explicit_0.02") if analyse or args.scheme != "euler"
                else run(out / "explicit_0.02", 0.02, "explicit", args.t_end)[0])
    ref = series["euler"][STEPS[-1]]
    t_cmp = np.floor(min(s["time"][-1] for runs in series.values() for s in runs.values())
                     / 0.04 + 1e-9) * 0.04
    for scheme, runs in series.items():
        _convergence(scheme, runs, ref, t_cmp)
    if explicit:
        print(f"\nexplicit Δt = 0.02: largest speed {explicit['max_speed'].max():.3g} "
              f"(implicit: {series['euler'][0.02]['max_speed'].max():.3g}); reached "
              f"t = {explicit['time'][-1]:.3f}")
    _figure(out / "stability.png", series["euler"], explicit)


def _series(out: Path, scheme: str, t_end: float, read: bool) -> dict[float, dict]:
    """The runs of ``scheme`` (read from ``out``, or run now) keyed by Δt."""
    prefix = "implicit" if scheme == "euler" else scheme
    steps = STEPS if scheme == "euler" else STEPS[:-1]
    runs = {}
    for dt in steps:
        path = out / f"{prefix}_{dt}"
        if read:
            if (path / "timeseries.csv").exists():
                runs[dt] = _read(path)
            continue
        runs[dt], wall = run(path, dt, "linearly_implicit", t_end, scheme)
        s = runs[dt]
        print(f"{scheme} Δt = {dt:<7g} steps {len(s['time']) - 1:5d}  wall {wall:7.1f} s  "
              f"{wall / max(len(s['time']) - 1, 1):.2f} s/step  t_final {s['time'][-1]:.3f}",
              flush=True)
    return runs


def _convergence(scheme: str, runs: dict, ref: dict, t_cmp: float) -> None:
    """Largest-speed gap to ``ref`` and furrow radius at ``t_cmp`` with the observed order."""
    print(f"\n{scheme}\n{'Δt':>7s} {'speed gap: all t':>17s} {'t >= 0.2':>9s} "
          f"{'furrow radius at t = ' + format(t_cmp, '.2f'):>26s} {'order':>6s}")
    radii = []
    for dt, s in runs.items():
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
