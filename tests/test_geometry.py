"""Meshes: exact measures of the P2 sphere, curvature conventions, and rejection of bad input."""

import numpy as np
import pytest
from conftest import eighth_mesh, sphere_mesh

import activeshell as ash
from activeshell.errors import MeshError
from activeshell.fem.element_geometry import element_geometry
from activeshell.geometry.measures import enclosed_volume, surface_area
from activeshell.geometry.mesh import from_linear
from activeshell.geometry.normals import edge_frames, nodal_normals
from activeshell.model.constitutive import invariants
from activeshell.model.kinematics import build_kinematics


def test_sphere_volume_and_area_converge_at_p2_geometric_rate():
    # P2 interpolation of the sphere: volume and area errors O(h^4)
    hs = (0.2, 0.1)
    errs = np.array([[abs(enclosed_volume(sphere_mesh(h)) / (4 * np.pi / 3) - 1),
                      abs(surface_area(sphere_mesh(h)) / (4 * np.pi) - 1)] for h in hs])
    rates = np.log(errs[0] / errs[1]) / np.log(2.0)
    assert np.all(rates > 3.5), f"observed rates {rates}, errors {errs}"
    assert errs[1].max() < 3e-6


def test_eighth_sphere_closes_by_three_mirror_planes():
    m = eighth_mesh(0.1)
    assert m.multiplicity == 8 and not m.is_closed
    assert enclosed_volume(m) == pytest.approx(4 * np.pi / 3, rel=1e-5)
    assert surface_area(m) * 8 == pytest.approx(4 * np.pi, rel=1e-5)
    assert np.all(m.nodes >= -1e-14)


def test_quarter_sphere_closes_by_two_mirror_planes_with_none_at_the_equator():
    # P2 sphere measures to O(h^4) (the test above); the equator z = 0 lies inside the mesh
    m = ash.quarter_sphere(1.0, h=0.1)
    assert m.multiplicity == 4 and not m.is_closed
    assert [p.axis for p in m.symmetry_planes] == [0, 1]
    assert enclosed_volume(m) == pytest.approx(4 * np.pi / 3, rel=1e-5)
    assert surface_area(m) * 4 == pytest.approx(4 * np.pi, rel=1e-5)
    assert np.all(m.nodes[:, :2] >= -1e-14) and m.nodes[:, 2].min() == pytest.approx(-1.0)
    whole, source, signs = ash.mirror(m)
    assert whole.is_closed and whole.n_elements == 4 * m.n_elements
    assert np.allclose(whole.nodes, signs * m.nodes[source])


def test_ellipsoid_volume():
    m = ash.ellipsoid((1.2, 1.0, 0.8), h=0.1)
    assert enclosed_volume(m) == pytest.approx(4 * np.pi / 3 * 1.2 * 0.8, rel=1e-4)


@pytest.mark.parametrize("h", [0.2, 0.1])
def test_sphere_curvature_convention(h):
    # b = -a/R, H = -1/R, G = 1/R^2 (docs/model.md §1 conventions); error O(h^2) from the CR normal
    m = sphere_mesh(h)
    geo = element_geometry(m)
    normals = nodal_normals(m)
    assert np.allclose(np.linalg.norm(normals, axis=1), 1.0)
    assert np.einsum("ni,ni->n", normals, m.nodes).min() > 0.999  # outward
    kin = build_kinematics(geo, m, normals[m.n_vertices:], edge_frames(m, normals[m.n_vertices:]))
    H, G = invariants(kin.curvature)
    assert np.abs(H + 1).max() < 0.5 * h**2
    assert np.abs(G - 1).max() < 1.0 * h**2


def _tetrahedron():
    v = np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]], dtype=float)
    t = np.array([[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]])
    return v, t


def test_inward_mesh_is_flipped_outward():
    v, t = _tetrahedron()
    m = from_linear(v, t[:, [0, 2, 1]], closed=True)
    assert enclosed_volume(m) > 0


def test_inconsistent_orientation_is_rejected():
    v, t = _tetrahedron()
    t = t.copy()
    t[0] = t[0, [0, 2, 1]]
    with pytest.raises(MeshError, match="inconsistently oriented"):
        from_linear(v, t, closed=True)


def test_non_manifold_edge_is_rejected():
    v, t = _tetrahedron()
    v = np.vstack([v, [3.0, 0.0, 0.0]])
    t = np.vstack([t, [0, 1, 4]])  # a fin on edge (0, 1): three triangles share it
    with pytest.raises(MeshError, match="non-manifold"):
        from_linear(v, t, closed=True)


