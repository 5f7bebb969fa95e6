"""The regulator's update over one step (:mod:`activeshell.model.regulator`, docs/model.md §9).

The nodes move with the material, so the P2 basis functions are carried by the flow and, for
``y = M c`` (``M`` the consistent mass on the moving surface), the conservation law reads
``dy/dt = -D K c + (k_on M 1 - k_off M c)``: the transport is exact in the motion of ``M``.
Summed over the nodes, ``1ᵀ y = ∫ c dA`` and ``1ᵀ K = 0``, so without reactions the total is
kept to the round-off of one sparse direct solve, at any step size and through either scheme:

* first order: the reactions integrated exactly over the step, the diffusion implicitly,
  ``(M_{n+1} + Δt D K_{n+1}) c_{n+1} = e^{-k_off Δt} M_n c_n + k_on Δt φ1(-k_off Δt) M_{n+1} 1``
  (with D = 0 on a still surface: ``c → k_on/k_off`` at the rate ``k_off``, exactly);
* the two-step BDF2 of ``time.scheme = "bdf2"``,
  ``(M_{n+1}(1 + βΔt k_off) + βΔt D K_{n+1}) c_{n+1} = a M_n c_n - b M_{n-1} c_{n-1} +
  βΔt k_on M_{n+1} 1``.
"""

from __future__ import annotations

import numpy as np

from activeshell.model.regulator import Regulator
from activeshell.solver.state import Bdf2Weights


class RegulatorUpdate:
    """``c_{n+1}`` of a step, on a kind of cell (which gives the mass and stiffness)."""

    def __init__(self, regulator: Regulator, cell) -> None:
        self.regulator = regulator
        self.cell = cell
        self._recent: list[tuple[np.ndarray, tuple]] = []  # (nodes, (K, M)), newest last
        self._weighted: tuple | None = None  # (c_n, x_n, M_n c_n)

    def matrices(self, mesh) -> tuple:
        """``(K, M)`` on ``mesh``; the last few surfaces are kept (a step's end surface is the
        next step's start, and its row measures it too)."""
        for nodes, found in self._recent:
            if nodes is mesh.nodes:
                return found
        found = self.cell.scalar_matrices(mesh)
        self._recent = [*self._recent[-2:], (mesh.nodes, found)]
        return found

    def total(self, mesh, c: np.ndarray) -> float:
        """``∫ c dA`` over the simulated part of the cell."""
        return float(np.sum(self.matrices(mesh)[1] @ c))

    def first_order(self, mesh, c: np.ndarray, moved, dt: float) -> np.ndarray:
        """``c_{n+1}`` on the surface ``moved`` (the same nodes as ``mesh``, moved)."""
        r = self.regulator
        stiffness_1, mass_1 = self.matrices(moved)
        z = -r.k_off * dt
        rhs = np.exp(z) * self._mass_times(mesh, c) + r.k_on * dt * _phi1(z) * mass_1.sum(
            axis=1).A1
        return self.cell.solve_scalar(mass_1 + (dt * r.diffusion) * stiffness_1, rhs)

    def two_step(self, mesh, c: np.ndarray, previous_mesh, previous: np.ndarray, moved,
                 dt: float, weights: Bdf2Weights) -> np.ndarray:
        """``c_{n+1}`` of the variable-step BDF2 (``weights = (a, b, β)``)."""
        a, b, beta = weights
        r = self.regulator
        stiffness_1, mass_1 = self.matrices(moved)
        h = beta * dt
        before = self._mass_times(previous_mesh, previous)  # first: the kept product
        rhs = a * self._mass_times(mesh, c) - b * before + h * r.k_on * mass_1.sum(axis=1).A1
        return self.cell.solve_scalar(
            mass_1 * (1.0 + h * r.k_off) + (h * r.diffusion) * stiffness_1, rhs)


    def _mass_times(self, mesh, c: np.ndarray) -> np.ndarray:
        """``M c`` on ``mesh``. The last product is kept with its ``c``: the two-step scheme
        needs ``M_{n-1} c_{n-1}`` again one step later, for the same array ``c_{n-1}``."""
        kept = self._weighted
        if kept is not None and kept[0] is c and (kept[1] is mesh.nodes or np.allclose(
                kept[1], mesh.nodes, rtol=0.0, atol=1e-12)):
            return kept[2]
        product = self.matrices(mesh)[1] @ c
        self._weighted = (c, mesh.nodes, product)
        return product


def _phi1(z: float) -> float:
    """``(e^z - 1)/z``, 1 at z = 0."""
    return float(np.expm1(z) / z) if abs(z) > 1e-12 else 1.0 + 0.5 * z
