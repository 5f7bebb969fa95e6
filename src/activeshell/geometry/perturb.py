"""A smooth random normal displacement of a surface, the seed of a buckling instability."""

from __future__ import annotations

import numpy as np

from activeshell.geometry.normals import nodal_normals


def perturb(mesh, amplitude: float, seed: int = 0, modes: int = 24, k_max: float = 6.0):
    """Move the nodes along their normals by a smooth random field of RMS ``amplitude × size``.

    The field is a sum of ``modes`` products ``cos(k_x x) cos(k_y y) cos(k_z z)`` with random
    wavenumbers up to ``k_max / size`` — smooth (mesh independent) and even in every coordinate,
    so it is the same on a full cell and on its mirror-reduced domains (``size`` is that of the
    whole cell, :func:`cell_half_size`; the RMS is taken over the simulated nodes).
    """
    rng = np.random.default_rng(seed)
    size = cell_half_size(mesh)
    k = rng.uniform(0.0, k_max / size, size=(modes, 3))
    a = rng.standard_normal(modes)
    x = mesh.nodes
    field = (a[None, :] * np.prod(np.cos(x[:, None, :] * k[None, :, :]), axis=2)).sum(axis=1)
    field -= field.mean()
    field *= amplitude * size / np.sqrt(np.mean(field**2))
    return mesh.with_nodes(x + field[:, None] * nodal_normals(mesh))


def cell_half_size(mesh) -> float:
    """Half the largest extent of the whole cell: along an axis with a mirror plane, the
    largest distance to the plane (the mirrored cell reaches as far on the other side)."""
    x = mesh.nodes
    half = 0.5 * np.ptp(x, axis=0)
    for plane in mesh.symmetry_planes:
        half[plane.axis] = np.abs(x[:, plane.axis] - plane.offset).max()
    return float(half.max())
