"""Wall time of the bundled examples end to end and per step (each in a fresh process).

    python benchmarks/examples.py                       # hypo-osmotic: eighth h=0.02, full h=0.04
    python benchmarks/examples.py hyper_osmotic_eighth  # any bundled example by name
    python benchmarks/examples.py cytokinesis_eighth cytokinesis

Prints the dofs of the initial mesh, the steps, the wall time end to end (fresh process, mesh
generation included), the time per step, the share of the run loop spent remeshing, how the run
ended and at which simulated time.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

DEFAULT = ["hypo_osmotic_eighth", "hypo_osmotic"]


def main() -> None:
    names = sys.argv[1:] or DEFAULT
    print(f"{'example':>22s} {'dofs':>8s} {'steps':>6s} {'wall [s]':>9s} {'per step [s]':>13s}"
          f" {'remesh':>7s} {'solver':>8s} {'t_final':>8s}  status")
    for name in names:
        with tempfile.TemporaryDirectory() as tmp:
            out = Path(tmp) / "run"
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-m", "activeshell.cli", "run",
                            f"examples/{name}.toml", "--out", str(out), "--quiet"],
                           check=True, stdout=subprocess.DEVNULL)
            wall = time.perf_counter() - t0
            m = json.loads((out / "manifest.json").read_text())
        remesh = m["timings"].get("remesh", 0.0) / max(m.get("wall_time", wall), 1e-9)
        print(f"{name:>22s} {m['n_dofs']:8d} {m['steps']:6d} {wall:9.1f} "
              f"{wall / max(m['steps'], 1):13.2f} {100 * remesh:6.1f}% {m['solver']:>8s} "
              f"{m.get('final_time', float('nan')):8.4f}  {m['status']}")


if __name__ == "__main__":
    main()
