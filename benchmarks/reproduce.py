"""Run the bundled examples and compare their time series with those of another checkout.

    python benchmarks/reproduce.py run OUT        # every example (the long ones shortened)
    python benchmarks/reproduce.py compare A B    # largest relative difference per example

A refactoring must not change a single result: ``compare`` prints, per example, the number of
rows and the largest difference between the two runs over every column both have but
``wall_time``, relative to the column's largest magnitude, and the column where it occurs.
"""

from __future__ import annotations

import csv
import subprocess
import sys
import time
from pathlib import Path

#: example -> overrides; the eighth-sphere examples run to their end, the full spheres shortened
EXAMPLES = {
    "hypo_osmotic_eighth": [],
    "hyper_osmotic_eighth": [],
    "cytokinesis_eighth": [],
    "hypo_osmotic": ["time.t_end=0.5"],
    "hyper_osmotic": ["time.t_end=0.3"],
    "cytokinesis": ["time.t_end=0.1"],
    "cytokinesis_axisymmetric": [],
}
IGNORED = {"wall_time"}


def run(out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    for name, overrides in EXAMPLES.items():
        sets = [a for o in overrides for a in ("--set", o)]
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "activeshell.cli", "run", f"examples/{name}.toml",
                        "--out", str(out / name), "--quiet", "--overwrite", *sets], check=True,
                       stdout=subprocess.DEVNULL)
        print(f"{name:>22s} {time.perf_counter() - t0:8.1f} s", flush=True)


def read(path: Path) -> dict[str, list[float]]:
    with path.open() as f:
        rows = list(csv.DictReader(f))
    return {key: [float(r[key]) for r in rows] for key in rows[0]}


def compare(a: Path, b: Path) -> float:
    worst = 0.0
    print(f"{'example':>22s} {'rows':>6s} {'max rel. diff':>14s}  column")
    for name in EXAMPLES:
        ta, tb = read(a / name / "timeseries.csv"), read(b / name / "timeseries.csv")
        if len(ta["time"]) != len(tb["time"]):
            print(f"{name:>22s} rows differ: {len(ta['time'])} / {len(tb['time'])}")
            worst = float("inf")
            continue
        diff, where = 0.0, "-"
        if set(ta) != set(tb):  # a column added or removed: compare the shared ones
            print(f"{'':>22s} columns only in one: {sorted(set(ta) ^ set(tb))}")
        for key in sorted((set(ta) & set(tb)) - IGNORED):
            scale = max(max(abs(v) for v in ta[key]), 1e-300)
            d = max(abs(x - y) for x, y in zip(ta[key], tb[key], strict=True)) / scale
            if d > diff:
                diff, where = d, key
        worst = max(worst, diff)
        print(f"{name:>22s} {len(ta['time']):6d} {diff:14.3e}  {where}")
    return worst


def main() -> None:
    if len(sys.argv) == 3 and sys.argv[1] == "run":
        run(Path(sys.argv[2]))
    elif len(sys.argv) == 4 and sys.argv[1] == "compare":
        print(f"largest: {compare(Path(sys.argv[2]), Path(sys.argv[3])):.3e}")
    else:
        sys.exit(__doc__)


if __name__ == "__main__":
    main()
