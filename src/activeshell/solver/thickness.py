"""The thickness update of one step (eq:thickness), in the scheme ``time.thickness_scheme``.

Every scheme integrates ``Ṫ = -T a:Δ - T k_d + v_p (1 - H T)`` over the step with the nodal
a:Δ and H of the step's solve (the nodes move with the material, so this is the material
derivative); with a thickness diffusion D > 0 a backward-Euler diffusion step
``(M + ΔtDK) T_{n+1} = M T*`` follows on the surface ``x_n`` (Lie splitting).
"""

from __future__ import annotations

import numpy as np

from activeshell.enums import ThicknessScheme
from activeshell.errors import ParameterError
from activeshell.model.parameters import Material
from activeshell.solver.cells import CellKind
from activeshell.solver.record import Snapshot
from activeshell.solver.state import Bdf2Weights, History


class ThicknessUpdate:
    """``T_{n+1}`` of a snapshot's step on the moved surface, for one scheme and material."""

    def __init__(self, scheme: ThicknessScheme, material: Material, cell: CellKind) -> None:
        self.scheme = ThicknessScheme(scheme)
        self.material = material
        self.cell = cell

    def rate(self, snap: Snapshot) -> np.ndarray:
        """``Ṫ = -T a:Δ - T k_d + v_p (1 - H T)`` at the nodes (eq:thickness)."""
        T = snap.state.thickness
        m = self.material
        return (-T * snap.divergence - T * m.depolymerization
                + m.polymerization * (1.0 - snap.mean_curvature * T))

    def __call__(self, snap: Snapshot, moved_nodes: np.ndarray) -> np.ndarray:
        """The local update of the scheme, then the optional diffusion step."""
        if self.scheme is ThicknessScheme.CONSERVATIVE:
            thickness = self.conservative(snap, moved_nodes)
        else:
            thickness = self.local(snap)
        diffusivity = self.material.thickness_diffusion
        if diffusivity > 0 and snap.dt > 0:
            mesh = snap.state.mesh
            thickness = self.cell.diffuse(mesh, snap.result.geometry, thickness,
                                          snap.dt * diffusivity)
        return thickness

    def local(self, snap: Snapshot) -> np.ndarray:
        """``T*`` from ``Ṫ = -λ T + v_p``, ``λ = a:Δ_{n+1} + k_d + v_p H_n``.

        ``semi_implicit`` is eq:thickness_discrete, ``T_{n+1} = (T_n + Δt v_p)/(1 + Δt λ)``;
        ``exponential`` integrates the same linear equation exactly over the step,
        ``T_{n+1} = T_n e^{-λΔt} + v_p Δt φ(-λΔt)`` with ``φ(z) = (e^z - 1)/z`` — same data,
        a smaller first-order error, and positive for any Δt.
        """
        state, dt, m = snap.state, snap.dt, self.material
        lam = self.decay_rate(snap)
        if self.scheme is ThicknessScheme.EXPONENTIAL:
            z = -lam * dt
            small = np.abs(z) < 1e-8
            phi = np.where(small, 1.0 + 0.5 * z, np.expm1(z) / np.where(small, 1.0, z))
            return state.thickness * np.exp(z) + dt * m.polymerization * phi
        denom = 1.0 + dt * lam
        if np.any(denom <= 0):
            raise ParameterError(
                f"time step {dt:g} too large at t = {state.time:g}: the semi-implicit thickness "
                "update loses positivity (strong compression); reduce time.dt, use adaptive "
                "steps or time.thickness_scheme = 'exponential'")
        return (state.thickness + dt * m.polymerization) / denom

    def decay_rate(self, snap: Snapshot) -> np.ndarray:
        """``λ = a:Δ + k_d + v_p H`` at the nodes: eq:thickness is ``Ṫ = -λ T + v_p``."""
        m = self.material
        return snap.divergence + m.depolymerization + m.polymerization * snap.mean_curvature

    def two_step(self, snap: Snapshot, history: History, moved_nodes: np.ndarray,
                 weights: Bdf2Weights) -> np.ndarray | None:
        """``T_{n+1}`` of a two-step (``time.scheme = "bdf2"``, ``weights = (a, b, β)``) step
        that ends at ``moved_nodes``, None where it is not positive.

        ``semi_implicit``: the two-step form of eq:thickness_discrete,
        ``T_{n+1} (1 + β Δt λ) = a T_n - b T_{n-1} + β Δt v_p``, λ of the snapshot's solve.
        ``conservative``: :meth:`conservative_two_step`."""
        if self.scheme is ThicknessScheme.CONSERVATIVE:
            return self.conservative_two_step(snap, history, moved_nodes)
        a, b, beta = weights
        dt, vp = snap.dt, self.material.polymerization
        numerator = a * snap.state.thickness - b * history.thickness + beta * dt * vp
        denominator = 1.0 + beta * dt * self.decay_rate(snap)
        if np.any(numerator <= 0) or np.any(denominator <= 0):
            return None
        return numerator / denominator

    def conservative_two_step(self, snap: Snapshot, history: History,
                              moved_nodes: np.ndarray) -> np.ndarray | None:
        """``T_{n+1}`` from ``Θ = T J`` (J = dA/dA_n), as :meth:`conservative` does, with what
        a two-step scheme knows: J at the three surfaces ``x_{n-1}, x_n, x_{n+1}``, taken
        quadratic in time through them, and H halfway, the mean of the previous and this
        step's solve (docs/model.md §7.6). The linear equation ``Θ' = -μ Θ + v_p J(t)`` is
        then integrated exactly over the step (``s = t - t_n``, ``J = 1 + c1 s + c2 s²``):

            Θ_{n+1} = T_n e^{-μΔt} + v_p Δt (φ1 + c1 Δt φ2 + 2 c2 Δt² φ3)(-μΔt).

        Its local error is O(Δt³) (J to third order, μ to second), so the scheme adds no error
        of its own to BDF2's second order, and nothing of the stretching that the surfaces
        carry is lost at any Δt."""
        state, dt, m = snap.state, snap.dt, self.material
        mesh = state.mesh
        J_next = self.cell.area_ratio(mesh, moved_nodes)
        J_prev = self.cell.area_ratio(mesh, mesh.nodes + history.displacement)
        j1, j2 = quadratic_in_step(J_prev, J_next, history.dt, dt)
        H = snap.mean_curvature
        if history.mean_curvature is not None:
            H = 0.5 * (H + history.mean_curvature)
        z = -(m.depolymerization + m.polymerization * H) * dt
        theta = cortex_after_step(state.thickness, z, m.polymerization * dt, j1, j2)
        if np.any(theta <= 0) or np.any(J_next <= 0):
            return None
        return theta / J_next

    def conservative(self, snap: Snapshot, moved_nodes: np.ndarray) -> np.ndarray:
        """``T_{n+1}`` from the cortex per material area, ``Θ = T J`` (J = dA/dA_n):

        ``Θ' = -μ Θ + v_p J(t)``, ``μ = k_d + v_p H_n``, is eq:thickness without its
        divergence term, because ``J' = J a:Δ`` exactly. J comes from the two surfaces
        (the cell's nodal area ratio), taken linear over the step, and the linear equation is
        integrated exactly:
        ``Θ_{n+1} = T_n e^{-μΔt} + v_p Δt (φ1(-μΔt) + (J_{n+1} - 1) φ2(-μΔt))``.
        The stretching of the surface is thus carried to round-off at any Δt; what remains is
        the first-order error of holding H at H_n over the step."""
        state, dt, m = snap.state, snap.dt, self.material
        J = self.cell.area_ratio(state.mesh, moved_nodes)
        z = -(m.depolymerization + m.polymerization * snap.mean_curvature) * dt
        return cortex_after_step(state.thickness, z, m.polymerization * dt, J - 1.0) / J


