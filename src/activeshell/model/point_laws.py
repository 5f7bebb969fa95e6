"""The composite laws at one quadrature point, compiled: the scalar form of
:mod:`activeshell.model.constitutive` and :mod:`activeshell.model.paper_code_terms`.

The numpy modules are the reference; these functions compute the same quantities for one point
(the curvature ``b = [[p, r], [r, s]]`` symmetric, in the point's orthonormal frame, so
``a = I``), for the element kernels of :mod:`activeshell.model.element_kernels`. Resultants are
Mandel vectors ``[S00, S11, √2 S01]``, moduli Mandel matrices (3, 3). The nematic active tensor
is isotropic in the tangent plane, ``Q_αβ = q δ_αβ`` with ``q = 1/6`` and ``Q_33 = -1/3``
(section "Numerical illustration"); the forms below use that (``Q = q a``), which
``check_isotropic_nematic`` verifies against :mod:`~activeshell.model.constitutive`.

Every function is ``numba.njit``-compiled with an on-disk cache, so a run pays the compilation
once per installation.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from activeshell.model import constitutive as law

SQRT2 = math.sqrt(2.0)
#: Mandel index -> (α, β), and its weight (1, 1, √2)
MANDEL_A = np.array([0, 1, 0])
MANDEL_B = np.array([0, 1, 1])
MANDEL_W = np.array([1.0, 1.0, SQRT2])

#: the active terms in the order of :data:`activeshell.model.operator.ACTIVE_TERMS` (checked
#: there): 0-3 and 6 enter N, 4, 5 and 7 enter M
ACTIVE_ORDER = ("turnover_tension", "contractility", "turnover_curvature_tension",
                "active_curvature_tension", "turnover_moment", "active_moment",
                "bending_elastic_tension", "bending_elastic_moment")
#: whether each term of ACTIVE_ORDER enters N (else M)
ACTIVE_IN_N = np.array([True, True, True, True, False, False, True, False])

#: the nematic's tangent value q (Q_αβ = q δ_αβ) and 𝒬 = (q - Q_33) a
Q_TAN = float(law.Q_TANGENT[0, 0])
NEMATIC = float(law.nematic_Q()[0, 0])


def check_isotropic_nematic() -> None:
    """The forms here take ``Q_αβ = q δ_αβ``; refuse a nematic tensor that is not."""
    if not (np.allclose(law.Q_TANGENT, Q_TAN * law.I2, rtol=0, atol=0)
            and np.allclose(law.nematic_Q(), NEMATIC * law.I2, rtol=0, atol=0)):
        raise AssertionError("the compiled laws assume an isotropic tangent nematic tensor")


check_isotropic_nematic()


@numba.njit(cache=True)
def delta(i: int, j: int) -> float:
    return 1.0 if i == j else 0.0


@numba.njit(cache=True)
def tensor_a4(al, be, mu, de) -> float:
    """``𝒜^{αβμδ} = ¼(δ^{αμ}δ^{βδ} + δ^{αδ}δ^{βμ}) + ½ δ^{αβ}δ^{μδ}``."""
    return (0.25 * (delta(al, mu) * delta(be, de) + delta(al, de) * delta(be, mu))
            + 0.5 * delta(al, be) * delta(mu, de))


@numba.njit(cache=True)
def tensor_c4(al, be, mu, de, b, H, paper_code) -> float:
    """``C^{αβμδ}`` of eq:N_composite ("Inextensional limit"): ``8H𝒜 - a⊗b - 5 b⊗a
    - 3/2 (a^{αμ}b^{βδ} + a^{αδ}b^{βμ} + a^{βμ}b^{αδ} + a^{βδ}b^{αμ})``; with ``paper_code``
    the paper's code's ``8H𝒜 + b⊗a - 5 a⊗b - …``."""
    sym = (delta(al, mu) * b[be, de] + delta(al, de) * b[be, mu]
           + delta(be, mu) * b[al, de] + delta(be, de) * b[al, mu])
    if paper_code:
        outer = b[al, be] * delta(mu, de) - 5.0 * delta(al, be) * b[mu, de]
    else:
        outer = -delta(al, be) * b[mu, de] - 5.0 * b[al, be] * delta(mu, de)
    return 8.0 * H * tensor_a4(al, be, mu, de) + outer - 1.5 * sym


@numba.njit(cache=True)
def moduli(T, b, H, G, params, flags, D):
    """The passive modulus ``D (8, 8)`` of eq:N_composite, eq:M_composite and eq:phi at one
    point (``σ_passive = D E``), as :func:`activeshell.model.operator.point_model` builds it.

    ``params = [μ, k_d, v_p, k_b, k_pen, cross_limit]``, ``cross_limit`` > 0 capping T·κ in the
    cross modulus (``numerics.cross_curvature_limit``); ``flags``: stretching, bending, cross,
    shear, symmetric coupling, paper_code term set."""
    mu, kpen, cross_limit = params[0], params[4], params[5]
    D[:, :] = 0.0
    T3 = T * T * T
    for i in range(3):
        ai, bi, wi = MANDEL_A[i], MANDEL_B[i], MANDEL_W[i]
        for j in range(3):
            aj, bj, wj = MANDEL_A[j], MANDEL_B[j], MANDEL_W[j]
            a4 = wi * wj * tensor_a4(ai, bi, aj, bj)
            if flags[0]:
                D[i, j] = 4.0 * mu * T * a4
            if flags[1]:
                D[3 + i, 3 + j] = mu * T3 / 3.0 * a4
    if flags[2]:
        scale = 1.0   # C is linear in (b, H): C(s b, s H) = s C(b, H)
        if cross_limit > 0.0:
            kappa = abs(H) + math.sqrt(max(H * H - G, 0.0))
            if kappa > 0.0:
                scale = min(1.0, cross_limit / (T * kappa))
        for i in range(3):
            ai, bi, wi = MANDEL_A[i], MANDEL_B[i], MANDEL_W[i]
            for j in range(3):
                aj, bj, wj = MANDEL_A[j], MANDEL_B[j], MANDEL_W[j]
                c = mu * T3 / 12.0 * scale * (wi * wj * tensor_c4(ai, bi, aj, bj, b, H,
                                                                  flags[5]))
                D[i, 3 + j] = c
                if flags[4]:
                    D[3 + j, i] = c
    if flags[3]:
        D[6, 6] = kpen * mu * T
        D[7, 7] = kpen * mu * T


@numba.njit(cache=True)
def _mandel(out, k, s00, s11, s01):
    out[k, 0] = s00
    out[k, 1] = s11
    out[k, 2] = SQRT2 * s01


@numba.njit(cache=True)
def active_resultants(T, zeta, b, H, G, params, paper_code, out):
    """The resultant of every term of :data:`ACTIVE_ORDER` at one point, ``out (8, 3)``
    (Mandel, of its own block N or M), with ``Q = q a`` (module docstring):

    ========================== ==================================================
    turnover_tension           2 μ T (k_d - v_p/T) a                eq:N_composite
    contractility              T ζ 𝒬,  𝒬 = (q - Q_33) a             eq:N_composite
    turnover_curvature_tension μ T³/12 (k_d - v_p/T) B               eq:N_composite
    active_curvature_tension   T³/12 ζ D_s:Q = T³/12 ζ q (G a - 4H b - 4 b²)
    turnover_moment            μ T³/12 (k_d - v_p/T) (6H a + 4b)     eq:M_composite
    active_moment              T³/12 ζ D_b:Q = T³/12 ζ q (4H a - 3b) eq:M_composite
    bending_elastic_tension    k_b [(2H)²/2 a - 2(2H) b]            docs/model.md §8
    bending_elastic_moment     k_b (2H) a
    ========================== ==================================================

    with ``B = 2(G - H²) a + 6H b + 10 b²``. The paper's code's forms (``paper_code``): B
    without the factor (k_d - v_p/T), and ``D_s:Q = q (2G a - 4H b - 4 b²)``. ``params`` as in
    :func:`moduli`."""
    mu, kd, vp, kb = params[0], params[1], params[2], params[3]
    p, r, s = b[0, 0], b[0, 1], b[1, 1]
    bb00, bb11, bb01 = p * p + r * r, s * s + r * r, r * (p + s)   # b bᵀ = b²
    T3 = T * T * T
    rate = kd - vp / T
    iso = 2.0 * mu * T * rate
    _mandel(out, 0, iso, iso, 0.0)
    c = T * zeta * NEMATIC
    _mandel(out, 1, c, c, 0.0)
    f = mu * T3 / 12.0 * (1.0 if paper_code else rate)
    diag = 2.0 * (G - H * H)
    _mandel(out, 2, f * (diag + 6.0 * H * p + 10.0 * bb00),
            f * (diag + 6.0 * H * s + 10.0 * bb11), f * (6.0 * H * r + 10.0 * bb01))
    g = T3 / 12.0 * zeta * Q_TAN
    gd = (2.0 if paper_code else 1.0) * G
    _mandel(out, 3, g * (gd - 4.0 * H * p - 4.0 * bb00), g * (gd - 4.0 * H * s - 4.0 * bb11),
            g * (-4.0 * H * r - 4.0 * bb01))
    m = mu * T3 / 12.0 * rate
    _mandel(out, 4, m * (6.0 * H + 4.0 * p), m * (6.0 * H + 4.0 * s), m * 4.0 * r)
    _mandel(out, 5, g * (4.0 * H - 3.0 * p), g * (4.0 * H - 3.0 * s), -3.0 * g * r)
    two_h = 2.0 * H
    half = 0.5 * two_h * two_h
    _mandel(out, 6, kb * (half - 2.0 * two_h * p), kb * (half - 2.0 * two_h * s),
            kb * (-2.0 * two_h * r))
    e = kb * two_h
    _mandel(out, 7, e, e, 0.0)
