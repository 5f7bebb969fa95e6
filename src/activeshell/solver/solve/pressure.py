"""Constrain, factor and solve the assembled system, and the pressure of the volume constraint
(eq:Lagrangian-volume-change) by the Schur complement: ``x = x_f + P x_g`` from one factor and
the two right-hand sides ``[-f, g]``."""

from __future__ import annotations

import numpy as np

from activeshell.errors import SolverError
from activeshell.solver.solve.request import SolveRequest
from activeshell.solver.solve.system import Discretisation, Discretiser, System
from activeshell.solver.solve.timing import timed_phase
from activeshell.solver.volume import pressure_for_target


def solve_once(d: Discretisation, kind: Discretiser, system: System, request: SolveRequest,
               timings: dict[str, float]) -> tuple[np.ndarray, float, float | None]:
    """Constrain, factor and solve the assembled system; ``(x, P, P_rate)`` without the rigid
    motion the solve leaves free."""
    with timed_phase(timings, "constraints"):
        constrained = kind.constrain(d, system, request.implicit_dt > 0)
    rhs = np.stack([-system.f, system.g], axis=1)
    x_f, x_g = kind.solve_linear(d, system, constrained, rhs, timings)
    if not (np.all(np.isfinite(x_f)) and np.all(np.isfinite(x_g))):
        raise SolverError("the linear solve returned non-finite values")
    x, pressure, pressure_rate = with_pressure(d, system.g, x_f, x_g, request)
    return kind.without_rigid_motion(d, x), pressure, pressure_rate


def with_pressure(d: Discretisation, g: np.ndarray, x_f: np.ndarray, x_g: np.ndarray,
                  request: SolveRequest) -> tuple[np.ndarray, float, float | None]:
    """``x = x_f + P x_g`` with the pressure of the volume constraint (Schur complement).

    ``pressure_rate`` is the multiplier of the instantaneous constraint ``g·x = V̇`` (None
    without a rate, or when ``g·K⁻¹g <= 0``); ``request.volume_target = (V, dt)`` instead
    chooses P so that ``x + dt U`` (``base_nodes + dt U`` where given) encloses V. A
    degenerate constraint is an error only where the rate constraint gives P."""
    volume_rate, volume_target = request.volume_rate, request.volume_target
    multiplicity = d.surface.multiplicity
    stiffness = float(g @ x_g)
    pressure_rate = None
    if volume_rate is not None and stiffness > 0:
        pressure_rate = (volume_rate / multiplicity - float(g @ x_f)) / stiffness
    if volume_target is not None:
        pressure = pressure_for_volume(d, x_f, x_g, g, volume_target, request.anchor)
    elif volume_rate is None:
        return x_f, 0.0, pressure_rate
    elif pressure_rate is None:
        raise SolverError("volume constraint is degenerate (g·K⁻¹g <= 0)")
    else:
        pressure = pressure_rate
    return x_f + pressure * x_g, pressure, pressure_rate


def pressure_for_volume(d: Discretisation, x_f: np.ndarray, x_g: np.ndarray, g: np.ndarray,
                        target: tuple[float, float], nodes: np.ndarray) -> float:
    """P such that ``nodes + dt (U_f + P U_g)`` encloses the whole-cell volume ``V`` of
    ``target = (V, dt)`` (eq:Lagrangian-volume-change over one step)."""
    m = d.surface.multiplicity
    volume, dt = target
    return pressure_for_target(
        d.volume, nodes, x_f[: nodes.size].reshape(nodes.shape),
        x_g[: nodes.size].reshape(nodes.shape), float(g @ x_f) * m, float(g @ x_g) * m,
        volume, dt)
