"""The compiled element kernels (:mod:`activeshell.model.element_kernels`) against the numpy
path they replace, to round-off.

Both compute the same sums of the same products in a different order, so they agree to a
few ulps of the largest entry: each array is asserted to 1e-12 of its own largest magnitude
(the issue's bound; measured 1e-15 to 3e-14), and each integrated dissipation or power to
1e-12 of the integral of its density's magnitude (an integral that cancels to near zero has
no relative accuracy of its own). Cases: an ellipsoid, an eighth sphere remeshed with a
furrow band of fine elements and squeezed into a neck, under both formulations (and both
couplings of virtual power) and both term sets, with the elastic bending and a cross-
curvature cap, with and without the implicit tension and a two-step base.
"""

import numpy as np
import pytest

import activeshell as ash
from activeshell.fem.element_geometry import element_geometry
from activeshell.geometry.normals import edge_frames, nodal_normals
from activeshell.model.diagnostics import dissipation_and_power
from activeshell.model.element_pass import (
    CompiledLaws,
    CompiledSurface,
    compiled_point_geometry,
)
from activeshell.model.kinematics import build_kinematics
from activeshell.model.operator import (
    ACTIVE_TERMS,
    element_loads,
    element_matrices,
    point_model,
)
from activeshell.model.point_laws import ACTIVE_ORDER
from activeshell.model.tension_stiffness import (
    isotropic_tension,
    passive_isotropic_tension,
    tension_stiffness,
)
from activeshell.solver.remeshing.sizes import furrow_sizes
from activeshell.solver.remeshing.surface import MmgSizing, remesh
from activeshell.solver.solve.element_work import volume_flux

ROUND_OFF = 1e-12


def _neck_cell():
    """An eighth sphere squeezed into a neck at the equator and remeshed with MMG, the
    elements capped at 0.03 within 0.1 of the furrow plane: a non-uniform mesh with strong
    curvature, as a dividing cell has."""
    mesh = ash.eighth_sphere(1.0, 0.12)
    x = mesh.nodes
    squeeze = 1.0 - 0.45 * np.exp(-(x[:, 2] / 0.25) ** 2)
    squeezed = mesh.with_nodes(x * np.stack([squeeze, squeeze, np.ones_like(squeeze)], 1))
    cap = lambda p: furrow_sizes(p, (0.0, 0.0, 1.0), (0.0, 0.0, 0.0), 0.1, 0.03)  # noqa: E731
    return remesh(squeezed, {"thickness": np.full(squeezed.n_nodes, 0.02)},
                  MmgSizing(hausd=0.002, hsiz=0.12, size_cap=cap)).mesh


CELLS = {"ellipsoid": lambda: ash.ellipsoid((1.2, 1.0, 0.8), 0.12), "neck": _neck_cell}
TERMS = {
    "rayleighian-complete": {},
    "rayleighian-paper_code": {"term_set": "paper_code"},
    "virtual_power-paper-complete": {"formulation": "virtual_power"},
    "virtual_power-symmetric-paper_code": {"formulation": "virtual_power",
                                           "coupling": "symmetric", "term_set": "paper_code"},
    # the cap binds where T·κ > 0.025: on part of the sphere, on most of the neck
    "rayleighian-capped": {"cross_curvature_limit": 0.025},
}


@pytest.fixture(scope="module", params=sorted(CELLS))
def cell(request):
    mesh = CELLS[request.param]()
    rng = np.random.default_rng(7)
    nodal = {"T": 0.02 * (1.0 + 0.5 * rng.random(mesh.n_nodes)),
             "zeta": 1.0 + 20.0 * rng.random(mesh.n_nodes),
             "passive": 0.2 * rng.standard_normal(mesh.n_nodes)}
    d_edges = nodal_normals(mesh)[mesh.n_vertices:]
    frames = edge_frames(mesh, d_edges)
    geo = element_geometry(mesh, 4)
    kin = build_kinematics(geo, mesh, d_edges, frames)
    return mesh, nodal, d_edges, frames, geo, kin


def _rel(a, b):
    return float(np.abs(a - b).max() / np.abs(b).max())


def test_the_compiled_laws_cover_the_active_terms_in_their_order():
    assert ACTIVE_ORDER == tuple(ACTIVE_TERMS)


def test_the_compiled_point_geometry_is_the_numpy_one(cell):
    mesh, _, d_edges, _, geo, kin = cell
    cgeo, ckin = compiled_point_geometry(mesh, d_edges, 4)
    for name in ("points", "frames", "normals", "weights", "dp2", "dcr"):
        assert _rel(getattr(cgeo, name), getattr(geo, name)) < ROUND_OFF, name
    assert _rel(ckin.director, kin.director) < ROUND_OFF
    assert _rel(ckin.curvature, kin.curvature) < ROUND_OFF
    np.testing.assert_array_equal(cgeo.p2, geo.p2)
    np.testing.assert_array_equal(cgeo.triangles, mesh.triangles)


