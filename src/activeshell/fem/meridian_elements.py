"""Isoparametric P2 elements on the meridian of a surface of revolution, at Gauss points.

The meridian is a chain of P2 elements in the ``(r, z)`` half-plane, nodes ordered along the
arc (element ``e`` has nodes ``2e, 2e + 1, 2e + 2``: vertex, mid-node, vertex). Every surface
quantity is per unit area of the whole surface of revolution: the weights carry the factor
``2π r``. The outward normal of a meridian running from the north pole (top) down to the south
pole is ``n = (-t_z, t_r)``, ``t`` the unit tangent.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import scipy.sparse as sp
from scipy.linalg import solveh_banded

from activeshell.fem.assembly import MatrixPattern


def p2_values_1d(s: np.ndarray) -> np.ndarray:
    """The P2 shape functions on ξ ∈ [0, 1] (vertex, mid-node, vertex) at ``s (n,)``,
    ``(n, 3)``."""
    return np.stack([(1 - s) * (1 - 2 * s), 4 * s * (1 - s), s * (2 * s - 1)], axis=1)


def p2_derivatives_1d(s: np.ndarray) -> np.ndarray:
    """Their ξ-derivatives at ``s (n,)``, ``(n, 3)``."""
    return np.stack([4 * s - 3, 4 - 8 * s, 4 * s - 1], axis=1)


@lru_cache(maxsize=8)
def gauss_rule(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss–Legendre points and weights on [0, 1] (exact to degree ``2n - 1``; computed once
    per ``n``, read-only: numpy's rule costs a third of a millisecond, several times a step)."""
    x, w = np.polynomial.legendre.leggauss(n)
    points, weights = 0.5 * (x + 1.0), 0.5 * w
    points.setflags(write=False)
    weights.setflags(write=False)
    return points, weights


@dataclass(frozen=True, eq=False)
class MeridianGeometry:
    """Geometry and shape functions at the Gauss points of every meridian element.

    Shapes: ``points (ne, nq, 2)`` as ``(r, z)``, ``tangents`` and ``normals (ne, nq, 2)``
    (unit), ``weights (ne, nq)`` (Gauss weight × arc-length element × 2πr), ``p2 (nq, 3)``,
    ``dp2 (ne, nq, 3)`` (derivatives along the arc), ``p1 (nq, 2)`` and ``dp1 (ne, nq, 2)``
    for the vertex fields, ``elements (ne, 3)`` the node numbers of each element.
    """

    points: np.ndarray
    tangents: np.ndarray
    normals: np.ndarray
    weights: np.ndarray
    p2: np.ndarray
    dp2: np.ndarray
    p1: np.ndarray
    dp1: np.ndarray
    elements: np.ndarray

    @property
    def radius(self) -> np.ndarray:
        """Distance to the axis at the points, ``(ne, nq)``."""
        return self.points[..., 0]

    def interpolate(self, nodal: np.ndarray) -> np.ndarray:
        """A P2 nodal field ``(n_nodes, ...)`` at the points, ``(ne, nq, ...)``."""
        values = np.asarray(nodal)[self.elements]
        return np.einsum("qa,ea...->eq...", self.p2, values)

    def integrate(self, values: np.ndarray) -> float:
        """``∫ f dA`` over the surface of revolution of point values ``(ne, nq)``."""
        return float((values * self.weights).sum())

    def element_means(self, values: np.ndarray) -> np.ndarray:
        """Area-weighted mean of point values ``(ne, nq)`` over each element, ``(ne,)``."""
        return (values * self.weights).sum(axis=1) / self.weights.sum(axis=1)


def p2_chain(n_elements: int) -> np.ndarray:
    """Node numbers ``(ne, 3)`` of a chain of P2 elements numbered along the arc."""
    first = 2 * np.arange(n_elements)
    return np.stack([first, first + 1, first + 2], axis=1)


