"""Time one step (assembly + solve) on the paper's meshes; prints dofs, phase times, peak memory.

    python benchmarks/step.py            # all cases, default formulation (rayleighian)
    python benchmarks/step.py --quick    # only the two coarse full spheres
    python benchmarks/step.py --formulation virtual_power-paper
    python benchmarks/step.py --quick --lu   # rayleighian: PARDISO Cholesky against general LU
    python benchmarks/step.py --regulator    # time steps with and without a [regulator]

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


FORMULATIONS = {
    "rayleighian": {"formulation": "rayleighian"},
    "virtual_power-paper": {"formulation": "virtual_power", "coupling": "paper"},
    "virtual_power-symmetric": {"formulation": "virtual_power", "coupling": "symmetric"},
}


def general_lu_solver():
    """PARDISO forced to its general LU (mtype 11) on the full matrix, even when symmetric."""
    from activeshell.solver.linear import PardisoSolver

    class PardisoLU(PardisoSolver):
        name = "pardiso-lu"
        wants_upper = False

        def factor(self, A, symmetric):
            super().factor(A, False)

    return PardisoLU()


def run_case(shape: str, h: float, formulation: str, lu: bool = False) -> dict:
    import activeshell as ash
    from activeshell.solver.step import ShellSolver

    mesh = ash.sphere(1.0, h) if shape == "sphere" else ash.eighth_sphere(1.0, h)
    band = ash.make_activity("gaussian_band", basal=1.0, overactivity=20.0, width=0.15,
                             axis=(0.0, 1.0, 0.0))
    solver = ShellSolver(ash.Material(), ash.Terms(**FORMULATIONS[formulation]),
                         solver=general_lu_solver() if lu else "auto")
    out = {"shape": shape, "h": h, "formulation": formulation, "triangles": mesh.n_elements}
    for label, m in (("first", mesh), ("next", mesh.with_nodes(mesh.nodes * 1.001))):
        t0 = time.perf_counter()
        res = solver.solve(m, 0.02, band)
        out[label] = {"total": time.perf_counter() - t0, **res.timings}
    out["dofs"] = res.n_dofs
    out["solver"] = res.solver
    out["peak_rss_GB"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e6
    return out


#: steps of the cytokinesis example (BDF2, no remeshing) timed with and without a regulator
REGULATOR_CASES = [("eighth_sphere", 0.04), ("sphere", 0.06), ("axisymmetric", 0.008)]


def regulator_cost(shape: str, h: float, with_regulator: bool, steps: int = 24) -> dict:
    """Mean wall time of steps 4.. of the cytokinesis example on ``shape`` at ``h``; the
    regulator (diffusing, binding, with δζ = 0 so that the flow is the same) adds its update
    and its time-series columns."""
    from activeshell.io.config import load_config
    from activeshell.simulation import Simulation

    axi = shape == "axisymmetric"
    sets = [f"geometry.h={h}", "time.adaptive=false", f"time.t_end={0.04 * steps}",
            "remeshing.every=0", "remeshing.min_quality=0"]
    if not axi:
        sets.append(f'geometry.shape="{shape}"')
    if with_regulator:
        sets += ["regulator.diffusion=0.01", "regulator.k_on=1.0", "regulator.k_off=1.0",
                 'regulator.initial="1 + 0.1*z**2"']
    example = ("examples/cytokinesis_axisymmetric.toml" if axi
               else "examples/cytokinesis_eighth.toml")
    walls = []
    Simulation(load_config(example, sets)).run(
        None, (lambda record, row: walls.append(row["wall_time"]),), progress=False)
    return {"per_step": sum(walls[4:-1]) / len(walls[4:-1]), "steps": len(walls) - 5}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--formulation", default="rayleighian", choices=sorted(FORMULATIONS))
    parser.add_argument("--lu", action="store_true",
                        help="also time PARDISO's general LU on the same (symmetric) system")
    parser.add_argument("--regulator", action="store_true",
                        help="time stepper steps with and without a [regulator] section")
    parser.add_argument("--regulator-case", nargs=3, help=argparse.SUPPRESS)
    parser.add_argument("--case", nargs=2, metavar=("SHAPE", "H"), help=argparse.SUPPRESS)
    parser.add_argument("--force-lu", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.regulator_case:
        shape, h, on = args.regulator_case
        print(json.dumps(regulator_cost(shape, float(h), on == "1")))
        return
    if args.regulator:
        print(f"{'case':>24s} {'steps':>5s} {'without':>8s} {'with':>8s}  (s per step)  ratio")
        for shape, h in REGULATOR_CASES:
            times = {}
            for on in ("0", "1"):
                cmd = [sys.executable, __file__, "--regulator-case", shape, str(h), on]
                proc = subprocess.run(cmd, capture_output=True, text=True, check=True)
                times[on] = json.loads(proc.stdout.strip().splitlines()[-1])
            print(f"{shape + ' h=' + str(h):>24s} {times['1']['steps']:5d} "
                  f"{times['0']['per_step']:8.3f} {times['1']['per_step']:8.3f}"
                  f"{times['1']['per_step'] / times['0']['per_step']:20.3f}")
        return
    if args.case:
        print(json.dumps(run_case(args.case[0], float(args.case[1]), args.formulation,
                                  args.force_lu)))
        return
    cases = CASES[:2] if args.quick else CASES
    print(f"formulation: {args.formulation}")
    print(f"{'case':>20s} {'dofs':>8s} {'solver':>10s} | first step: {'total':>6s} | next step: "
          f"{'geom':>5s} {'asm':>5s} {'factor':>6s} {'solve':>5s} {'total':>6s} | peak GB")
    for shape, h in cases:
        factors = {}
        for lu in (False, True) if args.lu else (False,):
            cmd = [sys.executable, __file__, "--case", shape, str(h), "--formulation",
                   args.formulation] + (["--force-lu"] if lu else [])
            proc = subprocess.run(cmd, capture_output=True, text=True, check=True)
            r = json.loads(proc.stdout.strip().splitlines()[-1])
            n = r["next"]
            factors[lu] = n["factor"]
            print(f"{shape + ' h=' + str(h):>20s} {r['dofs']:8d} {r['solver']:>10s} | "
                  f"{r['first']['total']:18.2f} | {n['geometry']:16.2f} {n['assemble']:5.2f} "
                  f"{n['factor']:6.2f} {n['solve']:5.2f} {n['total']:6.2f} | "
                  f"{r['peak_rss_GB']:.2f}")
        if args.lu:
            print(f"{'':>20s} general LU / Cholesky factorisation time: "
                  f"{factors[True] / factors[False]:.2f}")


if __name__ == "__main__":
    main()