@pytest.mark.parametrize("implicit", [False, True], ids=["explicit", "implicit-two-step"])
@pytest.mark.parametrize("terms_name", sorted(TERMS))
def test_the_compiled_element_system_is_the_numpy_one(cell, terms_name, implicit):
    mesh, nodal, d_edges, frames, geo, kin = cell
    material = ash.Material(bending_rigidity=1e-4)
    terms = ash.Terms(**TERMS[terms_name])
    T, zeta, passive = (geo.interpolate(nodal[k]) for k in ("T", "zeta", "passive"))
    pm = point_model(T, zeta, kin.curvature, material, terms)
    K_ref = element_matrices(kin.B, geo.weights, pm.stiffness).copy()
    f_ref = element_loads(kin.B, geo.weights, pm.sigma_active)
    dt, offset = 0.0, None
    if implicit:
        dt = 0.04
        offset = 1e-3 * np.random.default_rng(3).standard_normal((mesh.n_elements, 18))
        K_tau = tension_stiffness(geo, isotropic_tension(pm.active, passive))
        K_ref[:, :18, :18] += dt * K_tau
        f_ref[:, :18] -= np.einsum("eij,ej->ei", K_tau, offset)
    cgeo, ckin = compiled_point_geometry(mesh, d_edges, 4)
    laws = CompiledLaws(material, terms)
    surface = CompiledSurface(cgeo, ckin, mesh, frames, T, zeta)
    K, f, g = (a.copy() for a in laws.system(surface, dt, passive if implicit else None,
                                             offset))
    assert _rel(K, K_ref) < ROUND_OFF
    assert _rel(f, f_ref) < ROUND_OFF
    assert _rel(g, volume_flux(geo, 24)) < ROUND_OFF
    if implicit:   # the tension stiffness alone, as the difference of the two systems
        K0, _, _ = laws.system(surface, 0.0, None, None)
        assert _rel((K - K0)[:, :18, :18] / dt, K_tau) < 1e-10   # a difference of sums


@pytest.mark.parametrize("terms_name", sorted(TERMS))
def test_the_compiled_diagnostics_are_the_numpy_ones(cell, terms_name):
    mesh, nodal, d_edges, frames, geo, kin = cell
    material = ash.Material(bending_rigidity=1e-4)
    terms = ash.Terms(**TERMS[terms_name])
    T, zeta = geo.interpolate(nodal["T"]), geo.interpolate(nodal["zeta"])
    x_loc = np.random.default_rng(5).standard_normal((mesh.n_elements, 24))
    pm = point_model(T, zeta, kin.curvature, material, terms)
    E_ref = np.matmul(kin.B, x_loc[:, None, :, None])[..., 0]
    totals_ref, densities_ref = dissipation_and_power(E_ref, pm, geo)
    cgeo, ckin = compiled_point_geometry(mesh, d_edges, 4)
    E, totals, densities, tau = CompiledLaws(material, terms).diagnostics(
        CompiledSurface(cgeo, ckin, mesh, frames, T, zeta), x_loc)
    assert _rel(E, E_ref) < ROUND_OFF
    assert _rel(tau, passive_isotropic_tension(pm.stiffness, E_ref)) < ROUND_OFF
    assert set(totals) == set(totals_ref)
    areas = geo.weights.sum(axis=1)
    for name, value in totals_ref.items():
        scale = float(np.abs(densities_ref[name]) @ areas)
        assert abs(totals[name] - value) <= ROUND_OFF * scale, name
        assert _rel(densities[name], densities_ref[name]) < ROUND_OFF, name


# --- whole solves: compiled and numpy element work in the same pipeline ----------------------

def _solve(kernels, mesh, terms, request_kwargs):
    from activeshell.solver.discretisation.triangulated import ShellSolver
    from activeshell.solver.solve.request import SolveRequest

    solver = ShellSolver(ash.Material(bending_rigidity=1e-4), ash.Terms(**terms),
                         kernels=kernels)
    return solver.solve(SolveRequest(mesh, **request_kwargs))


