"""The figures of a sweep: the final furrow radius (or any time-series column) against one swept
setting (``bifurcation.png``) or over two (``phase_diagram.png``), each run's outcome a marker."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from activeshell.analysis.plots import check_format
from activeshell.enums import FigureFormat, Outcome
from activeshell.io.config import ConfigError, read_config_data
from activeshell.io.results import TIMESERIES, read_timeseries
from activeshell.io.sweep_table import read_table


def plot_sweep(sweep_dir: str | Path, quantity: str = "furrow_radius",
               out: str | Path | None = None, fmt: FigureFormat | str = FigureFormat.PNG
               ) -> Path:
    """Redraw a finished sweep's figure from its sweep.csv (bifurcation over one swept key,
    phase_diagram over two), with the final value of any time-series column, as png, pdf or
    svg (default ``SWEEP_DIR/<figure>_<quantity>.<fmt>``)."""
    fmt = check_format(fmt)
    sweep_dir = Path(sweep_dir)
    rows = read_table(sweep_dir / "sweep.csv")
    columns = list(rows[0]) if rows else ["run"]
    keys = columns[: columns.index("run")]
    for r in rows:
        for k in keys:
            r[k] = float(r[k])
        r["run_dir"] = str(sweep_dir / r["run"])
    if not rows or len(keys) not in (1, 2):
        raise ConfigError(f"{sweep_dir / 'sweep.csv'} has {len(rows)} runs over {len(keys)} "
                          "keys: a sweep figure needs runs over one or two keys")
    config = next((Path(r["run_dir"]) / "config.toml" for r in rows
                   if (Path(r["run_dir"]) / "config.toml").exists()), None)
    data = read_config_data(config) if config else {}
    name = "bifurcation" if len(keys) == 1 else "phase_diagram"
    path = Path(out) if out else sweep_dir / f"{name}_{quantity}.{fmt}"
    if len(keys) == 1:
        plot_bifurcation(path, rows, keys[0], data, quantity, fmt)
    else:
        plot_phase_diagram(path, rows, keys, data, quantity, fmt)
    return path


def final_values(rows: list[dict], quantity: str = "furrow_radius") -> np.ndarray:
    """The last recorded value of the time-series column ``quantity`` of each run (NaN for a
    run that recorded none); the furrow radius is read from the table itself."""
    if quantity == "furrow_radius":
        return np.array([float(r["final_furrow_radius"]) if r.get("final_furrow_radius")
                         not in (None, "") else np.nan for r in rows])
    out = []
    for r in rows:
        path = Path(r["run_dir"]) / TIMESERIES
        series = read_timeseries(path) if path.exists() else {}
        if series and quantity not in series:
            raise ConfigError(f"no time-series column {quantity!r}; choose one of "
                              f"{', '.join(series)}")
        column = series.get(quantity, ())
        out.append(float(column[-1]) if len(column) else np.nan)
    return np.array(out)


#: sweep figures are talk-sized: 8 by 5.6 inches at 200 dots per inch, 1600 pixels wide
TALK_DPI = 200
TALK_STYLE = {"font.size": 14, "axes.labelsize": 16, "legend.fontsize": 12,
              "xtick.labelsize": 13, "ytick.labelsize": 13, "lines.markersize": 9}


def plot_bifurcation(path: Path, rows: list[dict], key: str, data: dict,
                     quantity: str = "furrow_radius",
                     fmt: FigureFormat | str = FigureFormat.PNG) -> None:
    """The final ``quantity`` (the furrow radius by default) against the parameter (divided
    by ζ0 for the over-activity), one marker per outcome; failed runs as red crosses on the
    axis. Talk-sized (1600 pixels wide as a png; pdf and svg are vector graphics)."""
    import matplotlib
    from matplotlib.figure import Figure

    label, scale = _axis_label(key, data)
    ok = [r for r in rows if not r["error"]]
    x = np.array([r[key] for r in ok]) / scale
    y = final_values(ok, quantity)
    outcome = np.array([r["outcome"] for r in ok])
    with matplotlib.rc_context(TALK_STYLE):
        fig = Figure(figsize=(8, 5.6))  # not pyplot: no backend chosen, no figure kept
        ax = fig.subplots()
        for name, marker, text in OUTCOME_MARKERS:
            sel = outcome == name
            if sel.any():
                ax.plot(x[sel], y[sel], marker, label=text)
        failed = [r for r in rows if r["error"]]
        if failed:
            floor = float(np.nanmin(y)) if np.isfinite(y).any() else 0.0
            ax.plot([r[key] / scale for r in failed], [floor] * len(failed), "x", color="r",
                    label=f"failed ({len(failed)})")
        ax.set_xlabel(label)
        ax.set_ylabel(f"final {quantity.replace('_', ' ')}")
        if rows:
            ax.legend()
        ax.grid(alpha=0.3)
        fig.tight_layout()
        fig.savefig(path, dpi=TALK_DPI, format=str(check_format(fmt)))


OUTCOME_MARKERS = ((Outcome.OPEN_AT_T_END, "o", "furrow open at t_end"),
                   (Outcome.STALLED, "v", "furrow stalled, open"),
                   (Outcome.THIN_SHELL_LIMIT, "^", "stopped at the thin-shell limit"),
                   (Outcome.STEP_AT_MINIMUM, "P", "stopped: the step fell to dt_min"),
                   (Outcome.DIVIDED, "s", "division completed"))


def _axis_label(key: str, data: dict) -> tuple[str, float]:
    """The axis label of ``key`` and the scale its values are divided by (ζ0 for δζ)."""
    basal = float(data.get("activity", {}).get("basal", 1.0))
    if key == "activity.overactivity" and basal:
        return "δζ/ζ0", basal
    return key, 1.0


def plot_phase_diagram(path: Path, rows: list[dict], keys: list[str], data: dict,
                       quantity: str = "furrow_radius",
                       fmt: FigureFormat | str = FigureFormat.PNG) -> None:
    """The final ``quantity`` over two parameters (colour), each run's outcome (marker).
    Talk-sized, as :func:`plot_bifurcation`."""
    import matplotlib
    from matplotlib.figure import Figure

    (xlabel, xs), (ylabel, ys) = (_axis_label(k, data) for k in keys)
    ok = [r for r in rows if not r["error"]]
    x = np.array([r[keys[0]] for r in ok]) / xs
    y = np.array([r[keys[1]] for r in ok]) / ys
    radius = final_values(ok, quantity)
    outcome = np.array([r["outcome"] for r in ok])
    with matplotlib.rc_context(TALK_STYLE):
        fig = Figure(figsize=(8, 6.4))
        ax = fig.subplots()
        for name, marker, label in OUTCOME_MARKERS:
            sel = outcome == name
            if sel.any():
                shown = ax.scatter(x[sel], y[sel], c=radius[sel], marker=marker, s=140,
                                   vmin=np.nanmin(radius), vmax=np.nanmax(radius),
                                   cmap="viridis", edgecolors="k", linewidths=0.6,
                                   label=label)
        failed = [r for r in rows if r["error"]]
        if failed:
            ax.scatter([r[keys[0]] / xs for r in failed], [r[keys[1]] / ys for r in failed],
                       marker="x", c="r", s=140, label="failed")
        if ok:
            fig.colorbar(shown, ax=ax, label=f"final {quantity.replace('_', ' ')}")
            ax.legend(fontsize=11, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2,
                      frameon=False)
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
        fig.tight_layout()
        fig.savefig(path, dpi=TALK_DPI, format=str(check_format(fmt)))
