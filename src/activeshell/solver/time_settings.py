"""How large each time step is: fixed, or adaptive within stability and accuracy limits."""

from __future__ import annotations

from collections.abc import Mapping

from pydantic import Field, model_validator

from activeshell.enums import GeometryUpdate, ImplicitTension, ThicknessScheme, TimeScheme
from activeshell.errors import ParameterError
from activeshell.model.parameters import Material
from activeshell.settings import Settings


class TimeControl(Settings):
    """Fixed or adaptive time step (``dt`` is the fixed / largest step).

    Adaptive steps take the largest Δt with ``|U_a - U_b| Δt <= cfl |x_a - x_b|`` on every
    half-edge (the Lagrangian mesh cannot tangle; a rigid motion is free), ``Δt <= tension_cfl
    · t_tension`` (stability of the explicit surface update under tension, docs/model.md §7.3)
    and ``max|Ṫ/T| Δt <= max_thickness_change``, at most ``dt``, growing by at most 1.5× per
    step and never below ``dt_min``: an adaptive run whose limits ask for no more than
    ``dt_min`` ends there (stop reason ``step_at_dt_min``). With the linearly implicit
    geometry update the tension limit does not apply. With a ``tolerance`` each step is also
    checked against two half steps (step doubling); a step whose error estimate exceeds the
    tolerance is rejected and retried smaller. ``scheme = "extrapolated"`` always takes the
    step and the two half steps and keeps their Richardson extrapolation, which is second
    order (docs/model.md §7.5).
    """

    @property
    def implicit_geometry(self) -> bool:
        return self.geometry_update is GeometryUpdate.LINEARLY_IMPLICIT

    @property
    def lags_passive_tension(self) -> bool:
        """The linearly implicit update also takes the previous solve's passive tension."""
        return self.implicit_geometry and self.implicit_tension is ImplicitTension.TOTAL

    dt: float = Field(0.02, gt=0, description="time step (maximum step if adaptive)")
    t_end: float = Field(1.0, gt=0)
    adaptive: bool = Field(False, description="limit dt by cfl and max_thickness_change")
    cfl: float = Field(0.25, gt=0, le=1.0, description="max |U_a - U_b| dt / |x_a - x_b| over "
                       "half-edges (adaptive)")
    tension_cfl: float = Field(1.0, gt=0, description="dt / tension relaxation time, the "
                               "explicit surface update's stability limit (adaptive; "
                               "docs/model.md §7.3)")
    max_thickness_change: float = Field(0.05, gt=0, lt=1.0,
                                        description="max relative thickness change per step")
    dt_min: float = Field(1e-6, gt=0, description="smallest adaptive step: a run whose step "
                          "limits ask for no more ends there (status 'step_at_dt_min')")
    thickness_scheme: ThicknessScheme = Field(
        ThicknessScheme.SEMI_IMPLICIT,
        description="eq:thickness_discrete, its exact exponential form, or 'conservative': "
        "T dA carried exactly with the moving surface (docs/running.md)")
    geometry_update: GeometryUpdate = Field(
        GeometryUpdate.EXPLICIT, description="explicit x + Δt U (the paper's), or linearly "
        "implicit in the active tension, which lifts the tension step limit (docs/model.md "
        "§7.4)")
    implicit_tension: ImplicitTension = Field(
        ImplicitTension.ACTIVE, description="the tension the linearly implicit update takes on "
        "the moved surface: 'active' (contractility and turnover), or 'total', which adds the "
        "passive (viscous) tension of the previous solve, so that the shape modes a fast "
        "imposed swelling's own tension relaxes are stable too (docs/model.md §7.4)")

    implicit_bending: bool = Field(
        True, description="with the linearly implicit update, take the elastic bending "
        "moment (material.bending_rigidity) at the step's end as well, to first order: stable "
        "at any step, where the moment as a load limits the step to about "
        "w μ T³/(3 k_b) (docs/model.md §8.2)")

    scheme: TimeScheme = Field(
        TimeScheme.EULER, description="'euler': one first-order step (the paper's); "
        "'extrapolated': 2 × (two half steps) − (one step), second order in Δt for the "
        "coupled geometry and thickness, three solves per step (docs/model.md §7.5); 'bdf2': "
        "the two-step backward differentiation formula with the solve on the surface "
        "extrapolated from the last two steps, second order at one solve per step (needs the "
        "linearly implicit update and the semi-implicit or conservative thickness scheme; "
        "docs/model.md §7.6)")
    tolerance: float | None = Field(
        None, gt=0, description="local error per step: the largest node displacement error "
        "relative to the cell size, and the largest relative thickness error, estimated by "
        "step doubling (one-step schemes) or by the step's distance to the quadratic "
        "through the last three states (bdf2); a step above it is rejected and retried, and "
        "the next step is sized by it (None: no error control)")

    @model_validator(mode="after")
    def _step_fits(self):
        if self.dt > self.t_end:
            raise ValueError(f"dt = {self.dt} is larger than t_end = {self.t_end}")
        if self.implicit_tension is ImplicitTension.TOTAL and not self.implicit_geometry:
            raise ValueError("implicit_tension = 'total' needs geometry_update = "
                             "'linearly_implicit'")
        if self.scheme is TimeScheme.BDF2:
            if not self.implicit_geometry:
                raise ValueError("scheme = 'bdf2' needs geometry_update = 'linearly_implicit'")
            if self.thickness_scheme is ThicknessScheme.EXPONENTIAL:
                raise ValueError("scheme = 'bdf2' takes the thickness in a two-step form: "
                                 "thickness_scheme must be 'semi_implicit' (eq:thickness_"
                                 "discrete) or 'conservative' (T dA carried with the surface)")
        return self

    def check_turnover(self, material: Material, *,
                       keys: Mapping[str, str] | None = None) -> None:
        """The (largest) step is at most the turnover time 1/k_d of ``material``, else
        :class:`ParameterError`. ``keys`` names ``dt`` and ``depolymerization`` in the message
        as a configuration file does (``{"dt": "time.dt"}``)."""
        kd = material.depolymerization
        if kd > 0 and self.dt * kd > 1.0:
            name = (keys or {}).get
            raise ParameterError(
                f"{name('dt', 'dt')} = {self.dt} is too large: it exceeds the turnover time "
                f"1/k_d = {1 / kd:g} ({name('depolymerization', 'depolymerization')} = {kd})")

    @property
    def two_step(self) -> bool:
        """The step uses the last two states (``scheme = "bdf2"``)."""
        return self.scheme is TimeScheme.BDF2

    @property
    def doubles_steps(self) -> bool:
        """Each step is also taken as two half steps (the one-step schemes' error control, or
        the extrapolation)."""
        return ((self.tolerance is not None and not self.two_step)
                or self.scheme is TimeScheme.EXTRAPOLATED)

    def step_size(self, time: float, proposed: float) -> float:
        """The step to take at ``time`` (clipped so that ``t_end`` is hit exactly)."""
        remaining = self.t_end - time
        dt = min(proposed, remaining)
        if remaining - dt < 1e-9 * self.dt:
            dt = remaining
        return dt

    def is_final(self, dt: float) -> bool:
        """``t_end`` has been reached: the step left is round-off."""
        return dt <= 1e-12 * self.dt