def meridian_geometry(nodes: np.ndarray, n_points: int = 4) -> MeridianGeometry:
    """The geometry of the P2 meridian through ``nodes (2 ne + 1, 2)`` at ``n_points`` Gauss
    points per element (no point lies on the axis, where the azimuthal terms are singular)."""
    nodes = np.asarray(nodes, dtype=float)
    elements = p2_chain((nodes.shape[0] - 1) // 2)
    s, w = gauss_rule(n_points)
    p2 = p2_values_1d(s)                                        # (nq, 3)
    dp2_ref = p2_derivatives_1d(s)                              # (nq, 3)
    x = nodes[elements]                                         # (ne, 3, 2)
    points = np.einsum("qa,eac->eqc", p2, x)
    dx = np.einsum("qa,eac->eqc", dp2_ref, x)
    jac = np.linalg.norm(dx, axis=-1)                           # ds/dξ
    tangents = dx / jac[..., None]
    normals = np.stack([-tangents[..., 1], tangents[..., 0]], axis=-1)
    weights = 2.0 * np.pi * points[..., 0] * jac * w
    p1 = np.stack([1.0 - s, s], axis=1)
    dp1 = np.stack([-1.0 / jac, 1.0 / jac], axis=-1)
    return MeridianGeometry(points, tangents, normals, weights, p2,
                            dp2_ref[None] / jac[..., None], p1, dp1, elements)


def _assemble(geo: MeridianGeometry, local: np.ndarray) -> sp.csr_matrix:
    """The global P2 matrix of element matrices ``local (ne, 3, 3)``, summed into the chain's
    CSR pattern (built once per number of elements)."""
    return _chain_pattern(geo.elements.shape[0]).assemble(local)


@lru_cache(maxsize=16)
def _chain_pattern(n_elements: int) -> MatrixPattern:
    """The CSR pattern of a chain of ``n_elements`` P2 elements."""
    return MatrixPattern(p2_chain(n_elements), 2 * n_elements + 1)


def solve_chain_spd(matrix: sp.spmatrix, rhs: np.ndarray) -> np.ndarray:
    """``matrix⁻¹ rhs`` for a symmetric positive definite matrix of a P2 chain (its nodes
    couple at most two apart along the arc): a banded Cholesky solve, direct, so an integral
    the system keeps (``1ᵀM c``) is kept to round-off."""
    a = matrix.tocoo()
    lower = a.row >= a.col
    offset = a.row[lower] - a.col[lower]
    if offset.size and offset.max() > 2:
        raise ValueError("not the matrix of a P2 chain: entries more than two nodes apart")
    band = np.zeros((3, matrix.shape[0]))
    np.add.at(band, (offset, a.col[lower]), a.data[lower])
    return solveh_banded(band, rhs, lower=True)


def diffuse_on_meridian(geo: MeridianGeometry, values: np.ndarray, dt_diffusivity: float
                        ) -> np.ndarray:
    """One backward-Euler step ``(M + Δt D K) T_new = M T`` of surface diffusion of an
    axisymmetric P2 field (the Laplace–Beltrami stiffness of a field of s alone is
    ``∫ T_{,s} φ_{,s} dA``); ``1ᵀK = 0`` keeps ``∫T dA`` exactly, and the natural condition
    is the symmetry condition on the axis and on the mirror."""
    stiffness, mass = scalar_matrices_on_meridian(geo)
    return solve_chain_spd(mass + dt_diffusivity * stiffness, mass @ values)


def scalar_matrices_on_meridian(geo: MeridianGeometry) -> tuple[sp.csr_matrix, sp.csr_matrix]:
    """The P2 Laplace–Beltrami stiffness ``∫ c_{,s} φ_{,s} dA`` of a field of s alone and the
    mass ``∫ c φ dA``, with the area measure 2πr ds."""
    m_loc = np.einsum("eq,qa,qb->eab", geo.weights, geo.p2, geo.p2)
    k_loc = np.einsum("eq,eqa,eqb->eab", geo.weights, geo.dp2, geo.dp2)
    return _assemble(geo, k_loc), _assemble(geo, m_loc)


def project_to_nodes(geo: MeridianGeometry, values: np.ndarray) -> np.ndarray:
    """Nodal values ``(n_nodes, k)`` of the L2 projections of point values ``(ne, nq, k)`` on
    the P2 meridian (the area measure 2πr ds, as in 3D)."""
    el = geo.elements
    n = int(el.max()) + 1
    mass = _assemble(geo, np.einsum("eq,qa,qb->eab", geo.weights, geo.p2, geo.p2))
    rhs_loc = np.einsum("eq,qa,eqk->eak", geo.weights, geo.p2, values)
    rhs = np.stack([np.bincount(el.ravel(), rhs_loc[..., k].ravel(), minlength=n)
                    for k in range(values.shape[-1])], axis=1)
    return solve_chain_spd(mass, rhs)
