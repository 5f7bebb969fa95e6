"""Isoparametric P2 surface geometry at quadrature points.

Each quadrature point carries an orthonormal tangent frame ``(e1, e2)`` obtained by Gram–Schmidt
from the covariant basis ``x_{,ξ}``; all surface tensors are stored in that frame, so the metric is
the identity and co- and contravariant components coincide (``a_{αβ} = a^{αβ} = δ_{αβ}``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from activeshell.fem.elements import cr_gradients, cr_values, p2_gradients, p2_values
from activeshell.fem.quadrature import triangle_rule


@dataclass(frozen=True, eq=False)
class ElementGeometry:
    """Geometry and shape functions at the quadrature points of every element.

    Shapes: ``points (ne, nq, 3)``, ``frames (ne, nq, 3, 2)`` (columns e1, e2), ``normals
    (ne, nq, 3)`` (outward), ``weights (ne, nq)`` (quadrature weight times area element),
    ``p2 (nq, 6)``, ``dp2 (ne, nq, 6, 2)`` (gradients along e1, e2), ``cr (nq, 3)``,
    ``dcr (ne, nq, 3, 2)``, ``triangles (ne, 6)`` the P2 connectivity the geometry was built on.
    """

    points: np.ndarray
    frames: np.ndarray
    normals: np.ndarray
    weights: np.ndarray
    p2: np.ndarray
    dp2: np.ndarray
    cr: np.ndarray
    dcr: np.ndarray
    triangles: np.ndarray

    @property
    def n_qp(self) -> int:
        return self.p2.shape[0]

    def interpolate(self, nodal: np.ndarray) -> np.ndarray:
        """A P2 nodal field ``(n_nodes, ...)`` at the quadrature points, ``(ne, nq, ...)``."""
        values = np.asarray(nodal)[self.triangles]
        if values.ndim == 2:
            return np.einsum("qa,ea->eq", self.p2, values)
        return np.einsum("qa,ea...->eq...", self.p2, values)

    def integrate(self, values: np.ndarray) -> float:
        """``∫ f dA`` over the simulated surface of point values ``(ne, nq)``."""
        return float((values * self.weights).sum())

    def element_means(self, values: np.ndarray) -> np.ndarray:
        """Area-weighted mean of point values ``(ne, nq)`` over each element, ``(ne,)``."""
        return (values * self.weights).sum(axis=1) / self.weights.sum(axis=1)


def p2_jacobian(dphi_ref: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Covariant basis ``x_{,ξ}`` ``(ne, nq, 3, 2)`` of elements with P2 nodes ``x (ne, 6, 3)``
    at points with reference gradients ``dphi_ref (nq, 6, 2)``."""
    return np.stack([np.matmul(dphi_ref[..., k], x) for k in range(2)], axis=-1)


def element_geometry(mesh, degree: int = 4) -> ElementGeometry:
    """Evaluate the P2 geometry of ``mesh`` with a quadrature rule of ``degree``."""
    rule = triangle_rule(degree)
    bary = rule.barycentric
    phi = p2_values(bary)                      # (nq, 6)
    dphi_ref = p2_gradients(bary)              # (nq, 6, 2)
    x = mesh.nodes[mesh.triangles]             # (ne, 6, 3)
    points = np.matmul(phi, x)                                              # (ne, nq, 3)
    jac = p2_jacobian(dphi_ref, x)                                          # (ne, nq, 3, 2)

    g1 = jac[..., 0]
    e1 = g1 / np.linalg.norm(g1, axis=-1, keepdims=True)
    normal = np.cross(g1, jac[..., 1])
    normal /= np.linalg.norm(normal, axis=-1, keepdims=True)
    e2 = np.cross(normal, e1)
    frames = np.stack([e1, e2], axis=-1)

    L = np.einsum("eqia,eqik->eqak", frames, jac)  # ds = L dξ
    det = L[..., 0, 0] * L[..., 1, 1] - L[..., 0, 1] * L[..., 1, 0]
    Linv = np.empty_like(L)
    Linv[..., 0, 0] = L[..., 1, 1] / det
    Linv[..., 1, 1] = L[..., 0, 0] / det
    Linv[..., 0, 1] = -L[..., 0, 1] / det
    Linv[..., 1, 0] = -L[..., 1, 0] / det
    weights = 0.5 * rule.weights[None, :] * np.abs(det)

    dp2 = np.matmul(dphi_ref[None], Linv)                    # (ne, nq, 6, 2)
    dcr = np.matmul(cr_gradients(bary.shape[0])[None], Linv)  # (ne, nq, 3, 2)
    return ElementGeometry(points, frames, normal, weights, phi, dp2, cr_values(bary), dcr,
                           mesh.triangles)
