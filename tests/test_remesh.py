"""Remeshing invariants on a deformed cell, and the furrow measures on known shapes."""

import numpy as np
import pytest
from conftest import eighth_mesh, sphere_mesh
from scipy.spatial import cKDTree

import activeshell as ash
from activeshell.geometry.furrow import furrow_measures
from activeshell.geometry.measures import element_quality, enclosed_volume
from activeshell.solver.remeshing.surface import MmgSizing, remesh


def _pinched(mesh, depth=0.4):
    """Squeeze the sphere into a peanut: r_xy *= 1 - depth exp(-z²/0.1)."""
    x = mesh.nodes.copy()
    x[:, :2] *= 1.0 - depth * np.exp(-x[:, 2:3] ** 2 / 0.1)
    return mesh.with_nodes(x)


@pytest.mark.parametrize("make", [sphere_mesh, eighth_mesh], ids=["full", "eighth"])
def test_remesh_keeps_volume_cortex_and_planes(make):
    shape = _pinched(make(0.1))
    T = 0.02 * (1.0 + 0.5 * np.cos(3.0 * shape.nodes[:, 2]))
    out = remesh(shape, {"thickness": T}, MmgSizing(hausd=0.002, hsiz=0.08))
    new = out.mesh
    # before the correction: transfer onto the old P2 surface is accurate far beyond the
    # required 1e-4 (volume) and 0.5 % (cortex volume); measured ~3e-7 and ~3e-6
    assert abs(out.volume_error) < 1e-5
    assert abs(out.integral_errors["thickness"]) < 1e-4
    # after the correction: exact to round-off
    assert enclosed_volume(new) == pytest.approx(enclosed_volume(shape), rel=1e-12)
    from activeshell.solver.remeshing.surface import _integral

    assert _integral(new, out.fields["thickness"]) == pytest.approx(_integral(shape, T),
                                                                    rel=1e-12)
    assert new.n_elements != shape.n_elements
    assert element_quality(new).min() > 0.4
    for edge in new.boundary_edges:  # every mirror edge has its nodes on one plane
        a, b = new.edges[edge]
        m = new.n_vertices + edge
        on = [p for p in new.symmetry_planes
              if all(new.nodes[i, p.axis] == p.offset for i in (a, b, m))]
        assert on, f"edge {edge} left its mirror plane"


@pytest.mark.parametrize("make", [sphere_mesh, eighth_mesh], ids=["full", "eighth"])
def test_furrow_measures(make):
    h = 0.05
    sphere = make(h)
    T = np.full(sphere.n_nodes, 0.02)
    f = furrow_measures(sphere, T, (0, 0, 1))
    # crossing points lie on chords between corners on the unit sphere: O(h²) inside
    assert f.radius == pytest.approx(1.0, abs=h**2)
    assert f.length == pytest.approx(2.0, abs=1e-12)
    assert f.thickness == pytest.approx(0.02)
    peanut = _pinched(sphere)
    assert furrow_measures(peanut, T, (0, 0, 1)).radius == pytest.approx(0.6, abs=h**2)


def test_refinement_near_a_corner_of_the_mirror_planes():
    # vertices refined to 0.005 near the corner (1, 0, 0) where the planes y = 0 and z = 0 meet:
    # each open edge is snapped to its own plane, so none of these vertices is pulled onto the
    # corner (which would collapse triangles and give NaN normals)

    mesh = eighth_mesh(0.15)
    corners = mesh.nodes[: mesh.n_vertices]
    near = np.linalg.norm(corners - [1.0, 0.0, 0.0], axis=1)
    sizes = np.clip(0.005 + 0.5 * near, 0.005, 0.15)
    thickness = 0.02 + 0.01 * mesh.nodes[:, 2]
    out = remesh(mesh, {"thickness": thickness}, MmgSizing(hausd=0.002, hsiz=0.15, sizes=sizes))
    new = out.mesh
    assert np.all(np.isfinite(new.nodes)) and np.all(np.isfinite(out.fields["thickness"]))
    v = new.nodes[: new.n_vertices]
    gaps = np.linalg.norm(v[new.edges[:, 0]] - v[new.edges[:, 1]], axis=1)
    assert gaps.min() > 1e-3  # no edge collapsed onto the corner
    corner = np.argmin(np.linalg.norm(v - [1.0, 0.0, 0.0], axis=1))
    assert v[corner, 1] == 0.0 and v[corner, 2] == 0.0 and abs(v[corner, 0] - 1) < 1e-5
    assert abs(out.volume_error) < 1e-4


