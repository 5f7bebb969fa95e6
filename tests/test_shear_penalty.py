"""Shear penalty k_pen (eq:phi): the shear rate falls and the solution converges as k_pen grows.

Study (docs/validation.md): on the band problem, |γ| falls from 2.6e-2 (k=1) to 5e-4 (k=100)
and the velocity settles; beyond k ~ 1e4 at h = 0.04 the O(h^2) misalignment of the CR director
with the P2 tangents starts to lock the membrane flow (max |U| drops by 0.2-0.7 %), so the
default is k_pen = 100.
"""

import numpy as np
from conftest import PAPER, eighth_mesh

import activeshell as ash
from activeshell.fem.element_geometry import element_geometry

BAND = ash.make_activity("gaussian_band", basal=1.0, overactivity=20.0, width=0.15,
                         axis=(0.0, 1.0, 0.0))


def test_shear_rate_falls_and_velocity_converges_with_penalty():
    mesh = eighth_mesh(0.05)
    geo = element_geometry(mesh)
    ks = (1.0, 10.0, 100.0)
    gammas, velocities = [], []
    for k in ks:
        mat = ash.Material(**{**PAPER.model_dump(), "shear_penalty": k})
        res = ash.solve_step(mesh, 0.02, BAND, material=mat)
        g = res.strain_rates[..., 6:8]
        gammas.append(np.sqrt(((g**2).sum(-1) * geo.weights).sum()))
        velocities.append(res.velocity)
    assert gammas[0] > 5 * gammas[1] and gammas[1] > 3 * gammas[2], f"|γ| = {gammas}"
    assert gammas[2] < 2e-3
    changes = [np.abs(velocities[i + 1] - velocities[i]).max() for i in range(2)]
    scale = np.abs(velocities[-1]).max()
    assert changes[1] < 0.5 * changes[0], f"changes {changes}"
    assert changes[1] < 2e-3 * scale
    assert ash.Material().shear_penalty == 100.0
