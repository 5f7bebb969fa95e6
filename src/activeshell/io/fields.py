"""Fields over time for ParaView: one HDF5 file per frame and an XDMF index rewritten atomically.

Each frame holds its own geometry and P2 connectivity (``Triangle_6``), so frames stay valid when
the mesh changes. Node data: velocity, director (unit normal), thickness, activity, mean
curvature, surface divergence. Cell data: the dissipation and power densities.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from activeshell.fem.elements import P2_FROM_VTK, P2_TO_VTK
from activeshell.geometry.symmetry import plane_rows
from activeshell.io.atomic import atomic_write, atomic_write_text
from activeshell.io.rounding import round_time


def read_frame(path: str | Path) -> dict:
    """Geometry, P2 connectivity (our order), time, step, mirror planes ``(axis, offset)`` and
    the node and cell fields of one ``fields_*.h5`` frame."""
    import h5py

    with h5py.File(path, "r") as f:
        return {"nodes": f["geometry"][...], "triangles": f["topology"][...][:, P2_FROM_VTK],
                "time": float(f.attrs["time"]), "step": int(f.attrs["step"]),
                "planes": np.asarray(f.attrs.get("symmetry_planes", np.zeros((0, 2)))),
                "node": {k: f[f"node/{k}"][...] for k in f.get("node", {})},
                "cell": {k: f[f"cell/{k}"][...] for k in f.get("cell", {})}}


class FieldWriter:
    """Writes ``fields_XXXXXX.h5`` frames and ``fields.xdmf`` into a run directory."""

    def __init__(self, directory: str | Path) -> None:
        self.directory = Path(directory)
        self.frames: list[tuple[int, float, str, int, int, dict[str, tuple[str, int]]]] = []

    def write(self, step: int, time: float, nodes: np.ndarray, triangles: np.ndarray,
              node_data: dict[str, np.ndarray], cell_data: dict[str, np.ndarray],
              planes=()) -> None:
        import h5py

        name = f"fields_{step:06d}.h5"
        meta: dict[str, tuple[str, int]] = {}

        def write_h5(tmp: Path) -> None:
            with h5py.File(tmp, "w") as f:
                f["geometry"] = nodes
                f["topology"] = triangles[:, P2_TO_VTK].astype(np.int64)
                f.attrs["time"] = time
                f.attrs["step"] = step
                f.attrs["symmetry_planes"] = plane_rows(planes)
                for group, data in (("node", node_data), ("cell", cell_data)):
                    for key, value in data.items():
                        f[f"{group}/{key}"] = value
                        comps = 1 if value.ndim == 1 else value.shape[1]
                        meta[f"{group}/{key}"] = (group, comps)

        atomic_write(self.directory / name, write_h5)
        self.frames = [f for f in self.frames if f[0] < step]
        self.frames.append((step, time, name, nodes.shape[0], triangles.shape[0], meta))
        self._write_index()

    def truncate(self, step: int) -> None:
        """Forget frames at or after ``step`` (resume from a checkpoint)."""
        for frame in [f for f in self.frames if f[0] >= step]:
            (self.directory / frame[2]).unlink(missing_ok=True)
        self.frames = [f for f in self.frames if f[0] < step]
        self._write_index()

    def load_index(self) -> None:
        """Rebuild the frame list from the HDF5 files present (resume)."""
        import h5py

        self.frames = []
        for path in sorted(self.directory.glob("fields_*.h5")):
            with h5py.File(path, "r") as f:
                meta = {}
                for group in ("node", "cell"):
                    for key in f.get(group, {}):
                        value = f[f"{group}/{key}"]
                        meta[f"{group}/{key}"] = (group, 1 if value.ndim == 1 else
                                                  value.shape[1])
                self.frames.append((int(f.attrs["step"]), float(f.attrs["time"]), path.name,
                                    f["geometry"].shape[0], f["topology"].shape[0], meta))

    def _write_index(self) -> None:
        grids = []
        for step, time, name, n_nodes, n_cells, meta in self.frames:
            attrs = []
            for path, (group, comps) in meta.items():
                center = "Node" if group == "node" else "Cell"
                kind = "Scalar" if comps == 1 else "Vector"
                count = n_nodes if group == "node" else n_cells
                dims = f"{count}" if comps == 1 else f"{count} {comps}"
                attrs.append(
                    f'      <Attribute Name="{path.split("/", 1)[1]}" AttributeType="{kind}" '
                    f'Center="{center}">\n        <DataItem Dimensions="{dims}" '
                    f'NumberType="Float" Precision="8" Format="HDF">{name}:/{path}</DataItem>\n'
                    "      </Attribute>")
            grids.append(
                f'    <Grid Name="step{step}" GridType="Uniform">\n'
                f'      <Time Value="{round_time(time)!r}"/>\n'
                f'      <Topology TopologyType="Triangle_6" NumberOfElements="{n_cells}">\n'
                f'        <DataItem Dimensions="{n_cells} 6" NumberType="Int" Precision="8" '
                f'Format="HDF">{name}:/topology</DataItem>\n      </Topology>\n'
                '      <Geometry GeometryType="XYZ">\n'
                f'        <DataItem Dimensions="{n_nodes} 3" NumberType="Float" Precision="8" '
                f'Format="HDF">{name}:/geometry</DataItem>\n      </Geometry>\n'
                + "\n".join(attrs) + "\n    </Grid>")
        text = ('<?xml version="1.0"?>\n<Xdmf Version="3.0">\n  <Domain>\n'
                '  <Grid Name="cell" GridType="Collection" CollectionType="Temporal">\n'
                + "\n".join(grids) + "\n  </Grid>\n  </Domain>\n</Xdmf>\n")
        atomic_write_text(self.directory / "fields.xdmf", text)
