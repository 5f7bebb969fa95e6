"""Reading a finished (or running) run directory back from Python: ``activeshell.read_run``.

    run = ash.read_run("runs/hypo")
    run.config.activity.basal, run.manifest["status"]
    run.timeseries["furrow_radius"]          # pandas DataFrame if pandas is installed
    frame = run.frames[-1]                   # time, step, nodes, triangles, node / cell fields
    whole = frame.mirrored()                 # a reduced domain reflected to the whole cell
"""

from __future__ import annotations

import csv
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

from activeshell.io.config import Config, load_run_config
from activeshell.io.fields import read_frame
from activeshell.io.run import read_manifest

_REVERSED = [0, 2, 1, 3, 5, 4]    # the same P2 triangle with the opposite orientation


@dataclass(frozen=True, eq=False)
class Frame:
    """One saved frame: ``nodes (n, 3)``, ``triangles (ne, 6)`` (corners, then the mid-edge
    nodes of edges 12, 20, 01), ``node`` and ``cell`` fields by name, and the mirror planes
    ``(axis, offset)`` of a reduced domain. Arrays are read on first use."""

    path: Path
    time: float
    step: int

    @cached_property
    def _data(self) -> dict:
        return read_frame(self.path)

    @property
    def nodes(self) -> np.ndarray:
        return self._data["nodes"]

    @property
    def triangles(self) -> np.ndarray:
        return self._data["triangles"]

    @property
    def node(self) -> dict[str, np.ndarray]:
        return self._data["node"]

    @property
    def cell(self) -> dict[str, np.ndarray]:
        return self._data["cell"]

    @property
    def symmetry_planes(self) -> np.ndarray:
        return self._data["planes"]

    def mirrored(self) -> MirroredFrame:
        """The whole cell: the frame reflected across each of its mirror planes. Vector fields
        (3 components per node) change sign along the plane normal; nodes on a plane appear
        once per copy (fine for plotting and integrals, not a manifold mesh)."""
        nodes, tri = self.nodes, self.triangles
        node = dict(self.node)
        cell = dict(self.cell)
        for axis, offset in self.symmetry_planes:
            axis = int(axis)
            refl = nodes.copy()
            refl[:, axis] = 2.0 * offset - refl[:, axis]
            tri = np.concatenate([tri, tri[:, _REVERSED] + len(nodes)])
            nodes = np.concatenate([nodes, refl])
            for key, value in node.items():
                image = value.copy()
                if value.ndim == 2 and value.shape[1] == 3:
                    image[:, axis] *= -1.0
                node[key] = np.concatenate([value, image])
            cell = {key: np.concatenate([value, value]) for key, value in cell.items()}
        return MirroredFrame(self.time, self.step, nodes, tri, node, cell)

    def __repr__(self) -> str:
        return f"Frame(step={self.step}, time={self.time:g}, path={self.path.name!r})"


@dataclass(frozen=True, eq=False)
class MirroredFrame:
    """A frame reflected to the whole cell (see :meth:`Frame.mirrored`)."""

    time: float
    step: int
    nodes: np.ndarray
    triangles: np.ndarray
    node: dict[str, np.ndarray] = field(repr=False)
    cell: dict[str, np.ndarray] = field(repr=False)


@dataclass(frozen=True, eq=False)
class RunResults:
    """A run directory read back: its resolved ``config``, ``manifest``, ``timeseries`` and
    ``frames`` (in time order)."""

    path: Path
    config: Config
    manifest: dict
    timeseries: object
    frames: list[Frame]

    def __repr__(self) -> str:
        rows = len(self.timeseries)
        return (f"RunResults({str(self.path)!r}, status={self.manifest.get('status')!r}, "
                f"{rows} rows, {len(self.frames)} frames)")


def read_run(path: str | Path) -> RunResults:
    """Read the run directory ``path``: config, time series (a pandas DataFrame if pandas is
    installed, else a numpy structured array with one field per column) and frames."""
    import h5py

    path = Path(path)
    manifest = read_manifest(path)
    config = load_run_config(path / "config.toml")
    frames = []
    for file in sorted(path.glob("fields_*.h5")):
        with h5py.File(file, "r") as f:
            frames.append(Frame(file, float(f.attrs["time"]), int(f.attrs["step"])))
    frames.sort(key=lambda fr: fr.step)
    return RunResults(path, config, manifest, _timeseries(path / "timeseries.csv"), frames)


def _timeseries(path: Path):
    with path.open() as f:
        reader = csv.reader(f)
        columns = next(reader)
        values = np.array([[float(v) for v in row] for row in reader], dtype=float)
    values = values.reshape(-1, len(columns))
    try:
        import pandas as pd
    except ImportError:
        table = np.empty(values.shape[0], dtype=[(c, float) for c in columns])
        for i, c in enumerate(columns):
            table[c] = values[:, i]
        return table
    return pd.DataFrame(values, columns=columns)
