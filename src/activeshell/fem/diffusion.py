"""One backward-Euler step of surface diffusion for a P2 nodal field.

``(M + Δt D K) T_new = M T`` with the consistent P2 mass ``M`` and Laplace–Beltrami stiffness
``K`` on the current surface. ``1ᵀK = 0``, so ``∫T dA`` is kept exactly; on mirror planes the
natural (zero-flux) condition is the symmetry condition. Used for the optional thickness
diffusion (``Material.thickness_diffusion``).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from activeshell.enums import ScalarSpace
from activeshell.fem.assembly import MatrixPattern
from activeshell.fem.element_geometry import ElementGeometry
from activeshell.fem.forms import local_matrices
from activeshell.fem.projection import solve_spd


class SurfaceDiffusion:
    """Backward-Euler diffusion on one mesh topology (the pattern is built once)."""

    def __init__(self, mesh) -> None:
        self.pattern = MatrixPattern(mesh.triangles, mesh.n_nodes)

    def __call__(self, geo: ElementGeometry, values: np.ndarray, dt_diffusivity: float
                 ) -> np.ndarray:
        """``T_new`` from nodal ``values`` after a step with ``Δt·D = dt_diffusivity``."""
        k_loc, m_loc = local_matrices(geo, ScalarSpace.P2)
        rhs = self.pattern.assemble(m_loc) @ values
        system = self.pattern.assemble(m_loc + dt_diffusivity * k_loc)
        return solve_spd(system, rhs, "thickness diffusion solve", x0=values)

    def matrices(self, geo: ElementGeometry) -> tuple[sp.csr_matrix, sp.csr_matrix]:
        """The P2 Laplace–Beltrami stiffness ``K`` and mass ``M`` on ``geo``'s surface."""
        k_loc, m_loc = local_matrices(geo, ScalarSpace.P2)
        return self.pattern.assemble(k_loc), self.pattern.assemble(m_loc)
