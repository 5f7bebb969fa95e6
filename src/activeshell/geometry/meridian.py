"""The meridian of an axisymmetric cell: a P2 curve in the ``(r, z)`` half-plane.

It runs from the north pole (on the axis, top) down to the south pole, or, with ``mirrored``,
down to the equatorial mirror plane ``z = 0`` (half the cell). Nodes alternate vertex,
mid-node, vertex along the arc, so element ``e`` has nodes ``2e, 2e + 1, 2e + 2``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from activeshell.errors import ParameterError
from activeshell.fem.meridian_elements import meridian_geometry

#: a node is on the axis (or the mirror plane) within this fraction of the cell's size
ON_AXIS_TOLERANCE = 1e-9


@dataclass(frozen=True, eq=False)
class Meridian:
    """P2 meridian nodes ``(2 ne + 1, 2)`` as ``(r, z)``; ``mirrored``: it ends on ``z = 0``,
    and the cell is its mirror image doubled."""

    nodes: np.ndarray
    mirrored: bool = False

    def __post_init__(self) -> None:
        _check_profile(self.nodes, self.mirrored)

    def __repr__(self) -> str:
        half = ", mirrored at z = 0" if self.mirrored else ""
        return f"Meridian({self.n_elements} P2 elements{half})"

    @property
    def n_nodes(self) -> int:
        return self.nodes.shape[0]

    @property
    def n_elements(self) -> int:
        return (self.n_nodes - 1) // 2

    @property
    def n_vertices(self) -> int:
        return self.n_elements + 1

    @property
    def vertex_nodes(self) -> np.ndarray:
        """Node numbers of the element vertices, in order along the arc."""
        return 2 * np.arange(self.n_vertices)

    @property
    def multiplicity(self) -> int:
        """Copies of this meridian's surface in the whole cell (2 with the mirror)."""
        return 2 if self.mirrored else 1

    def with_nodes(self, nodes: np.ndarray) -> Meridian:
        return Meridian(np.asarray(nodes, dtype=float), self.mirrored)

    def vertex_normals(self) -> np.ndarray:
        """Unit outward normals ``(n_vertices, 2)`` at the vertices: the mean of the two
        elements' normals there (one at the ends, which by symmetry is exact on the axis and
        on the mirror)."""
        ends = _end_normals(self.nodes)
        n = np.zeros((self.n_vertices, 2))
        n[:-1] += ends[:, 0]
        n[1:] += ends[:, 1]
        n[0] = (0.0, 1.0)
        n[-1] = (1.0, 0.0) if self.mirrored else (0.0, -1.0)
        return n / np.linalg.norm(n, axis=1)[:, None]

    def volume(self, nodes: np.ndarray | None = None) -> float:
        """Volume of the whole cell, ``π ∫ r² (-dz)`` along the meridian (exact for the P2
        curve: Gauss points enough for the degree-5 integrand), times the mirror copies."""
        x = self.nodes if nodes is None else nodes
        geo = meridian_geometry(x, 3)
        r, dz = geo.points[..., 0], geo.tangents[..., 1]
        # weights = 2π r ds, so π r² dz = r/2 · dz/ds · weight
        return -float((0.5 * r * dz * geo.weights).sum()) * self.multiplicity

    def area(self) -> float:
        """Area of the whole cell."""
        return float(meridian_geometry(self.nodes).weights.sum()) * self.multiplicity


def _end_normals(nodes: np.ndarray) -> np.ndarray:
    """Outward unit normals ``(ne, 2, 2)`` of each element at its two vertices."""
    x = nodes[_chain(nodes)]
    d_start = -3 * x[:, 0] + 4 * x[:, 1] - x[:, 2]
    d_end = x[:, 0] - 4 * x[:, 1] + 3 * x[:, 2]
    t = np.stack([d_start, d_end], axis=1)
    t /= np.linalg.norm(t, axis=-1)[..., None]
    return np.stack([-t[..., 1], t[..., 0]], axis=-1)