@pytest.mark.parametrize("terms_name", sorted(TERMS))
def test_a_solve_in_contact_is_the_same_with_either_element_work(terms_name):
    # A cytokinesis band on the eighth sphere pressed by plates at |z| = 0.98, in a two-step
    # solve (implicit tension with a lagged passive tension and a base): the contact's
    # penalty is added to the element matrices the element work gives, on its active set.
    # The element arrays agree to round-off (above), so the two solves do too: measured over
    # the five term sets, the velocity to 1.7e-12 of its largest value, the pressure to 7e-14,
    # the contact force to 1.4e-12 and every total to 3e-14 of the largest; asserted 1e-10.
    # The active set (3 solves, the same contact area) is the same.
    from activeshell.geometry.obstacles import PlatesObstacle
    from activeshell.solver.contact import ContactStep

    mesh = ash.eighth_sphere(1.0, 0.15)
    band = ash.make_activity("gaussian_band", basal=1.0, overactivity=20.0, width=0.15,
                             axis=(0.0, 0.0, 1.0))
    rng = np.random.default_rng(11)
    base = mesh.nodes + 1e-3 * rng.standard_normal(mesh.nodes.shape) * (mesh.nodes[:, [2]] > 0.2)
    contact = ContactStep(PlatesObstacle(np.zeros(3), np.array([0.0, 0.0, 1.0]), 1.96), 100.0,
                          0.04)
    kwargs = dict(thickness=0.02, activity=band, volume_rate=0.0, implicit_dt=0.04,
                  lagged_tension=0.05 * rng.random(mesh.n_nodes), base_nodes=base,
                  contact=contact)
    a = _solve("compiled", mesh, TERMS[terms_name], kwargs)
    b = _solve("numpy", mesh, TERMS[terms_name], kwargs)
    assert a.contact.solves == b.contact.solves and a.contact.area == pytest.approx(
        b.contact.area, rel=1e-12)
    assert _rel(a.velocity, b.velocity) < 1e-10
    assert a.pressure == pytest.approx(b.pressure, rel=1e-10)
    assert a.contact.force == pytest.approx(b.contact.force, rel=1e-10)
    scale = max(abs(v) for v in b.totals.values())
    for name, value in b.totals.items():
        assert abs(a.totals[name] - value) < 1e-10 * scale, name


@pytest.mark.parametrize("terms_name", ["rayleighian-complete", "virtual_power-paper-complete"])
def test_both_element_works_agree_with_the_linearly_implicit_elastic_moment(cell, terms_name):
    # the elastic moment taken at the step's end (BendingStabilisation, c = k_b Δt'): the
    # element matrices gain c Σ w (m·B)ᵀ(m·B), the loads -c Σ w tr Ω_prev (m·B), and the
    # power of the moment -∫ c (tr Ω - tr Ω_prev) tr Ω; the numpy and the compiled element
    # work form them alike, to round-off
    from activeshell.solver.solve.element_work import (
        ArrayElements,
        BendingStabilisation,
        CompiledElements,
    )
    from activeshell.solver.solve.request import SolveRequest

    mesh, nodal, d_edges, frames, geo, kin = cell
    material = ash.Material(bending_rigidity=1e-4)
    terms = ash.Terms(**TERMS[terms_name])
    T, zeta = geo.interpolate(nodal["T"]), geo.interpolate(nodal["zeta"])
    rng = np.random.default_rng(9)
    bending = BendingStabilisation(1e-4 * 0.04, rng.standard_normal(T.shape))
    request = SolveRequest(mesh, nodal["T"], nodal["zeta"], implicit_dt=0.04)
    l2g = np.zeros((mesh.n_elements, 24), dtype=int)
    from activeshell.solver.discretisation.triangulated import ShellSolver

    pm = point_model(T, zeta, kin.curvature, material, terms)
    ref = ArrayElements(kin.B, geo, pm, ShellSolver(material, terms, kernels="numpy"), mesh,
                        l2g)
    cgeo, ckin = compiled_point_geometry(mesh, d_edges, 4)
    fast = CompiledElements(CompiledLaws(material, terms),
                            CompiledSurface(cgeo, ckin, mesh, frames, T, zeta))
    trace = kin.B[:, :, 3, :] + kin.B[:, :, 4, :]          # m·B, m picking tr Ω
    cw = bending.coefficient * geo.weights
    added = np.einsum("eq,eqi,eqj->eij", cw, trace, trace)
    loaded = -np.einsum("eq,eqi->ei", cw * bending.rate, trace)
    for work in (ref, fast):   # the stabilisation's arrays, as differences of two systems
        K0, f0, _ = (a.copy() for a in work.system(request, None))
        K1, f1, _ = work.system(request, None, bending)
        assert _rel(K1 - K0, added) < 1e-9 and _rel(f1 - f0, loaded) < 1e-9
    K, f, g = (a.copy() for a in ref.system(request, None, bending))
    K2, f2, g2 = fast.system(request, None, bending)
    assert _rel(K2, K) < ROUND_OFF and _rel(f2, f) < ROUND_OFF and _rel(g2, g) < ROUND_OFF
    x_loc = rng.standard_normal((mesh.n_elements, 24))
    _, totals, densities, _ = ref.diagnostics(x_loc)
    _, totals2, densities2, _ = fast.diagnostics(x_loc)
    name = "P_bending_elastic_moment"
    scale = float(np.abs(densities[name]) @ geo.weights.sum(axis=1))
    assert abs(totals2[name] - totals[name]) <= ROUND_OFF * scale
