"""What a solve reports beside its fields: the residual of the discrete balance, the strain
rates, every dissipation and power term (the pressure's power ``P ∫U·n dA`` among them), the
curvature, the passive tension and the time scales."""

from __future__ import annotations

import numpy as np

from activeshell.fem.assembly import assemble_vector
from activeshell.model.constitutive import max_principal_curvature
from activeshell.solver.solve.result import StepResult
from activeshell.solver.solve.system import Discretisation, Discretiser, System
from activeshell.solver.solve.time_scales import (
    bending_relaxation_time,
    tension_relaxation_time,
)


def relative_residual(d: Discretisation, kind: Discretiser, system: System, x_loc: np.ndarray,
                      pressure: float) -> float:
    """``|K x - P g + f| / max(|f|, |P g|)`` over the dofs the constraints do not replace."""
    r_e = kind.apply(system.K_e, x_loc) - pressure * system.g_e
    if system.f_e is not None:
        r_e += system.f_e
    residual_vec = d.reduced_residual(assemble_vector(d.l2g, r_e, d.n_dofs))
    scale = max(np.linalg.norm(system.f), abs(pressure) * np.linalg.norm(system.g), 1e-300)
    return float(np.linalg.norm(residual_vec) / scale)


def diagnose(d: Discretisation, kind: Discretiser, system: System, x: np.ndarray,
             pressure: float, pressure_rate: float | None) -> StepResult:
    """Residual of the discrete balance, strain rates, dissipation and power terms (the
    pressure's power ``P ∫U·n dA`` among them), curvature and the tension time scale."""
    x_loc = x[d.l2g]
    residual = relative_residual(d, kind, system, x_loc, pressure)
    E, totals, densities, passive_tension = d.elements.diagnostics(x_loc)
    flux = float(system.g @ x)
    totals["P_pressure"] = pressure * flux
    velocity, director_rate, theta = kind.fields(d, x)
    return StepResult(
        velocity=velocity, director_rate=director_rate, theta=theta, pressure=float(pressure),
        volume_rate=flux * d.surface.multiplicity, strain_rates=E, totals=totals,
        densities=densities, residual=residual, solver=kind.linear_name, n_dofs=d.n_dofs,
        mean_curvature=d.H, max_curvature=max_principal_curvature(d.H, d.G), geometry=d.geo,
        pressure_rate=pressure_rate,
        passive_tension=passive_tension,
        # a linearly implicit elastic moment sets no step limit
        bending_time=(float("inf") if d.elements.bending is not None else
                      bending_relaxation_time(d.T, kind.material, kind.terms.passive_weight)),
        tension_time=tension_relaxation_time(d.T, d.zeta, d.H, d.G, kind.material,
                                             kind.terms.passive_weight))
