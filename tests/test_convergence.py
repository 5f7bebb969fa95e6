"""Mesh convergence of the band problem: successive L2 changes of U and the observed order."""

import numpy as np
import pytest
from conftest import PAPER, eighth_mesh, sphere_mesh

import activeshell as ash
from activeshell.fem.element_geometry import element_geometry
from activeshell.geometry.closest_point import evaluate_p2, locate

BAND = ash.make_activity("gaussian_band", basal=1.0, overactivity=20.0, width=0.15,
                         axis=(0.0, 1.0, 0.0))


def l2_change(coarse, u_coarse, fine, u_fine) -> tuple[float, float]:
    """||u_fine - u_coarse|| and ||u_fine|| in L2 over the fine surface (closest-point map)."""
    geo = element_geometry(fine)
    loc = locate(coarse, geo.points.reshape(-1, 3))
    uc = evaluate_p2(coarse, loc, u_coarse).reshape(geo.points.shape)
    uf = np.einsum("qa,eai->eqi", geo.p2, u_fine[fine.triangles])
    diff = np.sqrt((((uf - uc) ** 2).sum(-1) * geo.weights).sum())
    norm = np.sqrt(((uf**2).sum(-1) * geo.weights).sum())
    return diff, norm


def _study(make, hs):
    meshes = [make(h) for h in hs]
    sols = [ash.solve_step(m, 0.02, BAND, material=PAPER).velocity for m in meshes]
    changes = [l2_change(meshes[i], sols[i], meshes[i + 1], sols[i + 1])[0]
               for i in range(len(hs) - 1)]
    rate = np.log(changes[0] / changes[1]) / np.log(hs[0] / hs[1])
    return changes, rate, l2_change(meshes[-2], sols[-2], meshes[-1], sols[-1])[1]


def test_convergence_eighth_sphere():
    # the eighth sphere is the full problem exactly (test_symmetry); successive changes must
    # shrink at least at second order (P2 velocity, O(h^2) director curvature)
    changes, rate, norm = _study(eighth_mesh, (0.08, 0.04, 0.02))
    assert rate > 2.0, f"observed order {rate:.2f}, changes {changes}"
    assert changes[-1] / norm < 2e-3


@pytest.mark.slow
def test_convergence_full_sphere():
    changes, rate, norm = _study(sphere_mesh, (0.08, 0.04, 0.02))
    print(f"full sphere L2 changes {changes}, relative {np.array(changes) / norm}, "
          f"order {rate:.2f}")
    assert rate > 2.0, f"observed order {rate:.2f}, changes {changes}"
    assert changes[-1] / norm < 2e-3