def _chain(nodes: np.ndarray) -> np.ndarray:
    first = 2 * np.arange((nodes.shape[0] - 1) // 2)
    return np.stack([first, first + 1, first + 2], axis=1)


def _check_profile(nodes: np.ndarray, mirrored: bool) -> None:
    """A meridian must start on the axis at its top, end on the axis (or on z = 0 when
    mirrored), stay at r >= 0 and not cross itself."""
    if nodes.ndim != 2 or nodes.shape[1] != 2 or nodes.shape[0] < 3 or nodes.shape[0] % 2 == 0:
        raise ParameterError(f"a P2 meridian needs an odd number (>= 3) of (r, z) nodes, got "
                             f"shape {nodes.shape}")
    _check_curve(nodes, mirrored)


def _check_curve(nodes: np.ndarray, mirrored: bool) -> None:
    if not np.all(np.isfinite(nodes)):
        raise ParameterError("the meridian has NaN or infinite coordinates")
    size = max(float(np.ptp(nodes, axis=0).max()), 1e-300)
    tol = ON_AXIS_TOLERANCE * size
    if abs(nodes[0, 0]) > tol:
        raise ParameterError(f"the profile must start on the axis (r = 0); it starts at "
                             f"r = {nodes[0, 0]:g}")
    if mirrored and abs(nodes[-1, 1]) > tol:
        raise ParameterError(f"a mirrored profile must end on the plane z = 0; it ends at "
                             f"z = {nodes[-1, 1]:g}")
    if not mirrored and abs(nodes[-1, 0]) > tol:
        raise ParameterError(f"the profile must end on the axis (r = 0); it ends at "
                             f"r = {nodes[-1, 0]:g} (or set the mirror at z = 0)")
    if np.any(nodes[1:-1, 0] <= tol):
        raise ParameterError("the profile touches or crosses the axis between its ends")
    if _self_crossing(nodes):
        raise ParameterError("the profile crosses itself")


def _self_crossing(nodes: np.ndarray) -> bool:
    """Whether two non-adjacent segments of the polyline through the nodes intersect."""
    a, b = nodes[:-1], nodes[1:]
    n = a.shape[0]
    i, j = np.triu_indices(n, k=2)
    p, r = a[i], b[i] - a[i]
    q, s = a[j], b[j] - a[j]
    denom = r[:, 0] * s[:, 1] - r[:, 1] * s[:, 0]
    qp = q - p
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (qp[:, 0] * s[:, 1] - qp[:, 1] * s[:, 0]) / denom
        u = (qp[:, 0] * r[:, 1] - qp[:, 1] * r[:, 0]) / denom
    hit = (denom != 0) & (t > 0) & (t < 1) & (u > 0) & (u < 1)
    return bool(np.any(hit))


def ellipse_meridian(semi_r: float, semi_z: float, n_elements: int,
                     mirrored: bool = False) -> Meridian:
    """The meridian of a spheroid ``(r/a)² + (z/c)² = 1`` with nodes equally spaced in the
    polar angle (a sphere when ``semi_r = semi_z``)."""
    if semi_r <= 0 or semi_z <= 0:
        raise ParameterError(f"semi-axes must be positive, got {semi_r}, {semi_z}")
    if n_elements < 1:
        raise ParameterError(f"n_elements must be >= 1, got {n_elements}")
    end = 0.5 * np.pi if mirrored else np.pi
    angle = np.linspace(0.0, end, 2 * n_elements + 1)
    nodes = np.stack([semi_r * np.sin(angle), semi_z * np.cos(angle)], axis=1)
    nodes[0, 0] = 0.0
    if mirrored:
        nodes[-1, 1] = 0.0
    else:
        nodes[-1, 0] = 0.0
    return Meridian(nodes, mirrored)


def profile_meridian(points: np.ndarray, n_elements: int, mirrored: bool = False) -> Meridian:
    """A P2 meridian through a profile of ``(r, z)`` points (ordered from the north pole),
    resampled at equal arc length by linear interpolation of the polyline."""
    points = np.asarray(points, dtype=float)
    if points.ndim != 2 or points.shape[1] != 2 or points.shape[0] < 3:
        raise ParameterError(f"a profile is at least three (r, z) points, got shape "
                             f"{points.shape}")
    _check_curve(points, mirrored)
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])
    s = np.linspace(0.0, arc[-1], 2 * n_elements + 1)
    nodes = np.stack([np.interp(s, arc, points[:, 0]), np.interp(s, arc, points[:, 1])], axis=1)
    return Meridian(nodes, mirrored)
