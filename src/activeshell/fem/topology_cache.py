"""Objects that depend only on a mesh's connectivity, built once per connectivity."""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeVar

import numpy as np

T = TypeVar("T")


class TopologyCache:
    """Holds objects built from one connectivity (``mesh.triangles``) and drops them all when
    a mesh with another connectivity comes (meshes made by ``mesh.with_nodes`` share theirs; a
    remeshed one does not). Connectivities are compared by identity, then by value."""

    def __init__(self) -> None:
        self._triangles: np.ndarray | None = None
        self._items: dict[object, object] = {}

    def get(self, key: object, mesh, build: Callable[[object], T]) -> T:
        """The object ``key`` for ``mesh``'s connectivity, built by ``build(mesh)`` if new."""
        tri = mesh.triangles
        held = self._triangles
        if held is None or not (held is tri or (held.shape == tri.shape
                                                and np.array_equal(held, tri))):
            # keep the array itself: an id() could be reused by a later array
            self._triangles = tri
            self._items.clear()
        if key not in self._items:
            self._items[key] = build(mesh)
        return self._items[key]
