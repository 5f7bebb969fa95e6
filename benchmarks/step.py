"""Time one step (assembly + solve) on the paper's meshes; prints dofs, phase times, peak memory.

    python benchmarks/step.py            # all cases
    python benchmarks/step.py --quick    # only the two coarse full spheres

Each case is run in a fresh process so peak memory is that case's own. The first step includes
the one-off work per mesh topology (CSR pattern, symbolic analysis); the second step on the same
topology (mesh moved slightly) is what a time step costs.
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time

CASES = [("sphere", 0.08), ("sphere", 0.04), ("sphere", 0.03), ("eighth_sphere", 0.02)]


def run_case(shape: str, h: float, coupling: str) -> dict:
    import activeshell as ash
    from activeshell.solver.step import ShellSolver

    mesh = ash.sphere(1.0, h) if shape == "sphere" else ash.eighth_sphere(1.0, h)
    band = ash.make_activity("gaussian_band", basal=1.0, overactivity=20.0, width=0.15,
                             axis=(0.0, 1.0, 0.0))
    solver = ShellSolver(ash.Material(), ash.Terms(coupling=coupling))
    out = {"shape": shape, "h": h, "coupling": coupling, "triangles": mesh.n_elements}
    for label, m in (("first", mesh), ("next", mesh.with_nodes(mesh.nodes * 1.001))):
        t0 = time.perf_counter()
        res = solver.solve(m, 0.02, band)
        out[label] = {"total": time.perf_counter() - t0, **res.timings}
    out["dofs"] = res.n_dofs
    out["solver"] = res.solver
    out["peak_rss_GB"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e6
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--coupling", default="paper", choices=["paper", "symmetric"])
    parser.add_argument("--case", nargs=2, metavar=("SHAPE", "H"), help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.case:
        print(json.dumps(run_case(args.case[0], float(args.case[1]), args.coupling)))
        return
    cases = CASES[:2] if args.quick else CASES
    print(f"{'case':>20s} {'dofs':>8s} {'solver':>8s} | first step: {'total':>6s} | next step: "
          f"{'geom':>5s} {'asm':>5s} {'factor':>6s} {'solve':>5s} {'total':>6s} | peak GB")
    for shape, h in cases:
        proc = subprocess.run([sys.executable, __file__, "--case", shape, str(h),
                               "--coupling", args.coupling],
                              capture_output=True, text=True, check=True)
        r = json.loads(proc.stdout.strip().splitlines()[-1])
        n = r["next"]
        print(f"{shape + ' h=' + str(h):>20s} {r['dofs']:8d} {r['solver']:>8s} | "
              f"{r['first']['total']:18.2f} | {n['geometry']:16.2f} {n['assemble']:5.2f} "
              f"{n['factor']:6.2f} {n['solve']:5.2f} {n['total']:6.2f} | {r['peak_rss_GB']:.2f}")


if __name__ == "__main__":
    main()