@pytest.mark.parametrize("make", [sphere_mesh, eighth_mesh], ids=["full", "eighth"])
def test_curvature_sizes_resolve_a_catenoid_like_neck(make):
    # r(z) = f(z) sqrt(1 - z²), f = 1 - a exp(-z²/(2s²)): at the waist r = 1 - a = 0.5, r' = 0
    # and r'' = a/s² - (1 - a) = 2 = 1/r, so the principal curvatures are ±2 and H = 0, as on a
    # catenoid. Sizes follow κ_max = 2 there; a 2|H| rule would leave the neck at hsiz
    from activeshell.fem.projection import P2Projector
    from activeshell.solver.discretisation.triangulated import solve_step
    from activeshell.solver.remeshing.sizes import curvature_sizes

    a, s2 = 0.5, 0.2
    mesh = make(0.05)
    x = mesh.nodes.copy()
    x[:, :2] *= 1.0 - a * np.exp(-x[:, 2:3] ** 2 / (2 * s2))
    neck = mesh.with_nodes(x)
    res = solve_step(neck, 0.01, 1.0)
    nodal = P2Projector(neck)(res.geometry, np.stack([res.mean_curvature, res.max_curvature],
                                                     axis=-1))
    waist = np.abs(neck.nodes[: neck.n_vertices, 2]) < 0.02
    assert waist.sum() >= 8
    # discrete curvature (from the averaged P2 normals) is O(h²)-accurate: 3 % at h = 0.05
    assert nodal[: neck.n_vertices][waist, 1] == pytest.approx(2.0, rel=0.03)
    assert np.abs(nodal[: neck.n_vertices][waist, 0]).max() < 0.06  # H ≈ 0 at the saddle
    sizes = curvature_sizes(neck, nodal[:, 1], hsiz=0.1, hmin=0.005, points_per_radius=6.0)
    assert sizes[waist] == pytest.approx(1.0 / (6.0 * 2.0), rel=0.03)


def _compressed_toward_the_equator(mesh, power=2.0):
    """Latitudes λ → (π/2)(2λ/π)^power on the unit sphere: rows of thin triangles along the
    equator, as the inflow into a furrow makes them (longest edge over height up to 88 here)."""
    x = mesh.nodes
    lat = np.arcsin(np.clip(x[:, 2], -1.0, 1.0))
    new = 0.5 * np.pi * np.sign(lat) * (np.abs(lat) / (0.5 * np.pi)) ** power
    rho = np.linalg.norm(x[:, :2], axis=1)
    out = np.empty_like(x)
    out[:, :2] = x[:, :2] * (np.cos(new) / np.where(rho > 0, rho, 1.0))[:, None]
    out[:, 2] = np.sin(new)
    return mesh.with_nodes(out)


def test_closest_points_are_found_on_a_mesh_of_thin_triangles():
    # the closest point on the P2 surface, against a search over every element: on thin
    # triangles the element with the nearest centroid is often not the one under the point
    from activeshell.geometry.closest_point import locate

    mesh = _compressed_toward_the_equator(eighth_mesh(0.05))
    rng = np.random.default_rng(1)
    n = 600
    phi, z = rng.uniform(0, 0.5 * np.pi, n), rng.uniform(0, 0.03, n)
    r = np.sqrt(1 - z**2) * rng.uniform(0.999, 1.001, n)
    points = np.column_stack([r * np.cos(phi), r * np.sin(phi), z])
    exact = np.concatenate([locate(mesh, chunk, candidates=mesh.n_elements,
                                   nearest_nodes=0).distance
                            for chunk in np.array_split(points, 30)])
    found = locate(mesh, points).distance
    assert np.abs(found - exact).max() < 1e-12
    centroids_only = locate(mesh, points, candidates=8, nearest_nodes=0).distance
    assert (centroids_only - exact).max() > 1e-4   # what the earlier search got wrong



