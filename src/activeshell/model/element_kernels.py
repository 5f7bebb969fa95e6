"""The triangulated surface's element work in compiled passes, one element and quadrature point
at a time, with no ``(ne, nq, 8, 24)`` or fourth-order temporaries.

Three kernels, each a loop over the elements split among the threads (``numba.prange``):

* :func:`point_geometry` — the P2 geometry at the quadrature points (points, orthonormal frames,
  normals, area weights, shape-function gradients; as
  :func:`activeshell.fem.element_geometry.element_geometry`), the Crouzeix–Raviart director
  ``d0`` and its gradient, and the curvature ``b = -sym(x_{,α}·d0_{,β})`` (as
  :func:`activeshell.model.kinematics.build_kinematics`);
* :func:`element_system` — at each point the strain-rate operator ``B (8, 24)``
  (eq:discr-Delta_ind, eq:discr-Omega_ind, eq:discr-gamma_ind), the moduli and active resultants
  (:mod:`activeshell.model.point_laws`), and their sums into the element matrix
  ``Σ w Bᵀ S B``, the load ``Σ w Bᵀ σ_act``, the volume flux ``Σ w φ n`` and the implicit
  tension stiffness ``Δt Σ w τ d²(dA)`` (:mod:`activeshell.model.tension_stiffness`);
* :func:`point_diagnostics` — the strain rates ``E = B x`` of a solution, the density of every
  dissipation and power term (:mod:`activeshell.model.diagnostics`) and the passive tension.

The numpy functions these mirror are the reference: ``tests/test_element_kernels.py`` compares
both to round-off. Shapes follow :class:`~activeshell.fem.element_geometry.ElementGeometry`.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from activeshell.model.point_laws import (
    ACTIVE_IN_N,
    SQRT2,
    active_resultants,
    moduli,
)

R2 = 1.0 / SQRT2
#: the order of the dissipation densities written by :func:`point_diagnostics`
DISSIPATIONS = ("D_stretch", "D_bend", "D_cross", "D_shear")

# The kernels take their arrays in tuples (numba types each tuple once):
#   mesh      (nodes, triangles, element_edges, edge_normals)
#   reference (phi (nq, 6), dphi_ref (nq, 6, 2), rule_w (nq,), psi (nq, 3), dcr_ref (3, 2)):
#             the reference element's tables
#   pts       (points, frames, normals, weights, dp2, dcr, director, grad_d, curvature): the
#             point arrays of ``point_geometry``
#   edges     (edge_frames (n_edges, 3, 2), element_edges (ne, 3))
#   laws      (params, flags, active_on): ``params = [μ, k_d, v_p, k_b, k_pen, cross_limit]``
#             (cross_limit 0: none); ``flags = [stretching, bending, cross, shear, symmetric
#             coupling, paper_code, rayleighian, symmetric operator]``; ``active_on (8,)`` the
#             active terms in the order of :data:`~activeshell.model.point_laws.ACTIVE_ORDER`


def element_blocks(n_elements: int) -> int:
    """How many blocks of elements the threads share (the kernels' ``n_blocks``): a few per
    thread, so that one slow block does not hold the others."""
    return max(1, min(n_elements, 4 * numba.get_num_threads()))


@numba.njit(cache=True, parallel=True)
def point_geometry(mesh, reference, pts, n_chunks):
    """Fill the point arrays ``pts`` of every element from its P2 nodes and its edges' normals
    (``mesh``, ``reference``: the tuples above): ``points, normals, director (ne, nq, 3)``,
    ``frames, grad_d (ne, nq, 3, 2)``, ``weights (ne, nq)``, ``dp2 (ne, nq, 6, 2)``,
    ``dcr (ne, nq, 3, 2)``, ``curvature (ne, nq, 2, 2)``."""
    nodes, triangles, element_edges, edge_normals = mesh
    phi, dphi_ref, rule_w, psi, dcr_ref = reference
    points, frames, normals, weights, dp2, dcr, director, grad_d, curvature = pts
    ne, nq = weights.shape
    for chunk in numba.prange(n_chunks):
        jac = np.empty((3, 2))
        for e in range(chunk * ne // n_chunks, (chunk + 1) * ne // n_chunks):
            for q in range(nq):
                for i in range(3):
                    pt = 0.0
                    j0 = 0.0
                    j1 = 0.0
                    for a in range(6):
                        x = nodes[triangles[e, a], i]
                        pt += phi[q, a] * x
                        j0 += dphi_ref[q, a, 0] * x
                        j1 += dphi_ref[q, a, 1] * x
                    points[e, q, i] = pt
                    jac[i, 0] = j0
                    jac[i, 1] = j1
                g1n = math.sqrt(jac[0, 0] ** 2 + jac[1, 0] ** 2 + jac[2, 0] ** 2)
                e1x, e1y, e1z = jac[0, 0] / g1n, jac[1, 0] / g1n, jac[2, 0] / g1n
                nx = jac[1, 0] * jac[2, 1] - jac[2, 0] * jac[1, 1]
                ny = jac[2, 0] * jac[0, 1] - jac[0, 0] * jac[2, 1]
                nz = jac[0, 0] * jac[1, 1] - jac[1, 0] * jac[0, 1]
                nn = math.sqrt(nx * nx + ny * ny + nz * nz)
                nx, ny, nz = nx / nn, ny / nn, nz / nn
                e2x = ny * e1z - nz * e1y
                e2y = nz * e1x - nx * e1z
                e2z = nx * e1y - ny * e1x
                normals[e, q, 0], normals[e, q, 1], normals[e, q, 2] = nx, ny, nz
                frames[e, q, 0, 0], frames[e, q, 1, 0], frames[e, q, 2, 0] = e1x, e1y, e1z
                frames[e, q, 0, 1], frames[e, q, 1, 1], frames[e, q, 2, 1] = e2x, e2y, e2z
                # ds = L dξ with L_ak = e_a · x_{,ξk}
                L00 = e1x * jac[0, 0] + e1y * jac[1, 0] + e1z * jac[2, 0]
                L01 = e1x * jac[0, 1] + e1y * jac[1, 1] + e1z * jac[2, 1]
                L10 = e2x * jac[0, 0] + e2y * jac[1, 0] + e2z * jac[2, 0]
                L11 = e2x * jac[0, 1] + e2y * jac[1, 1] + e2z * jac[2, 1]
                det = L00 * L11 - L01 * L10
                i00, i11, i01, i10 = L11 / det, L00 / det, -L01 / det, -L10 / det
                weights[e, q] = 0.5 * rule_w[q] * abs(det)
                for a in range(6):
                    d0, d1 = dphi_ref[q, a, 0], dphi_ref[q, a, 1]
                    dp2[e, q, a, 0] = d0 * i00 + d1 * i10
                    dp2[e, q, a, 1] = d0 * i01 + d1 * i11
                for j in range(3):
                    d0, d1 = dcr_ref[j, 0], dcr_ref[j, 1]
                    dcr[e, q, j, 0] = d0 * i00 + d1 * i10
                    dcr[e, q, j, 1] = d0 * i01 + d1 * i11
                # the CR director and its gradient d0_{,β}
                for i in range(3):
                    d = 0.0
                    g0 = 0.0
                    g1 = 0.0
                    for j in range(3):
                        v = edge_normals[element_edges[e, j], i]
                        d += psi[q, j] * v
                        g0 += dcr[e, q, j, 0] * v
                        g1 += dcr[e, q, j, 1] * v
                    director[e, q, i] = d
                    grad_d[e, q, i, 0] = g0
                    grad_d[e, q, i, 1] = g1
                for a in range(2):
                    for b in range(2):
                        s_ab = 0.0
                        s_ba = 0.0
                        for i in range(3):
                            s_ab += frames[e, q, i, a] * grad_d[e, q, i, b]
                            s_ba += frames[e, q, i, b] * grad_d[e, q, i, a]
                        curvature[e, q, a, b] = -0.5 * (s_ab + s_ba)


@numba.njit(cache=True)
def strain_operator(e, q, pts, psi, edges, B):
    """``B (8, 24)`` at point ``q`` of element ``e``: the Mandel strain rates ``[Δ, Ω, γ]`` of
    the element dofs (``U`` of the six nodes, ``3 n + c``, then ``θ`` of the three edges,
    ``18 + 2 j + k``); the same map as :func:`activeshell.model.kinematics.build_kinematics`."""
    frames, dp2, dcr, director, grad_d = pts[1], pts[4], pts[5], pts[6], pts[7]
    edge_frames, element_edges = edges
    B[:, :] = 0.0
    for n in range(6):
        g0 = dp2[e, q, n, 0]
        g1 = dp2[e, q, n, 1]
        for c in range(3):
            e0 = frames[e, q, c, 0]
            e1 = frames[e, q, c, 1]
            k = 3 * n + c
            B[0, k] = e0 * g0
            B[1, k] = e1 * g1
            B[2, k] = R2 * (e0 * g1 + e1 * g0)
            B[3, k] = -(g0 * grad_d[e, q, c, 0])
            B[4, k] = -(g1 * grad_d[e, q, c, 1])
            B[5, k] = -(R2 * (g0 * grad_d[e, q, c, 1] + g1 * grad_d[e, q, c, 0]))
            B[6, k] = director[e, q, c] * g0
            B[7, k] = director[e, q, c] * g1
    for j in range(3):
        edge = element_edges[e, j]
        p0 = dcr[e, q, j, 0]
        p1 = dcr[e, q, j, 1]
        for kk in range(2):
            et0 = 0.0   # e_α · t_jk
            et1 = 0.0
            for i in range(3):
                t = edge_frames[edge, i, kk]
                et0 += frames[e, q, i, 0] * t
                et1 += frames[e, q, i, 1] * t
            k = 18 + 2 * j + kk
            B[3, k] = -(p0 * et0)
            B[4, k] = -(p1 * et1)
            B[5, k] = -(R2 * (p1 * et0 + p0 * et1))
            B[6, k] = psi[q, j] * et0
            B[7, k] = psi[q, j] * et1


@numba.njit(cache=True)
def _point_model(T, zeta, b, laws, scratch):
    """Into ``scratch = (D, S, act)``: the moduli ``D``, the stiffness ``S`` of the element
    matrix (``D + Dᵀ`` under the rayleighian, ``flags[6]``, else ``D``) and the active
    resultants ``act (8, 3)`` at one point (terms that are off are zero)."""
    params, flags, active_on = laws
    D, S, act = scratch
    H = 0.5 * (b[0, 0] + b[1, 1])
    G = b[0, 0] * b[1, 1] - b[0, 1] * b[1, 0]
    moduli(T, b, H, G, params, flags, D)
    if flags[6]:
        for i in range(8):
            for j in range(8):
                S[i, j] = D[i, j] + D[j, i]
    else:
        S[:, :] = D
    active_resultants(T, zeta, b, H, G, params, flags[5], act)
    for t in range(8):
        if not active_on[t]:
            act[t, :] = 0.0


@numba.njit(cache=True, parallel=True)
def element_system(pts, shape, edges, fields, laws, implicit, out, n_chunks):
    """Element matrices, loads and volume-flux vectors ``out = (K (ne, 24, 24), f (ne, 24),
    g (ne, 24))`` of the formulation (eq:discr-Rayleighian or eq:weak_form).

    ``shape = (phi (nq, 6), psi (nq, 3))`` the P2 and CR values at the points; ``fields =
    (T, zeta, passive)`` at the points (``passive`` empty: none); ``implicit =
    (implicit_dt, offset, bend_c, bend_rate)``; the other tuples as above. ``implicit_dt`` > 0
    adds
    ``implicit_dt K_τ`` on the velocity dofs, with τ the isotropic tension of the in-plane
    terms plus ``passive (ne, nq)`` (where that has points), counted where it pulls; and an
    ``offset (ne, 18)`` (x - base at the element's velocity dofs, where it has rows) loads
    ``-K_τ offset``. ``bend_c`` > 0 adds the linearly implicit elastic moment
    ``bend_c (tr Ω - bend_rate) a`` (``bend_rate (ne, nq)``, the previous solve's ``tr Ω``;
    :class:`activeshell.solver.solve.element_work.BendingStabilisation`)."""
    normals, weights, curvature = pts[2], pts[3], pts[8]
    phi, psi = shape
    T, zeta, passive = fields
    flags, active_on = laws[1], laws[2]
    implicit_dt, offset, bend_c, bend_rate = implicit
    K_out, f_out, g_out = out
    ne, nq = weights.shape
    has_passive = passive.shape[0] > 0
    has_offset = offset.shape[0] > 0
    any_n = has_passive
    for t in range(8):
        if active_on[t] and ACTIVE_IN_N[t]:
            any_n = True
    tension = implicit_dt > 0.0 and any_n
    symmetric = flags[7]
    for chunk in numba.prange(n_chunks):
        B = np.empty((8, 24))
        SB = np.empty((8, 24))
        D = np.empty((8, 8))
        S = np.empty((8, 8))
        act = np.empty((8, 3))
        sigma = np.empty(8)
        Kt = np.empty((18, 18))
        t33 = np.empty((3, 3))
        n33 = np.empty((3, 3))
        b = np.empty((2, 2))
        for e in range(chunk * ne // n_chunks, (chunk + 1) * ne // n_chunks):
            K = K_out[e]
            K[:, :] = 0.0
            f = f_out[e]
            f[:] = 0.0
            g = g_out[e]
            g[:] = 0.0
            if tension:
                Kt[:, :] = 0.0
            for q in range(nq):
                w = weights[e, q]
                for i in range(2):
                    for j in range(2):
                        b[i, j] = curvature[e, q, i, j]
                strain_operator(e, q, pts, psi, edges, B)
                _point_model(T[e, q], zeta[e, q], b, laws, (D, S, act))
                if bend_c > 0.0:   # the implicit part of the moment: c (m·E) m, m = tr Ω
                    S[3, 3] += bend_c
                    S[3, 4] += bend_c
                    S[4, 3] += bend_c
                    S[4, 4] += bend_c
                # S B, skipping the blocks S has none of (N, M against γ)
                for k in range(8):
                    for j in range(24):
                        SB[k, j] = 0.0
                for k in range(6):
                    for m in range(6):
                        s = S[k, m]
                        if s != 0.0:
                            for j in range(24):
                                SB[k, j] += s * B[m, j]
                for k in range(6, 8):
                    for m in range(6, 8):
                        s = S[k, m]
                        if s != 0.0:
                            for j in range(24):
                                SB[k, j] += s * B[m, j]
                for k in range(8):
                    for i in range(24):
                        bki = w * B[k, i]
                        if bki != 0.0:
                            for j in range(i if symmetric else 0, 24):
                                K[i, j] += bki * SB[k, j]
                # the active load: σ = Σ terms in their order
                for k in range(8):
                    sigma[k] = 0.0
                tau = passive[e, q] if has_passive else 0.0
                for t in range(8):
                    if active_on[t]:
                        base = 0 if ACTIVE_IN_N[t] else 3
                        for k in range(3):
                            sigma[base + k] += act[t, k]
                        if ACTIVE_IN_N[t]:
                            tau += 0.5 * (act[t, 0] + act[t, 1])
                if bend_c > 0.0:   # and its explicit part, -c tr Ω_prev m
                    sigma[3] -= bend_c * bend_rate[e, q]
                    sigma[4] -= bend_c * bend_rate[e, q]
                for i in range(24):
                    acc = 0.0
                    for k in range(6):
                        acc += B[k, i] * sigma[k]
                    f[i] += w * acc
                for a in range(6):
                    wp = w * phi[q, a]
                    for c in range(3):
                        g[3 * a + c] += wp * normals[e, q, c]
                if tension and tau > 0.0:
                    _add_tension_stiffness(e, q, w * tau, pts, (Kt, t33, n33))
            if symmetric:
                for i in range(24):
                    for j in range(i):
                        K[i, j] = K[j, i]
            if tension:
                for i in range(18):
                    for j in range(18):
                        K[i, j] += implicit_dt * Kt[i, j]
                if has_offset:
                    for i in range(18):
                        acc = 0.0
                        for j in range(18):
                            acc += Kt[i, j] * offset[e, j]
                        f[i] -= acc


@numba.njit(cache=True)
def _add_tension_stiffness(e, q, wtau, pts, scratch):
    """``Kt += w τ d²(dA)``: the second variation of the area element in the velocity dofs,
    ``(φ_a,1 φ_b,2 - φ_a,2 φ_b,1)(e1 ⊗ e2 - e2 ⊗ e1) + (∇φ_a·∇φ_b)(n ⊗ n)``
    (:func:`activeshell.model.tension_stiffness.tension_stiffness`); ``scratch = (Kt,
    tangential, normal)``, the last two (3, 3) scratch arrays."""
    frames, normals, dp2 = pts[1], pts[2], pts[4]
    Kt, tangential, normal = scratch
    for i in range(3):
        for j in range(3):
            tangential[i, j] = (frames[e, q, i, 0] * frames[e, q, j, 1]
                                - frames[e, q, j, 0] * frames[e, q, i, 1])
            normal[i, j] = normals[e, q, i] * normals[e, q, j]
    for a in range(6):
        a0, a1 = dp2[e, q, a, 0], dp2[e, q, a, 1]
        for bb in range(6):
            b0, b1 = dp2[e, q, bb, 0], dp2[e, q, bb, 1]
            s0 = wtau * (a0 * b1 - b0 * a1)
            s1 = wtau * (a0 * b0 + a1 * b1)
            for i in range(3):
                for j in range(3):
                    Kt[3 * a + i, 3 * bb + j] += s0 * tangential[i, j] + s1 * normal[i, j]


@numba.njit(cache=True, parallel=True)
def point_diagnostics(pts, psi, edges, fields, laws, bending, out, n_chunks):
    """For the element dofs ``x_loc (ne, 24)`` of a solution (``fields = (T, zeta, x_loc)``),
    into ``out = (E_out, dens_out, tau_out)``: the strain rates ``E_out (ne, nq, 8)``, the
    densities ``dens_out (ne, nq, 12)`` of the dissipations
    (:data:`DISSIPATIONS`, the quadratic forms of ``D``) and of the power ``-σ_t·E`` of each
    active term (the order of ACTIVE_ORDER; 0 for a term that is off), and the passive
    isotropic tension ``τ_p = ½ tr (S E)_N`` in ``tau_out (ne, nq)``. With ``bending =
    (bend_c, bend_rate)``, ``bend_c`` > 0, the elastic moment's power includes the linearly
    implicit part's, ``-c (tr Ω - bend_rate) tr Ω`` (``S`` here is the formulation's alone)."""
    weights, curvature = pts[3], pts[8]
    T, zeta, x_loc = fields
    bend_c, bend_rate = bending
    E_out, dens_out, tau_out = out
    ne, nq = weights.shape
    for chunk in numba.prange(n_chunks):
        B = np.empty((8, 24))
        D = np.empty((8, 8))
        S = np.empty((8, 8))
        act = np.empty((8, 3))
        b = np.empty((2, 2))
        E = np.empty(8)
        for e in range(chunk * ne // n_chunks, (chunk + 1) * ne // n_chunks):
            for q in range(nq):
                for i in range(2):
                    for j in range(2):
                        b[i, j] = curvature[e, q, i, j]
                strain_operator(e, q, pts, psi, edges, B)
                _point_model(T[e, q], zeta[e, q], b, laws, (D, S, act))
                for k in range(8):
                    acc = 0.0
                    for i in range(24):
                        acc += B[k, i] * x_loc[e, i]
                    E[k] = acc
                    E_out[e, q, k] = acc
                dens_out[e, q, 0] = _quad(E, D, 0, 3, 0, 3)
                dens_out[e, q, 1] = _quad(E, D, 3, 6, 3, 6)
                dens_out[e, q, 2] = _quad(E, D, 0, 3, 3, 6) + _quad(E, D, 3, 6, 0, 3)
                dens_out[e, q, 3] = _quad(E, D, 6, 8, 6, 8)
                for t in range(8):
                    base = 0 if ACTIVE_IN_N[t] else 3
                    acc = 0.0
                    for k in range(3):
                        acc += act[t, k] * E[base + k]
                    dens_out[e, q, 4 + t] = -acc
                if bend_c > 0.0:
                    trace = E[3] + E[4]
                    dens_out[e, q, 11] -= bend_c * (trace - bend_rate[e, q]) * trace
                acc = 0.0
                for j in range(8):
                    acc += (S[0, j] + S[1, j]) * E[j]
                tau_out[e, q] = 0.5 * acc


@numba.njit(cache=True)
def _quad(E, D, r0, r1, c0, c1):
    acc = 0.0
    for k in range(r0, r1):
        for m in range(c0, c1):
            acc += E[k] * D[k, m] * E[m]
    return acc


@numba.njit(cache=True, parallel=True)
def point_strain_rates(pts, psi, edges, x_loc, E_out, n_chunks):
    """The strain rates ``E_out (ne, nq, 8) = B x`` of the element dofs ``x_loc (ne, 24)``."""
    ne, nq = E_out.shape[0], E_out.shape[1]
    for chunk in numba.prange(n_chunks):
        B = np.empty((8, 24))
        for e in range(chunk * ne // n_chunks, (chunk + 1) * ne // n_chunks):
            for q in range(nq):
                strain_operator(e, q, pts, psi, edges, B)
                for k in range(8):
                    acc = 0.0
                    for i in range(24):
                        acc += B[k, i] * x_loc[e, i]
                    E_out[e, q, k] = acc
