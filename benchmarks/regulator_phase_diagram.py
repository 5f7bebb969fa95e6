"""The self-organised patterns of the regulator (docs/model.md §9.2), from a finished sweep.

    python benchmarks/regulator_phase_diagram.py SWEEP [SWEEP ...] [--name NAME]

Each SWEEP is an ``activeshell sweep`` directory over ``regulator.overactivity`` (δζ) and
``regulator.diffusion`` (D) of an axisymmetric cell (the sweep command is in the header of
``examples/self_organised_phase_diagram.toml``). For each run it reads the frames and
classifies the profile of c along the meridian:

* when the pattern first stands out — (max c − min c) / mean c reaches 1 — the maxima of c
  (prominence at least a fifth of the range) at the poles are *caps* and the others *rings*;
* a run whose pattern never stands out by its end is *uniform* if the pattern decayed below
  its seed, else *slow* (still growing at t_end);

and prints one line per run: δζ, D, the Péclet number Pe = δζ R²/(μ D), the time the pattern
stood out, its caps and rings, the pattern at the end, and how the run ended. It writes
docs/figures/NAME.png: the diagram in (D, δζ), one marker per kind of first pattern.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from scipy.signal import find_peaks

from activeshell.enums import StopReason
from activeshell.io.results import read_run
from activeshell.io.sweep_table import read_table
from activeshell.solver.cells.axisymmetric import OUTPUT_SECTORS

DELTA, DIFFUSION = "regulator.overactivity", "regulator.diffusion"
STANDS_OUT = 1.0   # (max c - min c) / mean c at which a pattern has formed
POLE = 0.02        # a maximum within this fraction of the arc from a pole is a cap


def meridian_profile(frame) -> tuple[np.ndarray, np.ndarray]:
    """The fraction of arc length from the north pole and c along the meridian of an
    axisymmetric run's frame (its surface of revolution is stored meridian node by node)."""
    ring = 2 * OUTPUT_SECTORS  # the surface nodes of one meridian node
    meridian, c = frame.nodes[::ring], frame.node["c"][::ring]
    s = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(meridian[:, 0]),
                                                  np.diff(meridian[:, 2])))])
    return s / s[-1], c


def contrast(c: np.ndarray) -> float:
    return float((c.max() - c.min()) / c.mean())


def maxima(s: np.ndarray, c: np.ndarray, mirrored: bool) -> tuple[int, int]:
    """``(caps, rings)`` of the whole cell: the maxima of c, the profile reflected at both
    ends (a pole, or the equator of a mirrored meridian, whose other maxima count twice)."""
    n = c.size
    extended = np.concatenate([c[:0:-1], c, c[-2::-1]])
    peaks, _ = find_peaks(extended, prominence=0.2 * (c.max() - c.min()))
    peaks = peaks - (n - 1)
    peaks = peaks[(peaks >= 0) & (peaks < n)]
    at_pole = (s[peaks] < POLE) | (~mirrored & (s[peaks] > 1.0 - POLE))
    at_mirror = mirrored & (s[peaks] > 1.0 - POLE)
    caps = int(at_pole.sum()) * (2 if mirrored else 1)
    rings = int(at_mirror.sum()) + int((~at_pole & ~at_mirror).sum()) * (2 if mirrored else 1)
    return caps, rings


def family(caps: int, rings: int) -> str:
    """The diagram's class of a pattern: caps only, one ring, or several maxima."""
    if rings == 0:
        return "caps only"
    return "one ring" if caps + rings == 1 else "several maxima"


def describe(caps: int, rings: int) -> str:
    parts = ([f"{rings} ring" + ("s" if rings > 1 else "")] if rings else []) + (
        [f"{caps} cap" + ("s" if caps > 1 else "")] if caps else [])
    return " + ".join(parts) or "none"


def classify(path: Path) -> dict:
    """The first pattern, the last one and how the run ended."""
    run = read_run(path)
    mirrored = bool(run.config.geometry.mirror)
    first = None
    for frame in run.frames:
        s, c = meridian_profile(frame)
        if contrast(c) >= STANDS_OUT:
            first = (frame.time, *maxima(s, c, mirrored))
            break
    s, c = meridian_profile(run.frames[-1])
    seed = contrast(meridian_profile(run.frames[0])[1])
    last = maxima(s, c, mirrored) if contrast(c) >= STANDS_OUT else None
    if first is None:
        kind = label = "uniform" if contrast(c) < seed else "slow"
    else:
        kind, label = describe(*first[1:]), family(*first[1:])
    return dict(kind=kind, family=label, formed=None if first is None else first[0],
                last="-" if last is None else describe(*last), end_time=run.frames[-1].time,
                reason=str(StopReason(run.manifest["stop_reason"])))


MARKERS = {"uniform": ("o", "0.6"), "slow": ("o", "none"), "caps only": ("^", "C1"),
           "one ring": ("s", "C0"), "several maxima": ("D", "C2")}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("sweeps", type=Path, nargs="+")
    parser.add_argument("--name", default="regulator_phase_diagram")
    args = parser.parse_args()
    rows = []
    for sweep in args.sweeps:
        if not (sweep / "sweep.csv").is_file():
            parser.error(f"{sweep} has no sweep.csv: not a finished activeshell sweep")
        rows += [dict(row, run=sweep / row["run"]) for row in read_table(sweep / "sweep.csv")]
    print(f"{'δζ':>6} {'D':>7} {'Pe':>8}  {'formed':>6}  {'first pattern':<18} "
          f"{'at the end':<18} end")
    points = []
    for row in rows:
        delta, diffusion = float(row[DELTA]), float(row[DIFFUSION])
        found = classify(row["run"])
        formed = "-" if found["formed"] is None else f"{found['formed']:.2f}"
        print(f"{delta:6g} {diffusion:7g} {delta / diffusion:8.4g}  {formed:>6}  "
              f"{found['kind']:<18} {found['last']:<18} {found['reason']} at "
              f"t = {found['end_time']:.3g}")
        points.append((diffusion, delta, found["family"], found["kind"]))
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.0, 4.2))
    for label, (marker, colour) in MARKERS.items():
        d = np.array([(x, y) for x, y, k, _ in points if k == label])
        if d.size:
            ax.scatter(d[:, 0], d[:, 1], marker=marker, s=60, label=label,
                       facecolors=colour, edgecolors="k")
    for x, y, label, kind in points:
        if label == "several maxima":
            ax.annotate(kind, (x, y), textcoords="offset points", xytext=(0, 7),
                        ha="center", fontsize=6)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("regulator diffusivity D (R²/τ)")
    ax.set_ylabel("overactivity δζ")
    ax.set_title("first pattern of c from a smooth random seed", fontsize=10)
    ax.set_ylim(0.8 * min(y for _, y, _, _ in points), 1.4 * max(y for _, y, _, _ in points))
    ax.legend(fontsize=8, loc="center left", bbox_to_anchor=(1.02, 0.5))
    ax.grid(alpha=0.3, which="both")
    fig.tight_layout()
    out = Path("docs/figures") / f"{args.name}.png"
    fig.savefig(out, dpi=110)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
