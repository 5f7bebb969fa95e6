"""Cell-shape measures for division: furrow radius, pole-to-pole length, furrow thickness.

All are taken on the band plane ``n·(x - c) = 0`` of the activity (the division plane) and work
on closed surfaces and mirror-reduced domains alike (distances to the division axis are the same
on every mirror copy).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: the division plane ``(axis, center)`` when nothing gives one: normal to z, through the origin
DEFAULT_FURROW_PLANE: tuple[tuple[float, float, float], tuple[float, float, float]] = (
    (0.0, 0.0, 1.0), (0.0, 0.0, 0.0))


@dataclass(frozen=True)
class FurrowMeasures:
    radius: float       # mean distance of the cross-section to the division axis
    length: float       # pole-to-pole extent along the axis
    thickness: float    # mean cortex thickness on the cross-section


def _edge_crossings(mesh, s: np.ndarray):
    """Points where the corner edges cross s = 0, with their interpolation weights."""
    a, b = mesh.edges[:, 0], mesh.edges[:, 1]
    sa, sb = s[a], s[b]
    cross = (sa * sb < 0) | ((sa == 0) & (sb != 0))
    w = sa[cross] / (sa[cross] - sb[cross])
    return a[cross], b[cross], w


def furrow_measures(mesh, thickness: np.ndarray, axis, center=DEFAULT_FURROW_PLANE[1]
                    ) -> FurrowMeasures:
    """Furrow radius, length and thickness of ``mesh`` for the division plane (axis, center)."""
    n = np.asarray(axis, dtype=float)
    n = n / np.linalg.norm(n)
    c = np.asarray(center, dtype=float)
    corners = mesh.nodes[: mesh.n_vertices]
    s = (corners - c) @ n
    ia, ib, w = _edge_crossings(mesh, s)
    if ia.size == 0:
        return FurrowMeasures(0.0, float(np.ptp(s)), float("nan"))
    pts = corners[ia] + w[:, None] * (corners[ib] - corners[ia])
    radial = (pts - c) - np.outer((pts - c) @ n, n)
    radius = float(np.linalg.norm(radial, axis=1).mean())
    T = thickness[ia] + w * (thickness[ib] - thickness[ia])
    mirrored = any(abs(abs(n[p.axis]) - 1) < 1e-12 and abs(c[p.axis] - p.offset) < 1e-12
                   for p in mesh.symmetry_planes)
    length = 2.0 * float(np.abs(s).max()) if mirrored else float(np.ptp(s))
    return FurrowMeasures(radius, length, float(T.mean()))
