"""The liquid-drop limit of a compressed cell: a closed membrane of uniform tension γ at
conserved volume ``4/3 π R³`` between two frictionless plates at ``z = ±h`` (docs/confinement.md
§1.2–1.3), the exact result a plate-compression run is checked against.

The free surface has constant mean curvature ``c = P/(2γ)`` and leaves the plates tangentially
at the contact radius ``a``; the vertical balance on a horizontal cut gives the first integral
``sin φ = c (r - a²/r)``, so with ``S = sqrt(sin²φ + 4c²a²)`` the meridian is
``r(φ) = (sin φ + S)/(2c)``, ``|dz/dφ| = sin φ (1 + sin φ/S)/(2c)`` for φ from 0 (the contact
line) to π/2 (the equator). The plate force is ``F = P π a²``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import quad
from scipy.optimize import brentq

_QUAD = dict(limit=200, epsabs=1e-14, epsrel=1e-13)


@dataclass(frozen=True)
class LiquidDrop:
    """The compressed drop: contact radius ``a``, curvature ``c = P/(2γ)``, pressure ``P``,
    force on each plate ``force`` and total area ``area`` (both contact disks included)."""

    a: float
    c: float
    pressure: float
    force: float
    area: float


def _half_drop(a: float, c: float) -> tuple[float, float, float]:
    """Half height, half volume and half area (one contact disk) of the drop with contact
    radius ``a`` and curvature ``c``."""
    def S(p):
        return np.sqrt(np.sin(p) ** 2 + 4.0 * c * c * a * a)

    def r(p):
        return (np.sin(p) + S(p)) / (2.0 * c)

    def dz(p):
        return np.sin(p) * (1.0 + np.sin(p) / S(p)) / (2.0 * c)

    def ds(p):
        return (1.0 + np.sin(p) / S(p)) / (2.0 * c)

    height = quad(dz, 0.0, 0.5 * np.pi, **_QUAD)[0]
    volume = quad(lambda p: np.pi * r(p) ** 2 * dz(p), 0.0, 0.5 * np.pi, **_QUAD)[0]
    area = np.pi * a * a + quad(lambda p: 2.0 * np.pi * r(p) * ds(p), 0.0, 0.5 * np.pi,
                                **_QUAD)[0]
    return height, volume, area


def liquid_drop(h: float, radius: float = 1.0, tension: float = 1.0) -> LiquidDrop:
    """The drop of volume ``4/3 π radius³`` and tension γ between plates at ``z = ±h``
    (``0 < h < radius``): ``c`` is solved for the half height at a given ``a``, then ``a`` for
    the volume."""
    if not 0.0 < h < radius:
        raise ValueError(f"the half gap must lie in (0, radius) = (0, {radius}), got {h}")
    volume = 4.0 / 3.0 * np.pi * radius ** 3

    def c_for(a: float) -> float:
        return brentq(lambda c: _half_drop(a, c)[0] - h, 1e-3 / radius, 1e3 / radius,
                      xtol=1e-15)

    a = brentq(lambda a: 2.0 * _half_drop(a, c_for(a))[1] - volume, 1e-6 * radius,
               radius * np.sqrt(1.0 - (h / radius) ** 2) + 0.5 * radius, xtol=1e-14)
    c = c_for(a)
    pressure = 2.0 * tension * c
    return LiquidDrop(a, c, pressure, pressure * np.pi * a * a, 2.0 * _half_drop(a, c)[2])
