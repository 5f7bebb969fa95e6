"""A meridian remeshed: its nodes redistributed along the old P2 curve, with the thickness
(and another nodal field) carried over, the volume and the cortex volume ∫T dA restored."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from activeshell.fem.meridian_elements import p2_chain, p2_values_1d
from activeshell.geometry.meridian import (
    Meridian,
    cortex_volume,
    dilated_to,
    square_to_mirror,
)
from activeshell.solver.remeshing.request import RemeshRequest


@dataclass(frozen=True, eq=False)
class MeridianRemesh:
    """A redistributed meridian, its thickness, and the relative errors of the volume and of
    ``∫T dA`` before they were restored (both are restored to round-off); ``carried``: the
    other nodal field interpolated onto it, if one was given."""

    meridian: Meridian
    thickness: np.ndarray
    volume_error: float
    cortex_error: float
    carried: np.ndarray | None = None


def remesh_meridian(meridian: Meridian, thickness: np.ndarray, request: RemeshRequest,
                    curvature: np.ndarray | None = None, carried: np.ndarray | None = None,
                    samples: int = 16) -> MeridianRemesh:
    """Redistribute the nodes along the arc, with element lengths
    ``h = clip(1 / (points_per_radius κ), hmin, size)`` of the ``request`` (uniform ``size``
    without ``curvature``), and at most ``request.cap`` at the points ``(r, 0, z)`` where that
    is given (the furrow refinement; the MMG settings do not apply to a curve).

    The new nodes lie on the old P2 curve (found by arc length on ``samples`` points per
    element), the thickness (and a ``carried`` nodal field) is its P2 interpolant there, the
    cell is dilated back onto its volume and the thickness scaled back onto its ``∫T dA``."""
    size, hmin, points_per_radius = request.size, request.hmin, request.points_per_radius
    sub = np.linspace(0.0, 1.0, samples + 1)[:-1]
    xi = np.concatenate([e + sub for e in range(meridian.n_elements)] + [[meridian.n_elements]])
    points, values = _on_curve(meridian, xi, thickness)
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])
    h = np.full(arc.size, size)
    if points_per_radius > 0 and curvature is not None:
        kappa = np.abs(_on_curve(meridian, xi, curvature)[1])
        with np.errstate(divide="ignore"):
            h = np.clip(1.0 / (points_per_radius * kappa), hmin, size)
    if request.cap is not None:
        h = np.minimum(h, request.cap(np.column_stack([points[:, 0], np.zeros(len(points)),
                                                       points[:, 1]])))
    density = np.concatenate([[0.0], np.cumsum(np.diff(arc) * 0.5 * (1 / h[1:] + 1 / h[:-1]))])
    n = max(4, int(np.ceil(density[-1])))
    targets = np.interp(np.linspace(0.0, density[-1], 2 * n + 1), density, arc)
    new_xi = np.interp(targets, arc, xi)
    new_xi[0], new_xi[-1] = 0.0, meridian.n_elements
    nodes, T = _on_curve(meridian, new_xi, thickness)
    nodes[0, 0] = 0.0
    if meridian.mirrored:
        nodes[-1, 1] = 0.0
    else:
        nodes[-1, 0] = 0.0
    moved = Meridian(square_to_mirror(nodes, meridian.mirrored), meridian.mirrored)
    volume, cortex = meridian.volume(), cortex_volume(meridian, thickness)
    volume_error = moved.volume() / volume - 1.0
    moved = moved.with_nodes(dilated_to(moved, volume))
    cortex_error = cortex_volume(moved, T) / cortex - 1.0
    moved_carried = None if carried is None else _on_curve(meridian, new_xi, carried)[1]
    return MeridianRemesh(moved, T / (1.0 + cortex_error), float(volume_error),
                          float(cortex_error), moved_carried)


def _on_curve(meridian: Meridian, xi: np.ndarray, field: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray]:
    """Points of the P2 curve and the P2 interpolant of a nodal ``field`` (``(n,)`` or ``(n,
    k)``) at the global parameters ``xi`` (element e spans [e, e + 1])."""
    e = np.minimum(np.floor(xi).astype(int), meridian.n_elements - 1)
    s = xi - e
    shape = p2_values_1d(s)
    nodes = p2_chain(meridian.n_elements)[e]
    return (np.einsum("pa,pac->pc", shape, meridian.nodes[nodes]),
            np.einsum("pa,pa...->p...", shape, np.asarray(field)[nodes]))
