"""Reduced domains: the eighth sphere with three mirror planes reproduces the full sphere."""

import numpy as np
from conftest import PAPER, eighth_mesh, sphere_mesh

import activeshell as ash

BAND = ash.make_activity("gaussian_band", basal=1.0, overactivity=20.0, width=0.15,
                         axis=(0.0, 1.0, 0.0))  # band about the plane y = 0
T = 0.02


def test_eighth_sphere_equals_mirrored_full_sphere_exactly():
    # same nodes (the full mesh is the mirror image of the eighth): the symmetric solution of the
    # full problem must coincide with the reduced one up to solver round-off
    eighth = eighth_mesh(0.1)
    whole, source, signs = ash.mirror(eighth)
    r8 = ash.solve_step(eighth, T, BAND, material=PAPER)
    rf = ash.solve_step(whole, T, BAND, material=PAPER)
    scale = np.abs(rf.velocity).max()
    assert np.abs(rf.velocity - signs * r8.velocity[source]).max() < 1e-8 * scale
    assert abs(rf.pressure - r8.pressure) < 1e-8 * abs(rf.pressure)
    for key in ("D_stretch", "D_bend", "P_contractility"):
        assert abs(8 * r8.totals[key] - rf.totals[key]) < 1e-8 * abs(rf.totals[key])


def test_eighth_sphere_matches_independent_full_sphere_mesh():
    # different meshes: agreement within the discretisation error at h = 0.08 (the L2 change
    # between h = 0.08 and 0.04 is 0.33 %, test_convergence); measured gap ~1e-3 of max |U|
    from activeshell.geometry.closest_point import evaluate_p2, locate

    eighth = eighth_mesh(0.08)
    full = sphere_mesh(0.08)
    r8 = ash.solve_step(eighth, T, BAND, material=PAPER)
    rf = ash.solve_step(full, T, BAND, material=PAPER)
    loc = locate(full, eighth.nodes)
    u_full = evaluate_p2(full, loc, rf.velocity)
    gap = np.abs(u_full - r8.velocity).max() / np.abs(r8.velocity).max()
    assert gap < 5e-3, f"max relative gap {gap:.2e}"
    assert abs(rf.pressure / r8.pressure - 1) < 1e-4
