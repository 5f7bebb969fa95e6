"""Time one step (assembly + solve) on the paper's meshes; prints dofs, phase times, peak memory.

    python benchmarks/step.py            # all cases, default formulation (rayleighian)
    python benchmarks/step.py --quick    # only the two coarse full spheres
    python benchmarks/step.py --formulation virtual_power-paper
    python benchmarks/step.py --quick --lu   # rayleighian: PARDISO Cholesky against general LU
    python benchmarks/step.py --regulator    # time steps with and without a [regulator]
    python benchmarks/step.py --confinement  # time steps with and without a [confinement]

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
    from activeshell.solver.discretisation.triangulated import ShellSolver

    mesh = ash.sphere(1.0, h) if shape == "sphere" else ash.eighth_sphere(1.0, h)
    band = ash.make_activity("gaussian_band", basal=1.0, overactivity=20.0, width=0.15,
                             axis=(0.0, 1.0, 0.0))
    solver = ShellSolver(ash.Material(), ash.Terms(**FORMULATIONS[formulation]),
                         solver=general_lu_solver() if lu else "auto")
    out = {"shape": shape, "h": h, "formulation": formulation, "triangles": mesh.n_elements}
    for label, m in (("first", mesh), ("next", mesh.with_nodes(mesh.nodes * 1.001))):
        t0 = time.perf_counter()
        res = solver.solve(ash.SolveRequest(m, 0.02, band))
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
    return _per_step(example, sets)


#: the plate-compression examples, timed in contact with and without the [confinement]
CONFINEMENT_CASES = [("plate_compression_eighth", 0.05), ("plate_compression_axisymmetric", 0.01)]


def confinement_cost(example: str, h: float, with_confinement: bool, steps: int = 30) -> dict:
    """Mean wall time of steps 4.. of a plate-compression example (the plates reach the cell
    at step 2, so every timed step is in contact), and the same steps of the same
    configuration without its ``[confinement]`` (the free cell at rest)."""
    sets = [f"geometry.h={h}", f"time.t_end={0.1 * steps}", "output.fields_every=0"]
    return _per_step(f"examples/{example}.toml", sets, keep_confinement=with_confinement)


def _per_step(example: str, sets: list[str], keep_confinement: bool = True) -> dict:
    """Mean wall time of the steps 4.. of ``example`` with ``sets`` (and the mean number of
    contact solves a step took, 1 without a confinement)."""
    from activeshell.io.config import load_config
    from activeshell.simulation import Simulation

    config = load_config(example, sets)
    if not keep_confinement:
        config = config.model_copy(update={"confinement": None})
    rows = []
    Simulation(config).run(
        None, (lambda record, row: rows.append(row),), progress=False)
    timed = rows[4:-1]
    return {"per_step": sum(r["wall_time"] for r in timed) / len(timed), "steps": len(timed),
            "solves": sum(r.get("contact_solves", 1.0) for r in timed) / len(timed)}


def _with_and_without(flag: str, cases, label: str) -> None:
    """Print the per-step time of each case without and with the feature, in fresh
    processes."""
    print(f"{'case':>36s} {'steps':>5s} {'without':>8s} {'with':>8s}  (s per step)  ratio"
          f"  solves/step")
    for case, h in cases:
        times = {}
        for on in ("0", "1"):
            cmd = [sys.executable, __file__, flag, case, str(h), on]
            proc = subprocess.run(cmd, capture_output=True, text=True, check=True)
            times[on] = json.loads(proc.stdout.strip().splitlines()[-1])
        print(f"{case + ' h=' + str(h):>36s} {times['1']['steps']:5d} "
              f"{times['0']['per_step']:8.3f} {times['1']['per_step']:8.3f}"
              f"{times['1']['per_step'] / times['0']['per_step']:20.3f}"
              f"{times['1']['solves']:13.2f}")
    print(f"({label})")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--formulation", default="rayleighian", choices=sorted(FORMULATIONS))
    parser.add_argument("--lu", action="store_true",
                        help="also time PARDISO's general LU on the same (symmetric) system")
    parser.add_argument("--regulator", action="store_true",
                        help="time stepper steps with and without a [regulator] section")
    parser.add_argument("--regulator-case", nargs=3, help=argparse.SUPPRESS)
    parser.add_argument("--confinement", action="store_true",
                        help="time stepper steps with and without a [confinement] section")
    parser.add_argument("--confinement-case", nargs=3, help=argparse.SUPPRESS)
    parser.add_argument("--case", nargs=2, metavar=("SHAPE", "H"), help=argparse.SUPPRESS)
    parser.add_argument("--force-lu", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.regulator_case:
        shape, h, on = args.regulator_case
        print(json.dumps(regulator_cost(shape, float(h), on == "1")))
        return
    if args.confinement_case:
        example, h, on = args.confinement_case
        print(json.dumps(confinement_cost(example, float(h), on == "1")))
        return
    if args.regulator:
        _with_and_without("--regulator-case", REGULATOR_CASES, "with: a [regulator] section")
        return
    if args.confinement:
        _with_and_without("--confinement-case", CONFINEMENT_CASES,
                          "with: the plates in contact; without: no [confinement]")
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
