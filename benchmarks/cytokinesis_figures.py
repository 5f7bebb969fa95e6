"""Cytokinesis figures and figures of merit from finished run directories.

    python benchmarks/cytokinesis_figures.py FULL_RUN EIGHTH_RUN [NAME]

Prints the largest gap between the two furrow-radius curves (the eighth-sphere curve is
interpolated at the full-sphere times), the peak turnover share of active power, the last
time and furrow radius of each run and why it stopped. Writes docs/figures/NAME_furrow.png
(furrow radius, turnover share P_t/(P_t + P_c), furrow thickness and T·κ over time) and
NAME_thickness.png / NAME_activity.png (renders of the full-sphere run at four times).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from activeshell.analysis.plots import read_timeseries
from activeshell.analysis.render import render_run


def main() -> None:
    full, eighth = Path(sys.argv[1]), Path(sys.argv[2])
    name = sys.argv[3] if len(sys.argv) > 3 else "cytokinesis"
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    runs = {"full sphere": full, "eighth sphere": eighth}
    data = {label: read_timeseries(path) for label, path in runs.items()}
    for label, path in runs.items():
        m = json.loads((path / "manifest.json").read_text())
        d = data[label]
        print(f"{label}: {m['status']} ({m.get('stop_reason', '')}), t = {d['time'][-1]:.4f}, "
              f"furrow radius {d['furrow_radius'][-1]:.4f}, {len(d['time'])} rows, "
              f"wall {m.get('wall_time', float('nan')):.0f} s")
    a, b = data["full sphere"], data["eighth sphere"]
    t_common = a["time"][a["time"] <= b["time"][-1]]
    gap = np.abs(np.interp(t_common, b["time"], b["furrow_radius"])
                 - np.interp(t_common, a["time"], a["furrow_radius"]))
    i = int(np.argmax(gap))
    rel = gap[i] / np.interp(t_common[i], a["time"], a["furrow_radius"])
    print(f"largest furrow-radius gap full vs eighth: {gap[i]:.4g} ({100 * rel:.2f} %) at "
          f"t = {t_common[i]:.3f} (compared up to t = {t_common[-1]:.3f})")
    for label, d in data.items():
        share = d["turnover_power_share"]
        j = int(np.nanargmax(share))
        print(f"{label}: turnover share P_t/(P_t+P_c) max {share[j]:.3f} at t = {d['time'][j]:.3f}"
              f", final {share[-1]:.3f}")

    fig, ax = plt.subplots(1, 4, figsize=(16, 3.4))
    for label, d in data.items():
        ax[0].plot(d["time"], d["furrow_radius"], label=label)
        ax[1].plot(d["time"], d["turnover_power_share"], label=label)
        ax[2].plot(d["time"], d["furrow_thickness"], label=label)
        ax[3].plot(d["time"], d["thickness_curvature_max"], label=label)
    for a_, lab in zip(ax, ("furrow radius", "P_t / (P_t + P_c)", "furrow thickness",
                            "max T·κ"), strict=True):
        a_.set_xlabel("time")
        a_.set_ylabel(lab)
        a_.grid(alpha=0.3)
    ax[0].legend()
    fig.tight_layout()
    figures = Path(__file__).resolve().parents[1] / "docs" / "figures"
    figures.mkdir(parents=True, exist_ok=True)
    fig.savefig(figures / f"{name}_furrow.png", dpi=120)
    print(f"wrote {figures / f'{name}_furrow.png'}")
    for field in ("thickness", "activity"):
        out = render_run(full, field, 4, figures / f"{name}_{field}.png")
        print(f"wrote {out}")


if __name__ == "__main__":
    main()
