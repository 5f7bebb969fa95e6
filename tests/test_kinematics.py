"""Discrete strain rates: rigid motions are dissipation-free, uniform expansion is exact."""

import numpy as np
import pytest
from conftest import PAPER, sphere_mesh

import activeshell as ash
from activeshell.fem.element_geometry import element_geometry
from activeshell.geometry.normals import edge_frames, nodal_normals
from activeshell.model.kinematics import build_kinematics
from activeshell.model.operator import element_matrices, point_model
from activeshell.solver.discretisation.triangulated_constraints import DofLayout, rigid_modes


def _setup(mesh, T=0.05):
    geo = element_geometry(mesh)
    normals = nodal_normals(mesh)
    d, frames = normals[mesh.n_vertices:], edge_frames(mesh, normals[mesh.n_vertices:])
    kin = build_kinematics(geo, mesh, d, frames)
    layout = DofLayout(mesh.n_nodes, mesh.n_edges)
    return geo, kin, layout, layout.element_map(mesh), d, frames


@pytest.mark.parametrize("shape", ["sphere", "ellipsoid"])
def test_rigid_motions_have_zero_strain_rates_and_dissipation(shape):
    mesh = sphere_mesh(0.2) if shape == "sphere" else ash.ellipsoid((1.3, 1.0, 0.7), 0.2)
    geo, kin, layout, l2g, d, frames = _setup(mesh)
    R = rigid_modes(mesh, layout, d, frames)
    E = np.einsum("eqki,eim->eqkm", kin.B, R[l2g])          # strain rates of the six modes
    scale = np.abs(kin.B).max() * np.abs(R).max()
    # exact up to round-off (the CR director makes W×d0 representable)
    assert np.abs(E).max() < 1e-12 * scale
    T = np.full(geo.weights.shape, 0.05)
    pm = point_model(T, np.ones_like(T), kin.curvature, PAPER, ash.Terms())
    K_e = element_matrices(kin.B, geo.weights, pm.D)
    dissipation = np.einsum("eim,eij,ejm->m", R[l2g], K_e, R[l2g])
    assert np.abs(dissipation).max() < 1e-12 * np.abs(K_e).max()


@pytest.mark.parametrize("h", [0.2, 0.1])
def test_uniform_expansion_of_a_sphere(h):
    # U = (Rdot/R) x, ω = 0: Δ = (Rdot/R) a exactly (U is linear in x, P2 reproduces it);
    # Ω = db/dt = -(Rdot/R^2) a for the growing sphere (docs/model.md), up to the O(h^2)
    # curvature error of the CR director.
    mesh = sphere_mesh(h)
    geo, kin, layout, l2g, *_ = _setup(mesh)
    rate = 0.3  # Rdot / R with R = 1
    x = np.zeros(layout.n_dofs)
    x[: layout.n_u] = rate * mesh.nodes.ravel()
    E = np.einsum("eqki,ei->eqk", kin.B, x[l2g])
    delta, omega = E[..., 0:3], E[..., 3:6]
    expected = rate * np.array([1.0, 1.0, 0.0])
    assert np.abs(delta - expected).max() < 1e-12
    assert np.abs(omega + expected).max() < 0.6 * rate * h**2


@pytest.mark.parametrize("settings", [dict(formulation="rayleighian"),
                                      dict(formulation="virtual_power", coupling="symmetric")],
                         ids=["rayleighian", "virtual_power-symmetric"])
def test_closed_sphere_has_exactly_six_zero_modes(settings):
    # the kernel of the (symmetric) passive operator is the rigid motions and nothing else
    mesh = sphere_mesh(0.5)
    geo, kin, layout, l2g, *_ = _setup(mesh)
    T = np.full(geo.weights.shape, 0.05)
    pm = point_model(T, np.ones_like(T), kin.curvature, PAPER, ash.Terms(**settings))
    K_e = element_matrices(kin.B, geo.weights, pm.stiffness)
    from activeshell.fem.assembly import MatrixPattern

    K = MatrixPattern(l2g, layout.n_dofs).assemble(K_e).toarray()
    ev = np.linalg.eigvalsh(K)
    assert np.all(np.abs(ev[:6]) < 1e-10 * ev[-1])
    assert ev[6] > 1e-8 * ev[-1], f"seventh eigenvalue {ev[6]:.3e} vs largest {ev[-1]:.3e}"


def test_closed_sphere_solution_has_no_rigid_component():
    # an off-centre, tilted band: the pinned solve carries an arbitrary rigid part that must be
    # removed exactly: ∫U dA = 0 and ∫x×U dA = 0 (the L2 projection onto the six modes)
    mesh = sphere_mesh(0.2)
    band = ash.make_activity("gaussian_band", basal=1.0, overactivity=10.0, width=0.2,
                             axis=(1.0, 1.0, 0.3), center=(0.3, -0.1, 0.2))
    res = ash.solve_step(mesh, 0.02, band, material=PAPER)
    geo = element_geometry(mesh)
    u = np.einsum("qa,eai->eqi", geo.p2, res.velocity[mesh.triangles])
    w = geo.weights[..., None]
    momentum = (u * w).sum(axis=(0, 1))
    angular = (np.cross(geo.points, u) * w).sum(axis=(0, 1))
    size = (np.linalg.norm(u, axis=-1) * geo.weights).sum()
    assert np.abs(momentum).max() < 1e-10 * size
    assert np.abs(angular).max() < 1e-10 * size
    assert res.residual < 1e-9  # the pinned equations hold too: exact solution of K x = b
