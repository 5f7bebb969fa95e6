"""Hyper-osmotic shock figures from a finished run directory.

    python benchmarks/hyper_figures.py RUN_DIR [NAME]

Writes docs/figures/NAME_shares.png (bending-dissipation share and active-bending share over time)
and docs/figures/NAME_shape.png (render coloured by thickness), and prints the peaks.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from activeshell.analysis.plots import read_timeseries
from activeshell.analysis.render import render_run


def main() -> None:
    run = Path(sys.argv[1])
    name = sys.argv[2] if len(sys.argv) > 2 else "hyper"
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    d = read_timeseries(run)
    t, share, active = d["time"], d["bending_dissipation_share"], d["active_bending_share"]
    fig, ax = plt.subplots(1, 3, figsize=(13, 3.4))
    ax[0].plot(t, d["volume"])
    ax[0].set_ylabel("volume")
    ax[1].plot(t, share)
    ax[1].set_ylabel("D_b / (D_s + D_b)")
    ax[2].semilogy(t, np.abs(active))
    ax[2].set_ylabel("|active bending power| / power input")
    for a in ax:
        a.set_xlabel("time")
        a.grid(alpha=0.3)
    fig.tight_layout()
    Path("docs/figures").mkdir(parents=True, exist_ok=True)
    fig.savefig(f"docs/figures/{name}_shares.png", dpi=110)
    render_run(run, "thickness", 4, f"docs/figures/{name}_shape.png")
    late = t > 0.2  # skip the relaxation of the initial seed
    i = np.argmax(share * late)
    print(f"{name}: max bending share {share[late].max():.3f} at t = {t[i]:.2f}; "
          f"max |active bending share| {np.abs(active).max():.2e}; "
          f"max radius spread {d['radius_spread'].max():.3f}; "
          f"pressure min {d['pressure'].min():.3f}; "
          f"final V/V0 {d['volume'][-1] / d['volume'][0]:.4f}")


if __name__ == "__main__":
    main()
