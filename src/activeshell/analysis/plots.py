"""Matplotlib figures of a run's time series (``activeshell plot RUN_DIR``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from activeshell.activity import GaussianBand
from activeshell.enums import FigureFormat
from activeshell.errors import ActiveShellError
from activeshell.io.config import Config, load_run_config
from activeshell.io.results import TIMESERIES, read_manifest, read_timeseries

#: (columns, axis label, legend labels) of the standard panels
PANELS = [
    (("volume",), "volume $V$", None),
    (("pressure",), "pressure $P$", None),
    (("thickness_mean", "thickness_min", "thickness_max"), "thickness $T$",
     ("mean", "min", "max")),
    (("D_stretch", "D_bend", "D_shear"), "dissipation", ("$D_s$", "$D_b$", "shear")),
    (("bending_dissipation_share",), "$D_b/(D_s + D_b)$", None),
    (("P_contractility", "P_turnover", "P_active_bending"), "power input",
     ("contractility", "turnover", "active bending")),
]
#: series with at most this many rows are drawn with a marker at every row
MARKED_ROWS = 40
#: line styles of the curves of one panel, in order
LINE_STYLES = ("-", "--", ":")
#: panels that mean something only for a band of over-activity (a division)
DIVISION_PANELS = [
    (("furrow_radius",), "furrow radius", None),
    (("turnover_power_share",), "$P_t/(P_t + P_c)$", None),
]


def _run_config(run_dir: Path) -> Config | None:
    """The run's resolved configuration; None if it cannot be read (a plot is drawn anyway)."""
    try:
        return load_run_config(run_dir / "config.toml")
    except Exception:  # noqa: BLE001 - a title is not worth failing a plot for
        return None


def _status(run_dir: Path) -> str:
    """How the run stands: its status and, once it has ended, why."""
    try:
        m = read_manifest(run_dir)
    except ActiveShellError:
        return "status unknown"
    reason = m.get("stop_reason")
    return f"{m.get('status', 'status unknown')}" + (f" ({reason})" if reason else "")


def _title(run_dir: Path) -> str:
    """The run's name, how it stands, and its key parameters, from its resolved config."""
    cfg = _run_config(run_dir)
    if cfg is None:
        return f"{run_dir.name}: {_status(run_dir)}"
    act = cfg.activity
    parts = [f"{cfg.model.formulation}", f"{cfg.geometry.shape} h = {cfg.geometry.h:g}",
             f"ζ₀ = {act.basal:g}"]
    if isinstance(act, GaussianBand):
        parts += [f"δζ = {act.overactivity:g}", f"w = {act.width:g}"]
    parts.append(f"volume {cfg.volume.mode}")
    return f"{run_dir.name}: {_status(run_dir)}\n" + ", ".join(parts)


def _is_band(run_dir: Path) -> bool:
    """Whether the run's activity is a band of over-activity (a division)."""
    cfg = _run_config(run_dir)
    return cfg is not None and isinstance(cfg.activity, GaussianBand)


def panels_for(run_dir: Path, data: dict[str, np.ndarray]) -> list[tuple]:
    """The panels that mean something for this run (the furrow ones only for a band)."""
    return [p for p in PANELS + (DIVISION_PANELS if _is_band(run_dir) else [])
            if all(k in data for k in p[0])]


def _draw_panel(ax, t: np.ndarray, data: dict, keys, label: str, legend) -> None:
    """One panel: the columns ``keys`` against time; a conserved quantity is drawn as a flat
    line at its value (no 1e-12 offset axis)."""
    from matplotlib.ticker import ScalarFormatter

    marker = "o" if t.size <= MARKED_ROWS else None   # a short run shows its points
    for i, key in enumerate(keys):
        # overlapping curves (a uniform thickness has mean = min = max) stay apart by style
        ax.plot(t, data[key], label=legend[i] if legend else None, marker=marker,
                markersize=4, ls=LINE_STYLES[i % len(LINE_STYLES)], lw=2.2 - 0.5 * i)
    values = np.concatenate([data[k] for k in keys])
    span = float(np.ptp(values))
    if span <= 1e-9 * max(float(np.abs(values).max()), 1e-300):
        centre = float(values.mean())
        pad = 0.05 * abs(centre) if centre else 1.0
        ax.set_ylim(centre - pad, centre + pad)
    formatter = ScalarFormatter(useOffset=False)
    formatter.set_powerlimits((-3, 4))
    ax.yaxis.set_major_formatter(formatter)
    ax.set_ylabel(label)
    if legend:
        ax.legend()
    ax.grid(alpha=0.3)


def plot_run(run_dir: str | Path, out: str | Path | None = None,
             fmt: FigureFormat | str = FigureFormat.PNG) -> Path:
    """Draw the standard panels of a run (default ``RUN_DIR/timeseries.<fmt>``; png, pdf or
    svg). The furrow panels appear only for a band of over-activity; a conserved volume is
    drawn flat with a readable axis."""
    import matplotlib
    from matplotlib.figure import Figure

    try:
        fmt = FigureFormat(fmt)
    except ValueError:
        raise ValueError(f"unknown format {fmt!r}; choose one of {', '.join(FigureFormat)}"
                         ) from None
    run_dir = Path(run_dir)
    data = read_timeseries(run_dir)
    if not len(data.get("time", ())):
        raise ValueError(f"{run_dir / TIMESERIES} has no rows")
    t = data["time"]
    panels = panels_for(run_dir, data)
    ncols = 2
    nrows = (len(panels) + 1) // ncols
    # a Figure of its own (not pyplot): no backend is chosen and no figure is kept
    with matplotlib.rc_context({"font.size": 12, "axes.labelsize": 13, "legend.fontsize": 10}):
        fig = Figure(figsize=(11, 3.0 * nrows))
        axes = fig.subplots(nrows, ncols, sharex=True, squeeze=False)
        for ax, (keys, label, legend) in zip(axes.ravel(), panels, strict=False):
            _draw_panel(ax, t, data, keys, label, legend)
        for ax in axes.ravel()[len(panels):]:
            ax.set_visible(False)
        for ax in axes.ravel()[-ncols:]:
            ax.set_xlabel("time $t$")
        fig.suptitle(_title(run_dir))
        fig.tight_layout()
        out = Path(out) if out else run_dir / f"timeseries.{fmt}"
        fig.savefig(out, dpi=150, format=fmt)
    return out