def test_pruned_closest_point_search_equals_refining_every_candidate():
    # locate refines only the candidates whose lower bound (flat distance less the P2 bulge)
    # can beat the best upper bound; refining all of them instead must pick the same element,
    # barycentric point and distance bit for bit (the pruning drops only losers)
    from activeshell.geometry import closest_point as cp

    mesh = _compressed_toward_the_equator(eighth_mesh(0.05))
    rng = np.random.default_rng(2)
    points = mesh.nodes[rng.choice(mesh.n_nodes, 400)] * rng.uniform(0.99, 1.01, (400, 1))
    found = cp.locate(mesh, points)
    x = mesh.nodes[mesh.triangles]
    _, cand = cKDTree(x[:, :3].mean(axis=1)).query(points, k=16)
    _, near = cKDTree(mesh.nodes).query(points, k=4)
    cand = np.concatenate([cand, cp.node_elements(mesh)[near].reshape(len(points), -1)], axis=1)
    start = cp._flat_closest(x[cand, :3], points[:, None, :])[0]
    k = cand.shape[1]
    bary, dist = cp._refine(x[cand.ravel()], np.repeat(points, k, axis=0), start.reshape(-1, 3), 3)
    best = np.argmin(dist.reshape(-1, k), axis=1)
    rows = np.arange(len(points))
    assert np.array_equal(found.element, cand[rows, best])
    assert np.array_equal(found.distance, dist.reshape(-1, k)[rows, best])
    assert np.array_equal(found.barycentric, bary.reshape(-1, k, 3)[rows, best])


def test_closest_points_on_flat_elements_keep_every_point():
    # flat P2 elements (mid-nodes on their chords: no bulge) and points on the plane at the
    # vertices, where the bounds of neighbouring elements tie exactly: every point keeps a
    # candidate and gets its exact distance |z|
    from types import SimpleNamespace

    from activeshell.fem.elements import p2_values
    from activeshell.geometry.closest_point import locate

    n = 12
    g = np.linspace(0.0, 1.0, n + 1)
    X, Y = np.meshgrid(g, g, indexing="ij")
    corners = np.column_stack([X.ravel(), Y.ravel(), np.zeros(X.size)])
    index = np.arange(X.size).reshape(n + 1, n + 1)
    a, b, c, d = (index[:-1, :-1].ravel(), index[1:, :-1].ravel(), index[1:, 1:].ravel(),
                  index[:-1, 1:].ravel())
    tri3 = np.concatenate([np.column_stack([a, b, c]), np.column_stack([a, c, d])])
    mids = corners[tri3[:, [1, 2, 0]]] * 0.5 + corners[tri3[:, [2, 0, 1]]] * 0.5
    nodes = np.vstack([corners, mids.reshape(-1, 3)])
    triangles = np.column_stack([tri3, X.size + np.arange(3 * len(tri3)).reshape(-1, 3)])
    mesh = SimpleNamespace(nodes=nodes, triangles=triangles, n_elements=len(triangles),
                           n_nodes=len(nodes))
    rng = np.random.default_rng(3)
    points = np.vstack([corners, np.column_stack([rng.uniform(0, 1, (200, 2)),
                                                  rng.uniform(-0.1, 0.1, 200)])])
    found = locate(mesh, points)
    assert found.element.shape == (len(points),)
    assert np.allclose(found.distance, np.abs(points[:, 2]), rtol=0, atol=1e-14)
    on_surface = np.einsum("na,nai->ni", p2_values(found.barycentric),
                           nodes[triangles[found.element]])
    assert np.allclose(on_surface[:, :2], points[:, :2], rtol=0, atol=1e-14)

