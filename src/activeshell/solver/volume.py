"""Volume programs: how the cell volume is driven over one time step (eq:Lagrangian-volume-change).

Each program gives the whole-cell volume the surface must enclose at the end of a step from
``t0`` to ``t1``, given the current volume ``V0`` and area ``A0`` (or None: no constraint). The
step solver then picks the pressure so that the moved surface ``x + Δt U`` encloses exactly that
volume, so the program is followed without drift.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from scipy.integrate import quad

from activeshell.errors import ParameterError
from activeshell.io.formula import Formula

VOLUME_MODES = ("conserved", "rate", "normal_velocity", "target", "none")


@dataclass(frozen=True)
class VolumeProgram:
    """``target(t0, t1, V0, A0)``: whole-cell volume at the end of a step (None: free);
    ``rate(t, V, A)``: the instantaneous dV/dt the program prescribes (None: free)."""

    mode: str
    target: Callable[[float, float, float, float], float | None]
    rate: Callable[[float, float, float], float | None]


def make_volume_program(mode: str, formula: str | None = None) -> VolumeProgram:
    """Build the program for ``mode`` (see VOLUME_MODES); ``formula`` is a function of ``t``."""
    if mode not in VOLUME_MODES:
        raise ParameterError(f"unknown volume mode {mode!r}; choose one of "
                             f"{', '.join(VOLUME_MODES)}")
    needs_formula = mode in ("rate", "normal_velocity", "target")
    if needs_formula and formula is None:
        raise ParameterError(f"volume mode {mode!r} needs a formula in t")
    if not needs_formula and formula is not None:
        raise ParameterError(f"volume mode {mode!r} takes no formula (got {formula!r})")
    f = Formula(formula, ("t",)) if formula is not None else None

    def value(t: float) -> float:
        try:
            v = float(f(t=t))
        except (ArithmeticError, ValueError) as exc:
            raise ParameterError(f"volume.formula {formula!r} fails at t = {t:g}: {exc}") from None
        if not math.isfinite(v):
            raise ParameterError(f"volume.formula {formula!r} is not finite at t = {t:g} "
                                 f"(value {v})")
        return v

    def integral(t0: float, t1: float) -> float:
        return quad(value, t0, t1, epsabs=1e-14, epsrel=1e-12)[0]

    if mode == "conserved":
        return VolumeProgram(mode, lambda t0, t1, V0, A0: V0, lambda t, V, A: 0.0)
    if mode == "rate":
        # dV/dt = f(t)
        return VolumeProgram(mode, lambda t0, t1, V0, A0: V0 + integral(t0, t1),
                             lambda t, V, A: value(t))
    if mode == "normal_velocity":
        # dV/dt = u_n(t) A(t) with A ∝ V^(2/3) over the step (exact for a sphere: R' = u_n)
        def normal_velocity(t0, t1, V0, A0):
            c = A0 / (3.0 * V0 ** (2.0 / 3.0))
            root = V0 ** (1.0 / 3.0) + c * integral(t0, t1)
            if root <= 0:
                raise ParameterError(f"the normal-velocity program collapses the cell at t = {t1}")
            return root**3
        return VolumeProgram(mode, normal_velocity, lambda t, V, A: value(t) * A)
    if mode == "target":
        def target(t0, t1, V0, A0):
            v = value(t1)
            if not math.isfinite(v) or v <= 0:
                raise ParameterError(f"target volume {v} at t = {t1} is not positive")
            return v

        def derivative(t, V, A):
            h = 1e-5 * max(1.0, abs(t))
            return (value(t + h) - value(t - h)) / (2 * h)
        return VolumeProgram(mode, target, derivative)
    return VolumeProgram(mode, lambda t0, t1, V0, A0: None, lambda t, V, A: None)
