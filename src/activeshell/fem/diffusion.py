"""One backward-Euler step of surface diffusion for a P2 nodal field.

``(M + Δt D K) T_new = M T`` with the consistent P2 mass ``M`` and Laplace–Beltrami stiffness
``K`` on the current surface. ``1ᵀK = 0``, so ``∫T dA`` is kept exactly; on mirror planes the
natural (zero-flux) condition is the symmetry condition. Used for the optional thickness
diffusion (``Material.thickness_diffusion``).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import cg

from activeshell.errors import SolverError
from activeshell.fem.assembly import MatrixPattern
from activeshell.fem.geometry import ElementGeometry


class SurfaceDiffusion:
    """Backward-Euler diffusion on one mesh topology (the pattern is built once)."""

    def __init__(self, mesh) -> None:
        self.triangles = mesh.triangles
        self.n_nodes = mesh.n_nodes
        self.pattern = MatrixPattern(mesh.triangles, mesh.n_nodes)

    def __call__(self, geo: ElementGeometry, values: np.ndarray, dt_diffusivity: float
                 ) -> np.ndarray:
        """``T_new`` from nodal ``values`` after a step with ``Δt·D = dt_diffusivity``."""
        w = geo.weights
        m_loc = np.einsum("eq,qa,qb->eab", w, geo.p2, geo.p2)
        k_loc = np.einsum("eq,eqak,eqbk->eab", w, geo.dp2, geo.dp2)
        mass = self.pattern.assemble(m_loc)
        system = self.pattern.assemble(m_loc + dt_diffusivity * k_loc)
        rhs = mass @ values
        precond = sp.diags(1.0 / system.diagonal())
        sol, info = cg(system, rhs, x0=values, rtol=1e-12, atol=0.0, maxiter=2000, M=precond)
        if info != 0:
            raise SolverError(f"thickness diffusion solve did not converge (cg info {info})")
        return sol