def test_furrow_refinement_resolves_a_creased_neck():
    # a broad pinch with a narrow crease at the equator, r = (1 - A e^{-z²/0.1})(1 - a e^{-z²/2s²})
    # √(1 - z²): the crease (depth 0.006, width s = 0.025) more than doubles H at the ring, as
    # the V-shaped neck of a dividing cell does (docs/axisymmetric.md §5). Exact H(0) =
    # (r''(0) - 1/r(0))/2. Measured errors 7.2 %, 2.0 %, 0.51 % at furrow sizes 0.01, 0.005,
    # 0.0025: second order in the furrow size (39 % at the uniform size 0.1)
    from activeshell.fem.projection import P2Projector
    from activeshell.solver.discretisation.triangulated import solve_step
    from activeshell.solver.remeshing.sizes import furrow_sizes

    A, a, s = 0.3, 0.006, 0.025
    r0 = (1 - A) * (1 - a)
    r2 = 20 * A * (1 - a) + (1 - A) * a / s**2 - r0
    exact = 0.5 * (r2 - 1 / r0)
    base = eighth_mesh(0.1)
    errors = []
    for size in (0.01, 0.005, 0.0025):
        def cap(points, size=size):
            return furrow_sizes(points, (0, 0, 1), (0, 0, 0), 0.05, size)

        mesh = remesh(base, {}, MmgSizing(0.001, 0.1, 1.3, size_cap=cap), conserve=()).mesh
        x = mesh.nodes / np.linalg.norm(mesh.nodes, axis=1)[:, None]
        z = x[:, 2:3]
        x[:, :2] *= (1 - A * np.exp(-z**2 / 0.1)) * (1 - a * np.exp(-z**2 / (2 * s**2)))
        mesh = mesh.with_nodes(x)
        res = solve_step(mesh, 0.01, 1.0)
        H = P2Projector(mesh)(res.geometry, res.mean_curvature[..., None])[:, 0]
        errors.append(abs(H[mesh.nodes[:, 2] == 0].mean() / exact - 1))
    assert errors[-1] < 0.01
    assert errors[0] / errors[1] > 3 and errors[1] / errors[2] > 3  # order 2 gives 4


def test_the_remesher_refines_the_furrow_on_both_kinds_of_cell():
    # sizes are capped at furrow_size within furrow_width of the furrow plane, in 3D (MMG sizes
    # are targets: measured median 0.0109 and 99th percentile 0.0146 for a size of 0.01) and
    # along the meridian (exact lengths)
    from types import SimpleNamespace

    from activeshell.geometry.meridian import ellipse_meridian
    from activeshell.solver.cells import AxisymmetricCell, TriangulatedCell
    from activeshell.solver.remeshing.policy import Remesher, RemeshPolicy
    from activeshell.solver.state import State

    policy = RemeshPolicy(furrow_size=0.01, furrow_width=0.05, hsiz=0.1)
    record = SimpleNamespace(snapshot=SimpleNamespace(max_curvature=None))
    mesh = eighth_mesh(0.1)
    new = Remesher(policy, 0.1, TriangulatedCell()).apply(
        State(0, 0.0, mesh, np.full(mesh.n_nodes, 0.02), 0.01), record).mesh
    x = new.nodes[: new.n_vertices]
    a, b = new.edges.T
    length = np.linalg.norm(x[a] - x[b], axis=1)
    near = np.maximum(np.abs(x[a, 2]), np.abs(x[b, 2])) < 0.04
    far = np.minimum(np.abs(x[a, 2]), np.abs(x[b, 2])) > 0.3
    assert np.percentile(length[near], 99) < 0.015
    assert np.median(length[near]) < 0.0125
    assert np.median(length[far]) > 4 * np.median(length[near])

    meridian = ellipse_meridian(1.0, 1.0, 20, True)
    new = Remesher(policy, 0.1, AxisymmetricCell()).apply(
        State(0, 0.0, meridian, np.full(meridian.n_nodes, 0.02), 0.01), record).mesh
    chords = np.linalg.norm(np.diff(new.nodes[::2], axis=0), axis=1)
    mid_z = 0.5 * (new.nodes[:-2:2, 1] + new.nodes[2::2, 1])
    assert chords[mid_z < 0.04].max() < 0.0101
    assert chords[mid_z > 0.3].min() > 0.09


