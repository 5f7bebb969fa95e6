"""Mirror-symmetry planes ``x_axis = offset`` that close a reduced domain (1/2, 1/4, 1/8 cell)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from activeshell.enums import Axis

AXES = {axis.value: axis.index for axis in Axis}

#: a node lies on a mirror plane within this fraction of the mesh's largest extent
ON_PLANE_TOLERANCE = 1e-8


def mirror_image(points: np.ndarray, axis: int, offset: float) -> np.ndarray:
    """``points (n, 3)`` reflected across the plane ``x[axis] = offset``."""
    image = points.copy()
    image[:, axis] = 2.0 * offset - image[:, axis]
    return image


def turned_about_z(points: np.ndarray, angle: float) -> np.ndarray:
    """``points (n, 3)`` turned by ``angle`` about the z axis."""
    c, s = np.cos(angle), np.sin(angle)
    return points @ np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])


def plane_tolerance(nodes: np.ndarray) -> float:
    """The distance within which a node of ``nodes`` counts as lying on a mirror plane."""
    return ON_PLANE_TOLERANCE * max(float(np.ptp(nodes, axis=0).max()), 1e-300)


@dataclass(frozen=True)
class SymmetryPlane:
    """The plane ``x[axis] == offset``; the flow is mirror-symmetric about it."""

    axis: int
    offset: float = 0.0

    def __post_init__(self) -> None:
        if self.axis not in (0, 1, 2):
            raise ValueError(f"symmetry plane axis must be 0, 1 or 2 (x, y, z), got {self.axis!r}")

    @property
    def normal(self) -> np.ndarray:
        n = np.zeros(3)
        n[self.axis] = 1.0
        return n

    def contains(self, points: np.ndarray, tol: float) -> np.ndarray:
        """Boolean mask of the points lying on the plane (within ``tol``)."""
        return np.abs(np.asarray(points)[..., self.axis] - self.offset) <= tol

    def reflect(self, points: np.ndarray) -> np.ndarray:
        out = np.array(points, dtype=float, copy=True)
        out[..., self.axis] = 2.0 * self.offset - out[..., self.axis]
        return out

    @classmethod
    def parse(cls, text: str) -> SymmetryPlane:
        """``"x"``, ``"y=0.5"`` ... -> plane; a clear error for anything else."""
        name, _, value = text.replace(" ", "").partition("=")
        if name not in AXES:
            raise ValueError(
                f"unknown symmetry plane {text!r}: use 'x', 'y' or 'z' (optionally '=c')")
        return cls(AXES[name], float(value) if value else 0.0)


def reference_point(planes: tuple[SymmetryPlane, ...]) -> np.ndarray:
    """A point lying on every symmetry plane (origin in the other coordinates)."""
    p = np.zeros(3)
    for plane in planes:
        p[plane.axis] = plane.offset
    return p


def plane_rows(planes) -> np.ndarray:
    """Mirror planes as the rows ``(axis, offset)`` of a float array ``(k, 2)``, the form
    checkpoints and field frames store them in."""
    return np.array([[p.axis, p.offset] for p in planes], dtype=float).reshape(-1, 2)


def planes_from_rows(rows) -> tuple[SymmetryPlane, ...]:
    """The mirror planes of stored rows ``(axis, offset)``."""
    return tuple(SymmetryPlane(int(axis), float(offset)) for axis, offset in rows)
