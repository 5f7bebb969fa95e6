"""Matplotlib figures of a run's time series (``activeshell plot RUN_DIR``)."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

PANELS = [
    ("volume", "volume V"),
    ("pressure", "pressure P"),
    (("thickness_mean", "thickness_min", "thickness_max"), "thickness T"),
    (("D_stretch", "D_bend", "D_shear"), "dissipation"),
    ("bending_dissipation_share", "D_b / (D_s + D_b)"),
    (("P_contractility", "P_turnover", "P_active_bending"), "power input"),
]


def read_timeseries(run_dir: str | Path) -> dict[str, np.ndarray]:
    """Columns of ``timeseries.csv`` as arrays."""
    path = Path(run_dir) / "timeseries.csv"
    with path.open() as f:
        rows = list(csv.DictReader(f))
    if not rows:
        raise ValueError(f"{path} has no rows")
    return {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}


def plot_run(run_dir: str | Path, out: str | Path | None = None) -> Path:
    """Draw the standard panels of a run into a PNG (default ``RUN_DIR/timeseries.png``)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    data = read_timeseries(run_dir)
    t = data["time"]
    panels = [p for p in PANELS if all(k in data for k in np.atleast_1d(p[0]))]
    extra = [k for k in ("furrow_radius", "turnover_power_share") if k in data]
    panels += [(k, k.replace("_", " ")) for k in extra]
    ncols = 2
    nrows = (len(panels) + 1) // ncols
    fig, axes = plt.subplots(nrows, ncols, figsize=(10, 2.8 * nrows), sharex=True)
    for ax, (keys, label) in zip(axes.ravel(), panels, strict=False):
        for key in np.atleast_1d(keys):
            ax.plot(t, data[key], label=key)
        ax.set_ylabel(label)
        if np.ndim(keys):
            ax.legend(fontsize=7)
        ax.grid(alpha=0.3)
    for ax in axes.ravel()[len(panels):]:
        ax.set_visible(False)
    for ax in axes.ravel()[-ncols:]:
        ax.set_xlabel("time")
    fig.suptitle(str(Path(run_dir).name))
    fig.tight_layout()
    out = Path(out) if out else Path(run_dir) / "timeseries.png"
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return out