@pytest.mark.parametrize("kind", ["triangulated", "axisymmetric"])
def test_a_remesh_carries_a_second_nodal_field_by_interpolation(kind):
    # the lagged passive tension (time.implicit_tension = "total") rides along a remesh as a
    # plain P2 interpolant: a quadratic in the coordinates, exact in P2, arrives at the new
    # nodes up to the interpolation of the coordinates on the curved elements and the volume
    # correction's offset (measured 3.0e-4 on the ellipsoid, 3.4e-5 on the meridian), and
    # unscaled (only the thickness keeps its integral)
    from activeshell.geometry.meridian import ellipse_meridian
    from activeshell.solver.cells import AxisymmetricCell, TriangulatedCell
    from activeshell.solver.remeshing.request import RemeshRequest

    if kind == "triangulated":
        cell, mesh = TriangulatedCell(), ash.ellipsoid((1.2, 1.0, 0.8), 0.2)
        z = lambda nodes: nodes[:, 2]  # noqa: E731
    else:
        cell, mesh = AxisymmetricCell(), ellipse_meridian(1.2, 0.8, 24, False)
        z = lambda nodes: nodes[:, 1]  # noqa: E731
    field = 1.0 + z(mesh.nodes) ** 2
    request = RemeshRequest(size=0.12, hmin=0.03, points_per_radius=0.0, hausd=0.01,
                            hgrad=1.3)
    out = cell.remesh(mesh, np.full(mesh.n_nodes, 0.02), np.zeros(1), request, field)
    assert out.mesh.n_nodes != mesh.n_nodes
    assert out.carried.shape == (out.mesh.n_nodes,)
    assert np.abs(out.carried - (1.0 + z(out.mesh.nodes) ** 2)).max() < 2e-3
    assert cell.remesh(mesh, np.full(mesh.n_nodes, 0.02), np.zeros(1), request).carried is None


@pytest.mark.parametrize("fields", [("history",), ("history", "curvature"),
                                    ("regulator", "lagged", "history", "curvature")])
def test_every_carried_field_comes_back_in_its_own_place(fields):
    # a remesh interpolates the state's optional nodal fields as one block of columns and
    # splits them again: on an unchanged mesh each field must come back as itself (the
    # history's displacement held on the mirror planes), whichever of them the state has
    from activeshell.geometry.generate import eighth_sphere
    from activeshell.solver.cells.triangulated import TriangulatedCell
    from activeshell.solver.remeshing.policy import _carried_columns, _with_carried
    from activeshell.solver.state import History, State

    mesh = eighth_sphere(1.0, 0.3)
    n = mesh.n_nodes
    rng = np.random.default_rng(1)
    cell = TriangulatedCell()
    displacement = cell.held_on_mirrors(mesh, rng.normal(size=(n, 3)))
    regulator = rng.random(n) if "regulator" in fields else None
    history = History(displacement, rng.random(n), 0.03,
                      rng.random(n) if regulator is not None else None,
                      rng.normal(size=n) if "curvature" in fields else None)
    state = State(3, 0.1, mesh, rng.random(n), 0.04,
                  lagged_tension=rng.random(n) if "lagged" in fields else None,
                  history=history, regulator=regulator)
    back = _with_carried(state, _carried_columns(state), cell)
    pairs = [(back.history.displacement, history.displacement),
             (back.history.thickness, history.thickness)]
    for name, got, want in (("regulator", back.regulator, state.regulator),
                            ("lagged", back.lagged_tension, state.lagged_tension),
                            ("history regulator", back.history.regulator, history.regulator),
                            ("curvature", back.history.mean_curvature, history.mean_curvature)):
        assert (got is None) == (want is None), name
        if want is not None:
            pairs.append((got, want))
    for got, want in pairs:
        np.testing.assert_array_equal(got, want)
    assert back.history.dt == history.dt
