"""Volume programs: how the cell volume is driven over one time step (eq:Lagrangian-volume-change).

Each program gives the whole-cell volume the surface must enclose at the end of a step from
``t0`` to ``t1``, given the current volume ``V0`` and area ``A0`` (or None: no constraint). The
step solver then picks the pressure so that the moved surface ``x + Δt U`` encloses exactly that
volume, so the program is followed without drift.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from activeshell.enums import VolumeMode
from activeshell.errors import ParameterError, SolverError
from activeshell.formula import Formula


@dataclass(frozen=True)
class VolumeProgram:
    """``target(t0, t1, V0, A0)``: whole-cell volume at the end of a step (None: free);
    ``rate(t, V, A)``: the instantaneous dV/dt the program prescribes (None: free)."""

    mode: VolumeMode
    target: Callable[[float, float, float, float], float | None]
    rate: Callable[[float, float, float], float | None]
    formula: _TimeFunction | None = None

    def check_over(self, t0: float, t1: float, samples: int = 201) -> None:
        """Sample the formula over ``[t0, t1]`` before the first step, so that a value that is
        not finite (or a target volume that is not positive) stops the run before it starts
        rather than midway."""
        if self.formula is None:
            return
        for t in np.linspace(t0, t1, samples):
            v = self.formula(float(t))
            if self.mode is VolumeMode.TARGET and v <= 0:
                raise ParameterError(f"volume.formula {self.formula.text!r} gives a target "
                                     f"volume {v:g} <= 0 at t = {t:g}, within the run")


def make_volume_program(mode: str, formula: str | None = None) -> VolumeProgram:
    """Build the program for ``mode`` (a :class:`VolumeMode`); ``formula`` is a function of ``t``.
    This is the one place that says which modes need a formula."""
    if mode not in set(VolumeMode):
        raise ParameterError(f"unknown volume mode {mode!r}; choose one of "
                             f"{', '.join(VolumeMode)}")
    mode = VolumeMode(mode)
    if mode.needs_formula and formula is None:
        raise ParameterError(f"mode {str(mode)!r} needs volume.formula (a function of t)")
    if not mode.needs_formula and formula is not None:
        raise ParameterError(f"mode {str(mode)!r} takes no formula (got {formula!r})")
    if mode is VolumeMode.CONSERVED:
        return VolumeProgram(mode, lambda t0, t1, V0, A0: V0, lambda t, V, A: 0.0)
    if mode is VolumeMode.NONE:
        return VolumeProgram(mode, lambda t0, t1, V0, A0: None, lambda t, V, A: None)
    f = _TimeFunction(formula)
    return replace(_DRIVEN[mode](mode, f), formula=f)


class _TimeFunction:
    """``volume.formula`` as a checked function of t, and its integrals."""

    def __init__(self, formula: str) -> None:
        self.text = formula
        self.f = Formula(formula, ("t",))

    def __call__(self, t: float) -> float:
        try:
            v = float(self.f(t=t))
        except (ArithmeticError, ValueError) as exc:
            raise ParameterError(f"volume.formula {self.text!r} fails at t = {t:g}: {exc}") \
                from None
        if not math.isfinite(v):
            raise ParameterError(f"volume.formula {self.text!r} is not finite at t = {t:g} "
                                 f"(value {v})")
        return v

    def integral(self, t0: float, t1: float) -> float:
        from scipy.integrate import quad  # where it is used: scipy.integrate loads slowly

        return quad(self, t0, t1, epsabs=1e-14, epsrel=1e-12)[0]


def _rate(mode: VolumeMode, f: _TimeFunction) -> VolumeProgram:
    """dV/dt = f(t)."""
    return VolumeProgram(mode, lambda t0, t1, V0, A0: V0 + f.integral(t0, t1),
                         lambda t, V, A: f(t))


def _normal_velocity(mode: VolumeMode, f: _TimeFunction) -> VolumeProgram:
    """dV/dt = u_n(t) A(t) with A ∝ V^(2/3) over the step (exact for a sphere: R' = u_n)."""
    def target(t0, t1, V0, A0):
        c = A0 / (3.0 * V0 ** (2.0 / 3.0))
        root = V0 ** (1.0 / 3.0) + c * f.integral(t0, t1)
        if root <= 0:
            raise ParameterError(f"the normal-velocity program collapses the cell at t = {t1}")
        return root**3
    return VolumeProgram(mode, target, lambda t, V, A: f(t) * A)


def _target(mode: VolumeMode, f: _TimeFunction) -> VolumeProgram:
    """V = f(t)."""
    def target(t0, t1, V0, A0):
        v = f(t1)
        if not math.isfinite(v) or v <= 0:
            raise ParameterError(f"target volume {v} at t = {t1} is not positive")
        return v

    def derivative(t, V, A):
        h = 1e-5 * max(1.0, abs(t))
        return (f(t + h) - f(t - h)) / (2 * h)
    return VolumeProgram(mode, target, derivative)


_DRIVEN = {VolumeMode.RATE: _rate, VolumeMode.NORMAL_VELOCITY: _normal_velocity,
           VolumeMode.TARGET: _target}


def pressure_for_target(volume_of: Callable[[np.ndarray], float], nodes: np.ndarray,
                        u_f: np.ndarray, u_g: np.ndarray, flux_f: float, flux_g: float,
                        target: float, dt: float) -> float:
    """P such that the surface ``nodes + dt (u_f + P u_g)`` encloses the whole-cell volume
    ``target``; ``flux_f``, ``flux_g`` are the whole-cell volume rates of ``u_f`` and ``u_g``.

    The enclosed volume of a moved P2 surface is a cubic polynomial in P: we sample it at four
    pressures, fit it exactly, and take the real root nearest to the linearised estimate.
    """
    if not (dt > 0 and np.isfinite(target) and target > 0):
        raise ParameterError(f"volume target needs dt > 0 and a positive volume, got "
                             f"({target}, {dt})")
    v0 = volume_of(nodes)
    k = flux_g
    if k <= 0:
        raise SolverError("volume constraint is degenerate (g·K⁻¹g <= 0)")
    p_lin = ((target - v0) / dt - flux_f) / k
    spread = max(abs(p_lin), 1e-3 * (abs(target - v0) / dt + 1.0) / k, 1e-12)
    ps = p_lin + spread * np.array([-1.0, -1.0 / 3.0, 1.0 / 3.0, 1.0])
    vs = [volume_of(nodes + dt * (u_f + p * u_g)) - target for p in ps]
    coef = np.polyfit((ps - p_lin) / spread, vs, 3)
    roots = np.roots(coef)
    real = roots[np.abs(roots.imag) < 1e-9 * max(1.0, np.abs(roots).max())].real
    if real.size == 0:
        raise SolverError("no pressure makes the moved surface enclose the target volume")
    return float(p_lin + spread * real[np.argmin(np.abs(real))])
