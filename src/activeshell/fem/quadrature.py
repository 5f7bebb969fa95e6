"""Symmetric quadrature rules on the reference triangle (Dunavant), weights summing to 1."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class TriangleRule:
    """Barycentric points ``(n_qp, 3)`` and weights ``(n_qp,)`` that sum to one."""

    degree: int
    barycentric: np.ndarray
    weights: np.ndarray


def _orbit3(a: float) -> list[list[float]]:
    b = 1.0 - 2.0 * a
    return [[a, a, b], [a, b, a], [b, a, a]]


def triangle_rule(degree: int) -> TriangleRule:
    """Rule exact for polynomials of the given total degree (2, 4 or 5)."""
    if degree <= 2:
        pts = _orbit3(1.0 / 6.0)
        w = [1.0 / 3.0] * 3
        deg = 2
    elif degree <= 4:
        pts = _orbit3(0.445948490915965) + _orbit3(0.091576213509771)
        w = [0.223381589678011] * 3 + [0.109951743655322] * 3
        deg = 4
    elif degree <= 5:
        pts = ([[1 / 3, 1 / 3, 1 / 3]] + _orbit3(0.470142064105115)
               + _orbit3(0.101286507323456))
        w = [0.225] + [0.132394152788506] * 3 + [0.125939180544827] * 3
        deg = 5
    else:
        raise ValueError(f"no triangle quadrature of degree {degree} (available: 2, 4, 5)")
    return TriangleRule(deg, np.array(pts), np.array(w))
