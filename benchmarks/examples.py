"""Wall time of the bundled examples end to end and per step (each in a fresh process).

    python benchmarks/examples.py                       # hypo-osmotic: eighth h=0.02, full h=0.04
    python benchmarks/examples.py hyper_osmotic_eighth  # any bundled example by name
    python benchmarks/examples.py cytokinesis_eighth cytokinesis

Prints the dofs of the initial mesh, the steps, the rejected steps, the wall time end to end
(fresh process, mesh generation included), the time per step, how the run ended and at which
simulated time; then the share of the run loop spent in each phase: geometry (surface, director
frames, kinematics), assembly, constraints, symbolic analysis, factorisation, solve, diagnostics,
update (thickness and geometry), record (the time-series row), remeshing and output.

    python benchmarks/examples.py cytokinesis_eighth --set 'time.scheme="extrapolated"'

``--set`` overrides are passed to every run.
"""

from __future__ import annotations

import csv
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

DEFAULT = ["hypo_osmotic_eighth", "hypo_osmotic"]


PHASES = ("geometry", "assemble", "constraints", "analyse", "factor", "solve", "diagnostics",
          "update", "record", "remesh", "output")


def main() -> None:
    args = sys.argv[1:]
    sets = [a for i, a in enumerate(args) if i and args[i - 1] == "--set"]
    names = [a for i, a in enumerate(args) if a != "--set" and not (i and args[i - 1] == "--set")]
    names = names or DEFAULT
    print(f"{'example':>22s} {'dofs':>8s} {'steps':>6s} {'rejected':>8s} {'wall [s]':>9s} "
          f"{'per step [s]':>13s} {'solver':>8s} {'t_final':>8s}  status")
    shares = {}
    for name in names:
        with tempfile.TemporaryDirectory() as tmp:
            out = Path(tmp) / "run"
            command = [sys.executable, "-m", "activeshell.cli", "run", f"examples/{name}.toml",
                       "--out", str(out), "--quiet"]
            for s in sets:
                command += ["--set", s]
            t0 = time.perf_counter()
            subprocess.run(command, check=True, stdout=subprocess.DEVNULL)
            wall = time.perf_counter() - t0
            m = json.loads((out / "manifest.json").read_text())
            with open(out / "timeseries.csv") as f:
                rejected = sum(float(r["rejected_steps"]) for r in csv.DictReader(f))
        loop = max(m.get("wall_time", wall), 1e-9)
        shares[name] = {p: m["timings"].get(p, 0.0) / loop for p in PHASES}
        print(f"{name:>22s} {m['n_dofs']:8d} {m['steps']:6d} {rejected:8.0f} {wall:9.1f} "
              f"{wall / max(m['steps'], 1):13.2f} {m['solver']:>8s} "
              f"{m.get('final_time', float('nan')):8.4f}  {m['status']}")
    print("\nshare of the run loop [%]")
    print(f"{'example':>22s} " + " ".join(f"{p[:8]:>8s}" for p in PHASES) + f" {'other':>8s}")
    for name, share in shares.items():
        other = 1.0 - sum(share.values())
        print(f"{name:>22s} " + " ".join(f"{100 * share[p]:8.1f}" for p in PHASES)
              + f" {100 * other:8.1f}")


if __name__ == "__main__":
    main()