def test_a_surface_of_disjoint_pieces_is_refused_by_name():
    # two separate closed tetrahedra: each is a valid cell, together they are two cells, and
    # the solve would be singular (a rigid motion of each piece)
    v, t = _tetrahedron()
    both_v = np.vstack([v, v + [5.0, 0.0, 0.0]])
    both_t = np.vstack([t, t + 4])
    with pytest.raises(MeshError, match=r"^the surface is 2 disjoint pieces \(4, 4 triangles\)"):
        from_linear(both_v, both_t, closed=True)


def test_open_surface_is_rejected_where_closed_expected():
    v, t = _tetrahedron()
    with pytest.raises(MeshError, match="open surface"):
        from_linear(v, t[:3], closed=True)


def test_meshio_roundtrip(tmp_path):
    import meshio

    m = sphere_mesh(0.2)
    tri = m.triangles[:, :3]
    path = tmp_path / "cell.stl"
    meshio.write(path, meshio.Mesh(m.nodes[: m.n_vertices], [("triangle", tri)]))
    back = ash.load_mesh(path)
    assert back.n_elements == m.n_elements
    # flat P2 edge nodes: volume of the inscribed polyhedron, O(h^2) below the sphere's
    assert enclosed_volume(back) == pytest.approx(4 * np.pi / 3, rel=0.02)
    with pytest.raises(MeshError, match="not found"):
        ash.load_mesh(tmp_path / "missing.stl")


def test_mirror_of_eighth_sphere_is_the_whole_sphere():
    m = eighth_mesh(0.1)
    whole, source, signs = ash.mirror(m)
    assert whole.is_closed and whole.n_elements == 8 * m.n_elements
    assert np.allclose(whole.nodes, signs * m.nodes[source])
    assert enclosed_volume(whole) == pytest.approx(enclosed_volume(m), rel=1e-12)


def test_symmetry_plane_parsing():
    from activeshell.geometry.symmetry import SymmetryPlane

    assert SymmetryPlane.parse("y") == SymmetryPlane(1, 0.0)
    assert SymmetryPlane.parse("z = 0.5") == SymmetryPlane(2, 0.5)
    with pytest.raises(ValueError, match="unknown symmetry plane 'w'"):
        SymmetryPlane.parse("w")


def test_bow_tie_vertex_is_rejected():
    # two tetrahedra touching at one vertex: every edge is manifold, the vertex is not
    v, t = _tetrahedron()
    v2 = v.copy()
    v2[:, 0] = 2.0 - v2[:, 0]  # mirror image sharing the vertex (1, 1, 1)
    shared = 0
    verts = np.vstack([v, v2[1:]])
    remap = np.array([shared, 4, 5, 6])
    t2 = remap[t][:, [0, 2, 1]]  # mirrored copy with its orientation restored
    with pytest.raises(MeshError, match="non-manifold surface: 1 vertex"):
        from_linear(verts, np.vstack([t, t2]), closed=True)


def test_seed_noise_is_the_same_field_on_the_eighth_and_the_full_sphere():
    # the seed's wavelengths and amplitude scale with the whole cell's size, so a reduced
    # domain gets the restriction of the full cell's field (up to the node sampling of its
    # mean and RMS, a few per cent at h = 0.05)
    from activeshell.geometry.perturb import cell_half_size, perturb

    full, eighth = sphere_mesh(0.05), ash.eighth_sphere(1.0, 0.05)
    assert cell_half_size(full) == pytest.approx(1.0, abs=1e-3)
    assert cell_half_size(eighth) == pytest.approx(1.0, abs=1e-3)

    def displacement(mesh):
        moved = perturb(mesh, 0.002, seed=3)
        return np.linalg.norm(moved.nodes - mesh.nodes, axis=1), mesh.nodes

    d_full, x_full = displacement(full)
    d_eighth, x_eighth = displacement(eighth)
    assert np.sqrt(np.mean(d_eighth**2)) == pytest.approx(0.002, rel=1e-9)
    # the same point of the surface moves by the same amount on both meshes
    octant = np.all(x_full > 0.05, axis=1)
    from scipy.spatial import cKDTree

    dist, nearest = cKDTree(x_eighth).query(x_full[octant])
    close = dist < 0.01
    assert close.sum() > 50
    err = np.abs(d_full[octant][close] - d_eighth[nearest[close]]).max()
    assert err < 0.15 * 0.002, err
