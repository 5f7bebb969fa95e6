"""A stress regulator carried by the cortical flow (not in the paper; its Discussion names it).

A concentration ``c`` of a regulatory protein (RhoA, myosin) on the surface obeys, with the
nodes moving with the material (so the flow's transport is the motion of the nodes)::

    d/dt (c dA) = (D Δ_s c + k_on - k_off c) dA,

and it raises the contractility, ``ζ = ζ_pattern + δζ g(c)``, with ``g(c) = c`` (``linear``)
or ``g(c) = c / (c + c_s)`` (``saturating``). ``ζ_pattern`` is the ``[activity]`` section
(its basal value ζ0 by default). Without reactions ``∫ c dA`` is a constant of the motion;
with them ``c`` relaxes to ``k_on / k_off`` at the rate ``k_off``. The discretisation is
:mod:`activeshell.solver.regulator_update`; docs/model.md §9.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field, field_validator

from activeshell.errors import ParameterError
from activeshell.formula import Formula, checked_setting
from activeshell.settings import Settings


class Regulator(Settings):
    """The regulator's transport, reactions and coupling (the ``[regulator]`` section)."""

    initial: float | str = Field(
        1.0, description="c at t = 0: a number, or a formula in x, y, z (>= 0 on the cell; "
        "the coordinates themselves, as for material.initial_thickness)")
    noise: float = Field(0.0, ge=0, le=1, description="relative amplitude of a uniform random seed "
                         "added to the initial c, c (1 + noise·u), u in [-1, 1]")
    seed: int = Field(0, description="seed of that noise")
    diffusion: float = Field(0.0, ge=0, description="D, surface diffusivity of c")
    k_on: float = Field(0.0, ge=0, description="k_on, binding rate (c per unit time)")
    k_off: float = Field(0.0, ge=0, description="k_off, unbinding rate (per unit time)")
    overactivity: float = Field(0.0, description="δζ of ζ = ζ_pattern + δζ g(c)")
    coupling: Literal["linear", "saturating"] = Field(
        "linear", description="g(c) = c, or c / (c + saturation)")
    saturation: float = Field(1.0, gt=0, description="c_s of the saturating coupling")

    @field_validator("initial")
    @classmethod
    def _initial(cls, v):
        if isinstance(v, str):
            checked_setting(v, ("x", "y", "z"))
        elif v < 0:
            raise ValueError(f"must be >= 0 (a concentration), got {v}")
        return v

    @property
    def equilibrium(self) -> float | None:
        """``k_on / k_off``, the uniform steady state (None without unbinding)."""
        return self.k_on / self.k_off if self.k_off > 0 else None

    def initial_values(self, points: np.ndarray) -> np.ndarray:
        """The nodal c at t = 0 on ``points (n, 3)``, checked finite and non-negative."""
        n = points.shape[0]
        if isinstance(self.initial, str):
            x, y, z = points.T
            values = np.broadcast_to(np.asarray(
                Formula(self.initial, ("x", "y", "z"))(x=x, y=y, z=z), dtype=float), (n,))
        else:
            values = np.full(n, float(self.initial))
        if self.noise > 0:
            values = values * (1.0 + self.noise * np.random.default_rng(self.seed).uniform(
                -1.0, 1.0, n))
        if not np.all(np.isfinite(values)) or np.any(values < 0):
            bad = int(np.flatnonzero(~(np.isfinite(values) & (values >= 0)))[0])
            raise ParameterError(
                f"regulator.initial gives c = {values[bad]:g} at (x, y, z) = "
                f"{tuple(float(v) for v in np.round(points[bad], 6))}: a concentration is "
                "finite and >= 0")
        return np.array(values, dtype=float)

    def coupling_factor(self, c: np.ndarray) -> np.ndarray:
        """``g(c)``: ``c`` or ``c / (c + c_s)`` (of ``max(c, 0)``: an extrapolated or
        interpolated c may dip below 0 by round-off, where the saturating form has a pole)."""
        if self.coupling == "saturating":
            c = np.maximum(c, 0.0)
            return c / (c + self.saturation)
        return c

    def activity(self, pattern: np.ndarray, c: np.ndarray) -> np.ndarray:
        """``ζ = ζ_pattern + δζ g(c)`` at the nodes."""
        return pattern + self.overactivity * self.coupling_factor(c)
