"""What the mesh of every kind of cell has (a triangulated ``SurfaceMesh`` and a ``Meridian``
alike), so that the state, a solve request and a remeshing can hold either without naming it."""

from __future__ import annotations

from typing import Protocol

import numpy as np


class CellSurface(Protocol):
    """A cell's discretised surface: its nodes ``(n_nodes, dim)``, how many copies of it make
    the whole cell (mirror images), and the same connectivity at other node positions."""

    nodes: np.ndarray

    @property
    def n_nodes(self) -> int: ...

    @property
    def multiplicity(self) -> int: ...

    def with_nodes(self, nodes: np.ndarray) -> CellSurface: ...
