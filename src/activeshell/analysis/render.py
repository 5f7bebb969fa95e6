"""Off-screen renders of field frames with PyVista (``activeshell render RUN_DIR``).

P2 triangles are split into four flat ones for display; reduced domains are mirrored across
their symmetry planes so the whole cell is shown.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from activeshell.geometry.mirror import reflect_copies
from activeshell.geometry.symmetry import planes_from_rows
from activeshell.io.fields import read_frame as load_frame


def _flat_triangles(tri6: np.ndarray) -> np.ndarray:
    v0, v1, v2, m12, m20, m01 = tri6.T
    return np.concatenate([np.stack(t, 1) for t in ((v0, m01, m20), (m01, v1, m12),
                                                    (m20, m12, v2), (m01, m12, m20))])


def _label_format(lo: float, hi: float, ticks: int = 5) -> str:
    """A printf format whose labels of ``ticks`` evenly spaced values from lo to hi differ."""
    step = (hi - lo) / max(ticks - 1, 1)
    big = max(abs(lo), abs(hi))
    if step <= 0 or big == 0:
        return "%.3g"
    if big >= 1e4 or big < 1e-3:
        digits = max(1, int(math.ceil(math.log10(big / step))) + 1)
        return f"%.{min(digits, 8)}e"
    return f"%.{max(0, int(math.ceil(-math.log10(step))) + 1)}f"


def _scalars(values: np.ndarray) -> np.ndarray:
    """A node field as one value per node: vectors (velocity, director) by their magnitude."""
    values = np.asarray(values)
    return np.linalg.norm(values, axis=1) if values.ndim == 2 else values


def render_frames(frames: list[dict], field: str, out: str | Path,
                  window: tuple[int, int] = (1600, 500), clim=None) -> Path:
    """Render several frames side by side, coloured by a node field, into a PNG. A vector
    field is coloured by its magnitude, with limits and colour bar from that magnitude.

    The plotter is off screen; no global setting of PyVista or VTK is changed. Without a
    display VTK tries X first and warns (the command line sets VTK_DEFAULT_OPENGL_WINDOW to
    go to EGL directly)."""
    import pyvista as pv

    n = len(frames)
    plotter = pv.Plotter(off_screen=True, shape=(1, n), window_size=(window[0], window[1]),
                         border=False)
    values_all = [_scalars(fr["node"][field]) for fr in frames]
    vector = np.asarray(frames[0]["node"][field]).ndim == 2
    title = f"{field} magnitude" if vector else field
    if clim is None:
        clim = (min(v.min() for v in values_all), max(v.max() for v in values_all))
    for i, (fr, values) in enumerate(zip(frames, values_all, strict=True)):
        nodes, tri6, source, _ = reflect_copies(fr["nodes"], fr["triangles"],
                                                planes_from_rows(fr["planes"]))
        tri, values = _flat_triangles(tri6), values[source]
        faces = np.column_stack([np.full(len(tri), 3), tri]).ravel()
        mesh = pv.PolyData(nodes, faces)
        mesh.point_data[title] = values
        plotter.subplot(0, i)
        plotter.add_mesh(mesh, scalars=title, clim=clim, cmap="viridis", smooth_shading=True,
                         show_scalar_bar=(i == n - 1),
                         scalar_bar_args={"title": title, "vertical": False,
                                          "fmt": _label_format(*clim),
                                          "position_x": 0.1, "position_y": 0.02,
                                          "width": 0.8, "height": 0.08})
        plotter.add_text(f"t = {fr['time']:.3g}", position="upper_edge", font_size=12)
        plotter.view_vector((1.0, 0.8, 0.35), viewup=(0.0, 0.0, 1.0))  # from the side, a
        plotter.camera.zoom(1.1)                                      # little above
    plotter.link_views()
    out = Path(out)
    plotter.screenshot(str(out))
    plotter.close()
    return out


def frame_times(files: list[Path]) -> np.ndarray:
    """The simulated time of each ``fields_*.h5`` frame (read from its attributes only)."""
    import h5py

    times = []
    for path in files:
        with h5py.File(path, "r") as f:
            times.append(float(f.attrs["time"]))
    return np.asarray(times)


def pick_frames(times: np.ndarray, count: int = 4,
                at: list[float] | tuple[float, ...] | None = None) -> np.ndarray:
    """Indices of the frames nearest to the times ``at`` or, by default, to ``count`` times
    evenly spaced over the run (not evenly in file index: output steps need not be)."""
    if at is None:
        at = np.linspace(times.min(), times.max(), max(count, 1))
    spacing = float(np.ptp(times)) / max(times.size - 1, 1)
    outside = [t for t in at if not times.min() - spacing <= t <= times.max() + spacing]
    if outside:
        raise ValueError(f"no frame near t = {outside[0]:g}: the frames span t = "
                         f"{times.min():g} to {times.max():g}")
    nearest = [int(np.argmin(np.abs(times - t))) for t in at]
    return np.asarray(list(dict.fromkeys(nearest)))  # unique, in the order asked


def render_run(run_dir: str | Path, field: str = "thickness", count: int = 4,
               out: str | Path | None = None, times: list[float] | None = None) -> Path:
    """Render ``count`` frames spread evenly in time over the run, or those nearest to
    ``times``."""
    files = sorted(Path(run_dir).glob("fields_*.h5"))
    if not files:
        raise FileNotFoundError(f"{run_dir} has no field frames (fields_*.h5)")
    frames = [load_frame(files[i]) for i in pick_frames(frame_times(files), count, times)]
    if field not in frames[0]["node"]:
        raise KeyError(f"no node field {field!r}; available: {sorted(frames[0]['node'])}")
    out = Path(out) if out else Path(run_dir) / f"render_{field}.png"
    return render_frames(frames, field, out)
