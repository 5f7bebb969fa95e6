"""L2 projection of quadrature-point fields onto the P2 nodes (consistent mass matrix).

The thickness update needs the surface divergence a:Δ and the mean curvature H at the nodes.
A lumped P2 mass has zero or negative corner entries, so we solve with the consistent mass:
by a sparse direct solver given to the projector (one factorisation for every column, the
analysis kept per topology), or by Jacobi-preconditioned conjugate gradients to 1e-12 (the P2
mass matrix is well conditioned), one column at a time.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import cg

from activeshell.errors import SolverError
from activeshell.fem.assembly import MatrixPattern
from activeshell.fem.element_geometry import ElementGeometry


class P2Projector:
    """Projector for one mesh topology (the mass pattern is built once). ``linear``: a sparse
    direct solver (``factor(A, symmetric)``, ``solve(rhs)``, ``wants_upper``; see
    :mod:`activeshell.solver.linear`) for the mass systems, else conjugate gradients."""

    def __init__(self, mesh, linear=None) -> None:
        self.triangles = mesh.triangles
        self.n_nodes = mesh.n_nodes
        self.linear = linear
        upper = linear is not None and linear.wants_upper
        self.pattern = MatrixPattern(mesh.triangles, mesh.n_nodes, upper=upper)

    def __call__(self, geo: ElementGeometry, values: np.ndarray) -> np.ndarray:
        """Nodal values ``(n_nodes, k)`` of the projections of ``values (ne, nq, k)``."""
        m_loc = np.einsum("eq,qa,qb->eab", geo.weights, geo.p2, geo.p2)
        mass = self.pattern.assemble(m_loc)
        rhs_loc = np.einsum("eq,qa,eqk->eak", geo.weights, geo.p2, values)
        rhs = np.stack([np.bincount(self.triangles.ravel(), weights=rhs_loc[..., k].ravel(),
                                    minlength=self.n_nodes)
                        for k in range(values.shape[-1])], axis=1)
        if self.linear is not None:
            self.linear.factor(mass, symmetric=True)
            return self.linear.solve(rhs)
        return np.stack([solve_spd(mass, rhs[:, k], "L2 projection", maxiter=1000)
                         for k in range(rhs.shape[1])], axis=1)


def solve_spd(matrix: sp.csr_matrix, rhs: np.ndarray, what: str,
              x0: np.ndarray | None = None, maxiter: int = 2000) -> np.ndarray:
    """Jacobi-preconditioned CG to 1e-12 for the well-conditioned mass-like P2 systems."""
    precond = sp.diags(1.0 / matrix.diagonal())
    sol, info = cg(matrix, rhs, x0=x0, rtol=1e-12, atol=0.0, maxiter=maxiter, M=precond)
    if info != 0:
        raise SolverError(f"{what} did not converge (cg info {info})")
    return sol
