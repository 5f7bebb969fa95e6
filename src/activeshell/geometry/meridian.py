"""The meridian of an axisymmetric cell: a P2 curve in the ``(r, z)`` half-plane.

It runs from the north pole (on the axis, top) down to the south pole, or, with ``mirrored``,
down to the equatorial mirror plane ``z = 0`` (half the cell). Nodes alternate vertex,
mid-node, vertex along the arc, so element ``e`` has nodes ``2e, 2e + 1, 2e + 2``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from activeshell.errors import ParameterError
from activeshell.fem.meridian_elements import (
    meridian_geometry,
    p2_chain,
    p2_derivatives_1d,
)

#: a node is on the axis (or the mirror plane) within this fraction of the cell's size
ON_AXIS_TOLERANCE = 1e-9


@dataclass(frozen=True, eq=False)
class Meridian:
    """P2 meridian nodes ``(2 ne + 1, 2)`` as ``(r, z)``; ``mirrored``: it ends on ``z = 0``,
    and the cell is its mirror image doubled."""

    nodes: np.ndarray
    mirrored: bool = False
    #: validate the profile (skipped for moved copies: the flow moves their nodes)
    check: bool = field(default=True, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.check:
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
    def n_dofs(self) -> int:
        """Unknowns of a solve: ``(u_r, u_z)`` of every node and θ of every vertex."""
        return 2 * self.n_nodes + self.n_vertices

    @property
    def multiplicity(self) -> int:
        """Copies of this meridian's surface in the whole cell (2 with the mirror)."""
        return 2 if self.mirrored else 1

    def with_nodes(self, nodes: np.ndarray) -> Meridian:
        """The same meridian through moved nodes (not re-validated: the flow moves them)."""
        return Meridian(np.asarray(nodes, dtype=float), self.mirrored, check=False)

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
    x = nodes[p2_chain((nodes.shape[0] - 1) // 2)]
    d_start = -3 * x[:, 0] + 4 * x[:, 1] - x[:, 2]
    d_end = x[:, 0] - 4 * x[:, 1] + 3 * x[:, 2]
    t = np.stack([d_start, d_end], axis=1)
    t /= np.linalg.norm(t, axis=-1)[..., None]
    return np.stack([-t[..., 1], t[..., 0]], axis=-1)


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
    r, z = nodes[:, 0], nodes[:, 1]
    swept = np.pi * (r[:-1] ** 2 + r[:-1] * r[1:] + r[1:] ** 2) / 3 * -np.diff(z)   # frusta
    if swept.sum() <= 0:
        raise ParameterError(
            f"the profile runs upwards (from z = {z[0]:.4g} to z = {z[-1]:.4g}), so the cell "
            "it bounds has a negative volume: give its points from the north pole (top) down, "
            "or reverse their order")
    if _self_crossing(nodes):
        raise ParameterError("the profile crosses itself")


def _self_crossing(nodes: np.ndarray) -> bool:
    """Whether two non-adjacent segments of the polyline through the nodes cross (at a point
    inside both). O(n log n) for a curve that does not crowd on itself: the segments are cut
    into pieces no longer than their mean length (or their median, if longer: at most twice
    as many pieces as segments), and only
    the segments of two pieces whose midpoints lie within that length of each other (a
    k-d tree's pairs: a crossing's pieces are such a pair) are tested exactly."""
    from scipy.spatial import cKDTree

    a, b = nodes[:-1], nodes[1:]
    length = np.linalg.norm(b - a, axis=1)
    if length.size < 3:
        return False
    piece = max(float(np.median(length)), float(length.mean()), 1e-300)
    cuts = np.maximum(np.ceil(length / piece).astype(np.int64), 1)
    owner = np.repeat(np.arange(length.size), cuts)           # the segment of each piece
    first = np.concatenate([[0], np.cumsum(cuts)[:-1]])
    middle = (np.arange(owner.size) - first[owner] + 0.5) / cuts[owner]
    centres = a[owner] + middle[:, None] * (b - a)[owner]
    pairs = cKDTree(centres).query_pairs(piece * (1 + 1e-9), output_type="ndarray")
    i, j = np.sort(owner[pairs], axis=1).T if pairs.size else (np.zeros(0, int),) * 2
    keep = j - i >= 2                                         # adjacent segments share a node
    i, j = np.unique(np.stack([i[keep], j[keep]], axis=1), axis=0).T if keep.any() else \
        (np.zeros(0, int),) * 2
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
    return Meridian(square_to_mirror(nodes, mirrored), mirrored)


def square_to_mirror(nodes: np.ndarray, mirrored: bool) -> np.ndarray:
    """The nodes with the last element meeting the mirror plane at a right angle: its
    mid-node at ``r = (r_a + 3 r_b) / 4``, so that the end tangent ``x_a - 4 x_m + 3 x_b`` of
    the P2 element is along the axis, as symmetry requires of a smooth surface (the solver's
    multipoint constraint keeps it so). Unchanged without a mirror."""
    if not mirrored:
        return nodes
    nodes = nodes.copy()
    nodes[-2, 0] = 0.25 * nodes[-3, 0] + 0.75 * nodes[-1, 0]
    return nodes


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
    return Meridian(square_to_mirror(nodes, mirrored), mirrored)


def area_ratio(meridian: Meridian, new_nodes: np.ndarray) -> np.ndarray:
    """``dA(new) / dA(old)`` at every P2 node: ``(r' |x'_ξ|) / (r |x_ξ|)`` at the node, averaged
    over the elements sharing it; on the axis ``r'/r`` is its limit ``r'_ξ / r_ξ``. The nodes
    move with the material, so this is the Jacobian J of the motion (``d ln J/dt = a:Δ``)."""
    el = p2_chain(meridian.n_elements)
    dshape = p2_derivatives_1d(np.array([0.0, 0.5, 1.0]))            # (node, basis)
    ratios = []
    for nodes in (meridian.nodes, new_nodes):
        x = nodes[el]                                                   # (ne, 3, 2)
        dx = np.einsum("nb,ebc->enc", dshape, x)                       # (ne, node, 2)
        ratios.append((x[..., 0], dx[..., 0], np.linalg.norm(dx, axis=-1)))
    (r0, dr0, j0), (r1, dr1, j1) = ratios
    on_axis = r0 <= ON_AXIS_TOLERANCE * float(np.ptp(meridian.nodes, axis=0).max())
    radial = np.where(on_axis, dr1 / np.where(on_axis, dr0, 1.0), r1 / np.where(on_axis, 1.0, r0))
    local = radial * j1 / j0
    total = np.bincount(el.ravel(), local.ravel(), minlength=meridian.n_nodes)
    return total / np.bincount(el.ravel(), minlength=meridian.n_nodes)


def distortion_time(meridian: Meridian, velocity: np.ndarray) -> float:
    """``min |x_a - x_b| / |U_a - U_b|`` over the neighbouring node pairs along the meridian:
    the time in which the flow would move a pair by its own distance."""
    length = np.linalg.norm(np.diff(meridian.nodes, axis=0), axis=1)
    rel = np.linalg.norm(np.diff(velocity, axis=0), axis=1)
    with np.errstate(divide="ignore"):
        return float(np.min(np.where(rel > 0, length / rel, np.inf)))


def dilated_to(meridian: Meridian, volume: float) -> np.ndarray:
    """The nodes dilated about a point of the axis (on the mirror plane if there is one) so
    that the cell encloses ``volume`` exactly (V ∝ s³)."""
    centre = np.array([0.0, 0.0 if meridian.mirrored else float(meridian.nodes[:, 1].mean())])
    scale = (volume / meridian.volume()) ** (1.0 / 3.0)
    return centre + scale * (meridian.nodes - centre)


def element_quality(meridian: Meridian) -> np.ndarray:
    """Per element, the shorter over the longer of its two halves (1: the mid-node in the
    middle of the arc; a P2 element degenerates as it goes to 0)."""
    halves = np.linalg.norm(np.diff(meridian.nodes, axis=0), axis=1).reshape(-1, 2)
    return halves.min(axis=1) / halves.max(axis=1)


def furrow(meridian: Meridian, thickness: np.ndarray, center_z: float
           ) -> tuple[float, float, float]:
    """``(radius, length, thickness)`` of the furrow in the plane ``z = center_z``: the
    meridian's distance to the axis there (interpolated along the arc), the cell's length
    along the axis, and the cortex thickness there."""
    r, z = meridian.nodes.T
    if meridian.mirrored:
        length = 2.0 * float(z.max())
    else:
        length = float(np.ptp(z))
    crossing = np.nonzero(np.diff(np.sign(z - center_z)) != 0)[0]
    if meridian.mirrored and abs(center_z) <= ON_AXIS_TOLERANCE * max(length, 1e-300):
        return float(r[-1]), length, float(thickness[-1])
    if crossing.size == 0:
        return float("nan"), length, float("nan")
    i = int(crossing[np.argmax(r[crossing])])
    w = (center_z - z[i]) / (z[i + 1] - z[i])
    return (float((1 - w) * r[i] + w * r[i + 1]), length,
            float((1 - w) * thickness[i] + w * thickness[i + 1]))


def revolved(meridian: Meridian, sectors: int = 16) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                                              np.ndarray]:
    """The surface of revolution as P2 triangles (for output and rendering), flat in azimuth.

    Returns ``nodes (m, 3)``, ``triangles (k, 6)`` (corners, then the mid-edge nodes of edges
    12, 20, 01, the package's P2 order), the meridian node of every surface node and its
    azimuth. Each element × sector is a 3 × 3 grid of nodes split along a diagonal; the
    triangles at a pole are degenerate (zero area), which viewers draw as nothing."""
    n = meridian.n_nodes
    phi = np.linspace(0.0, 2.0 * np.pi, 2 * sectors, endpoint=False)
    r, z = meridian.nodes.T
    # the azimuthal mid-nodes sit on the chords: flat sectors, so that the long thin triangles
    # of a fine meridian do not fold when a viewer splits them
    chord = np.where(np.arange(phi.size) % 2, np.cos(np.pi / (2 * sectors)), 1.0)
    rho = r[:, None] * chord
    nodes = np.stack([rho * np.cos(phi), rho * np.sin(phi),
                      np.broadcast_to(z[:, None], (n, phi.size))], axis=-1).reshape(-1, 3)
    index = lambda i, j: i * phi.size + j % phi.size  # noqa: E731
    i = 2 * np.arange(meridian.n_elements)[:, None]
    j = 2 * np.arange(sectors)[None, :]
    g = [[index(i + a, j + b) for b in range(3)] for a in range(3)]   # g[a][b]: (ne, sectors)
    # corners, then the mid-nodes opposite each corner (edges 12, 20, 01), as in SurfaceMesh
    lower = np.stack([g[0][0], g[2][0], g[2][2], g[2][1], g[1][1], g[1][0]], axis=-1)
    upper = np.stack([g[0][0], g[2][2], g[0][2], g[1][2], g[0][1], g[1][1]], axis=-1)
    triangles = np.concatenate([lower.reshape(-1, 6), upper.reshape(-1, 6)])
    return (nodes, triangles, np.repeat(np.arange(n), phi.size),
            np.tile(phi, n))


def read_profile(path) -> np.ndarray:
    """``(r, z)`` points from a text file of two columns (commas or spaces; ``#`` comments),
    ordered from the north pole."""
    try:
        with open(path) as f:
            text = [line.split("#")[0].replace(",", " ").split() for line in f]
    except OSError as exc:
        raise ParameterError(f"cannot read the profile {path}: {exc.strerror}") from None
    rows = [row for row in text if row]
    try:
        points = np.array(rows, dtype=float)
    except ValueError:
        raise ParameterError(f"the profile {path} must hold two numbers (r, z) per line") \
            from None
    if points.ndim != 2 or points.shape[1] != 2:
        raise ParameterError(f"the profile {path} must hold two numbers (r, z) per line")
    return points


def axis_centroid(meridian: Meridian) -> tuple[float, float, float]:
    """The centroid of the cell's surface, on the axis: ``(0, 0, z̄)`` (z̄ = 0 with the
    mirror)."""
    if meridian.mirrored:
        return (0.0, 0.0, 0.0)
    geo = meridian_geometry(meridian.nodes)
    return (0.0, 0.0, float((geo.points[..., 1] * geo.weights).sum() / geo.weights.sum()))


def cortex_volume(meridian: Meridian, thickness: np.ndarray) -> float:
    """The cortex volume ``∫ T dA`` of the simulated part of the cell (the half of a mirrored
    one) for the nodal ``thickness``."""
    geo = meridian_geometry(meridian.nodes)
    return geo.integrate(geo.interpolate(thickness))
