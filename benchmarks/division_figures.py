"""The paper's division diagrams under the neck model, from finished sweep directories.

    python benchmarks/division_figures.py SWEEP [SWEEP ...] [--grid GRID] [--name NAME]

Each SWEEP is an ``activeshell sweep`` directory over ``activity.overactivity`` (a bisection
or a ``--param`` list) of one cell. Prints one line per run (δζ, outcome, final time, final
furrow radius), the bracket of the threshold δζ_c (the largest δζ that does not divide and
the smallest that does), and writes:

* docs/figures/NAME_furrow_radius.png: the furrow radius against time, one curve per δζ
  (the paper's Fig. FurrowRadius);
* docs/figures/NAME_threshold.png: the final furrow radius against δζ/ζ0, marked by outcome
  (Fig. Furrow_threshold).

``--curves`` limits the first figure to some of the sweeps. ``--grid`` is a sweep over
``activity.overactivity`` and ``material.bending_rigidity``; for each k_b it prints the
outcomes by δζ and the bracket of δζ_c.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from activeshell.analysis.sweep_plots import OUTCOME_MARKERS
from activeshell.enums import StopReason
from activeshell.io.results import read_manifest, read_timeseries
from activeshell.io.sweep_table import read_table

DELTA = "activity.overactivity"
RIGIDITY = "material.bending_rigidity"
def read_sweep(path: Path) -> list[dict]:
    """The rows of a sweep's sweep.csv, with the swept values as floats, each run read as it
    stands now (a run extended by ``activeshell resume --set time.t_end=...`` after the
    sweep has its new outcome, final time and radius)."""
    rows = read_table(path / "sweep.csv")
    for row in rows:
        for key in (DELTA, RIGIDITY):
            if row.get(key) not in (None, ""):
                row[key] = float(row[key])
        row["path"] = path / row["run"]
        series = read_timeseries(row["path"])
        row["outcome"] = str(StopReason(read_manifest(row["path"])["stop_reason"]).outcome)
        row["final_time"] = float(series["time"][-1])
        row["final_furrow_radius"] = float(series["furrow_radius"][-1])
    return rows


def _finish(fig, ax, xlabel: str, ylabel: str, path: str, legend_size: int) -> None:
    """Labels, legend and grid of a figure, saved to ``path``."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.legend(fontsize=legend_size)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def bracket(rows: list[dict]) -> tuple[float, float]:
    """(largest δζ that does not divide below the smallest that does, that smallest)."""
    divided = [r[DELTA] for r in rows if r["outcome"] == "divided"]
    if not divided:
        return float("nan"), float("nan")
    high = min(divided)
    below = [r[DELTA] for r in rows if r["outcome"] != "divided" and r[DELTA] < high]
    return (max(below) if below else float("nan")), high


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("sweeps", nargs="+", type=Path)
    parser.add_argument("--curves", type=Path, nargs="+",
                        help="the sweeps whose furrow curves are drawn (default: all)")
    parser.add_argument("--grid", type=Path)
    parser.add_argument("--name", default="division")
    args = parser.parse_args()
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = sorted((r for s in args.sweeps for r in read_sweep(s)), key=lambda r: r[DELTA])
    print(f"{'δζ':>8} {'outcome':>17} {'t_final':>9} {'r_final':>8}")
    for r in rows:
        print(f"{r[DELTA]:8.4f} {r['outcome']:>17} {r['final_time']:9.3f} "
              f"{r['final_furrow_radius']:8.4f}")
    low, high = bracket(rows)
    print(f"threshold of division: {low:.4f} < δζ_c <= {high:.4f}")

    fig, ax = plt.subplots(figsize=(6, 4))
    cmap = plt.get_cmap("viridis")
    curves = sorted((r for s in (args.curves or args.sweeps) for r in read_sweep(s)),
                    key=lambda r: r[DELTA])
    shown = curves if len(curves) <= 16 else curves[:: max(1, len(curves) // 16)]
    for i, r in enumerate(shown):
        ts = read_timeseries(r["path"])
        ax.plot(ts["time"], ts["furrow_radius"], color=cmap(i / max(1, len(shown) - 1)),
                label=f"δζ = {r[DELTA]:.4g} ({r['outcome']})")
    ax.axhline(0.06, color="k", lw=0.8, ls=":")
    _finish(fig, ax, "time", "furrow radius", f"docs/figures/{args.name}_furrow_radius.png", 7)

    fig, ax = plt.subplots(figsize=(6, 4))
    for outcome, marker, text in OUTCOME_MARKERS:
        sel = [r for r in rows if r["outcome"] == outcome]
        if sel:
            ax.plot([r[DELTA] for r in sel], [r["final_furrow_radius"] for r in sel], marker,
                    ls="", label=text)
    if np.isfinite(high):
        ax.axvspan(low, high, color="0.85", label="δζ_c")
    _finish(fig, ax, "δζ/ζ0", "final furrow radius", f"docs/figures/{args.name}_threshold.png",
            8)

    if args.grid:
        grid = read_sweep(args.grid)
        for k_b in sorted({r[RIGIDITY] for r in grid}):
            sel = sorted((r for r in grid if r[RIGIDITY] == k_b), key=lambda r: r[DELTA])
            low, high = bracket(sel)
            cells = ", ".join(f"{r[DELTA]:g}: {r['outcome'] or 'FAILED'}"
                              + (f" t = {r['final_time']:.2f}" if r["outcome"] == "divided"
                                 else f" r = {r['final_furrow_radius']:.3f}")
                              for r in sel)
            print(f"k_b = {k_b:g}: δζ_c in ({low:g}, {high:g}]; {cells}")


if __name__ == "__main__":
    main()
