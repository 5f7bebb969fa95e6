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

from math import lgamma
from typing import Literal

import numpy as np
from pydantic import Field, field_validator

from activeshell.errors import ParameterError
from activeshell.formula import at_points, checked_setting
from activeshell.geometry.symmetry import WHOLE_CELL, CellSymmetry
from activeshell.settings import Settings


class Regulator(Settings):
    """The regulator's transport, reactions and coupling (the ``[regulator]`` section)."""

    initial: float | str = Field(
        1.0, description="c at t = 0: a number, or a formula in x, y, z (>= 0 on the cell; "
        "the coordinates themselves, as for material.initial_thickness)")
    noise: float = Field(0.0, ge=0, le=1, description="relative amplitude of a random seed "
                         "added to the initial c, c (1 + noise·u)")
    noise_degree: int = Field(
        0, ge=0, le=40, description="0: u is drawn at each node, uniform in [-1, 1] (a seed "
        "that depends on the mesh); L >= 1: u is a smooth random field, a sum of the "
        "spherical harmonics of degree 1 to L of the direction from the origin (moved onto "
        "the mirror planes), of RMS 1 on the unit sphere (not bounded: c (1 + noise·u) is "
        "checked >= 0), the same on every mesh (so a seeded run converges in h) "
        "and reduced to the cell's symmetries (the m = 0 terms about the axis, the terms "
        "even about each mirror plane)")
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

    def initial_values(self, points: np.ndarray, symmetry: CellSymmetry = WHOLE_CELL
                       ) -> np.ndarray:
        """The nodal c at t = 0 on ``points (n, 3)``, checked finite and non-negative; a
        smooth seed (``noise_degree``) keeps the ``symmetry`` of the cell (its kind's: the
        z axis and the mirror planes)."""
        n = points.shape[0]
        values = at_points(self.initial, points)
        if self.noise > 0 and self.noise_degree > 0:
            values = values * (1.0 + self.noise * harmonic_noise(
                points, self.noise_degree, self.seed, symmetry))
        elif self.noise > 0:
            values = values * (1.0 + self.noise * np.random.default_rng(self.seed).uniform(
                -1.0, 1.0, n))
        if not np.all(np.isfinite(values)) or np.any(values < 0):
            bad = int(np.flatnonzero(~(np.isfinite(values) & (values >= 0)))[0])
            raise ParameterError(
                f"regulator.initial{' with regulator.noise' if self.noise > 0 else ''} "
                f"gives c = {values[bad]:g} at (x, y, z) = "
                f"{tuple(float(v) for v in np.round(points[bad], 6))}: a concentration is "
                "finite and >= 0")
        return values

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


def harmonic_noise(points: np.ndarray, degree: int, seed: int,
                   symmetry: CellSymmetry = WHOLE_CELL) -> np.ndarray:
    """A smooth random field ``u = Σ a_lm Y_lm`` of the direction of ``points`` from the
    centre (the origin, moved onto the mirror planes of ``symmetry``), over the real spherical
    harmonics of degree 1 … ``degree`` normalised to a mean square of 1 on the sphere.

    The coefficients are drawn in one fixed order from ``seed``, so every mesh and every kind
    of cell gets the same draw; a symmetric cell keeps only the harmonics that share its
    symmetries — m = 0 about the z axis (``symmetry.about_z``), and for each mirror plane those
    even under its reflection (each real harmonic is even or odd under x, y and z
    reflections) — and the kept coefficients are scaled to ``Σ a² = 1``: an RMS of exactly 1
    on the unit sphere (Parseval), and a mean of exactly 0 (no l = 0 term)."""
    from scipy.special import lpmv  # where it is used: scipy.special loads slowly

    center = np.zeros(3)
    for axis, offset in symmetry.planes:
        center[axis] = offset
    d = points - center
    r = np.linalg.norm(d, axis=1)
    cos_theta = np.clip(d[:, 2] / np.where(r > 0, r, 1.0), -1.0, 1.0)
    phi = np.arctan2(d[:, 1], d[:, 0])
    mirrored = {axis for axis, _ in symmetry.planes}
    rng = np.random.default_rng(seed)
    terms, weights = [], []
    for l in range(1, degree + 1):
        for m in range(l + 1):
            for kind in ("cos", "sin") if m > 0 else ("cos",):
                a = rng.standard_normal()
                parity = {0: (-1) ** m if kind == "cos" else -((-1) ** m),  # x -> -x
                          1: 1 if kind == "cos" else -1,                    # y -> -y
                          2: (-1) ** (l + m)}                               # z -> -z
                if (symmetry.about_z and m > 0) or any(parity[ax] < 0 for ax in mirrored):
                    continue
                terms.append((l, m, kind))
                weights.append(a)
    if not terms:
        raise ParameterError(f"regulator.noise_degree = {degree}: no spherical harmonic of "
                             "degree 1 to it has this cell's symmetries; raise it")
    a = np.asarray(weights) / np.linalg.norm(weights)
    u = np.zeros(points.shape[0])
    for coefficient, (l, m, kind) in zip(a, terms, strict=True):
        norm = np.sqrt((2 * l + 1) * np.exp(lgamma(l - m + 1) - lgamma(l + m + 1)))
        angular = 1.0 if m == 0 else np.sqrt(2.0) * (np.cos(m * phi) if kind == "cos"
                                                        else np.sin(m * phi))
        u += coefficient * norm * lpmv(m, l, cos_theta) * angular
    return u
