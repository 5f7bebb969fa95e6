"""Integral measures of a P2 surface: area, enclosed volume, centroid (exact quadrature)."""

from __future__ import annotations

import numpy as np

from activeshell.geometry.symmetry import reference_point


def _qp_geometry(mesh):
    from activeshell.fem.geometry import element_geometry

    return element_geometry(mesh)


def surface_area(mesh) -> float:
    """Area of the simulated surface (the reduced domain itself, not the whole cell)."""
    geo = _qp_geometry(mesh)
    return float(geo.weights.sum())


def enclosed_volume(mesh) -> float:
    """Volume enclosed by the surface, ``(1/3) ∫ (x - p)·n dA`` (whole cell for reduced domains).

    ``p`` lies on every symmetry plane so the mirror faces contribute nothing; the result is
    multiplied by the number of mirror copies. Exact for P2 surfaces with degree-4 quadrature.
    Negative when the normals point inward.
    """
    geo = _qp_geometry(mesh)
    p = reference_point(mesh.symmetry_planes)
    integrand = np.einsum("eqi,eqi->eq", geo.points - p, geo.normals)
    return float(mesh.multiplicity * (integrand * geo.weights).sum() / 3.0)