def cortex_after_step(thickness: np.ndarray, z: np.ndarray, vp_dt: float, j1: np.ndarray,
                      j2: np.ndarray | None = None) -> np.ndarray:
    """``Θ_{n+1}`` of ``Θ' = -μ Θ + v_p J(t)`` from ``Θ_n = T_n`` over one step, exactly, for
    ``J(t_n + τΔt) = 1 + j1 τ + j2 τ²`` (τ in [0, 1]), ``z = -μΔt`` and ``vp_dt = v_p Δt``:
    ``T_n e^z + v_p Δt (φ1(z) + j1 φ2(z) + 2 j2 φ3(z))``, since
    ``∫_0^1 e^{z(1-τ)} τ^k dτ = k! φ_{k+1}(z)``."""
    phi1, phi2 = _phi(z)
    source = phi1 + j1 * phi2
    if j2 is not None:
        source = source + 2.0 * j2 * _phi3(z)
    return thickness * np.exp(z) + vp_dt * source


def quadratic_in_step(previous: np.ndarray, following: np.ndarray, dt_previous: float,
                      dt: float) -> tuple[np.ndarray, np.ndarray]:
    """``(j1, j2)`` of ``J(t_n + τΔt) = 1 + j1 τ + j2 τ²``, the quadratic through ``J = 1`` at
    ``t_n``, ``previous`` at ``t_n - Δt_{n-1}`` and ``following`` at ``t_n + Δt``."""
    c2 = ((following - 1.0) / dt + (previous - 1.0) / dt_previous) / (dt + dt_previous)
    c1 = (following - 1.0) / dt - c2 * dt
    return c1 * dt, c2 * dt * dt


def _phi3(z: np.ndarray) -> np.ndarray:
    """``φ3(z) = (e^z - 1 - z - z²/2)/z³``, by series where z is small (|z| < 0.01, where
    the difference loses about 4 digits)."""
    small = np.abs(z) < 1e-2
    safe = np.where(small, 1.0, z)
    series = 1 / 6 + z / 24 + z * z / 120 + z**3 / 720 + z**4 / 5040
    return np.where(small, series, (np.expm1(safe) - safe - safe * safe / 2) / safe**3)


def _phi(z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``φ1(z) = (e^z - 1)/z`` and ``φ2(z) = (e^z - 1 - z)/z²``, by series where z is small."""
    small = np.abs(z) < 1e-3
    safe = np.where(small, 1.0, z)
    phi1 = np.where(small, 1.0 + z / 2 + z * z / 6, np.expm1(safe) / safe)
    phi2 = np.where(small, 0.5 + z / 6 + z * z / 24, (np.expm1(safe) - safe) / (safe * safe))
    return phi1, phi2
