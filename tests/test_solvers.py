"""The portable SuperLU fallback and PARDISO give the same step; the band is as specified."""

import numpy as np
import pytest
from conftest import PAPER, eighth_mesh

import activeshell as ash
from activeshell.solver.linear import pardiso_available
from activeshell.solver.solve.request import SolveRequest

BAND = ash.make_activity("gaussian_band", basal=1.0, overactivity=20.0, width=0.15,
                         axis=(0.0, 1.0, 0.0))


@pytest.mark.skipif(not pardiso_available(), reason="MKL PARDISO not available")
@pytest.mark.parametrize("settings", [dict(formulation="rayleighian"),
                                      dict(formulation="virtual_power", coupling="paper"),
                                      dict(formulation="virtual_power", coupling="symmetric")],
                         ids=["rayleighian", "virtual_power-paper", "virtual_power-symmetric"])
def test_scipy_fallback_matches_pardiso(settings):
    mesh = eighth_mesh(0.1)
    terms = ash.Terms(**settings)
    a = ash.solve_step(mesh, 0.02, BAND, material=PAPER, terms=terms, solver="pardiso")
    b = ash.solve_step(mesh, 0.02, BAND, material=PAPER, terms=terms, solver="scipy")
    assert a.solver == "pardiso" and b.solver == "scipy"
    # both are direct solves of the same system: agreement to round-off
    assert np.abs(a.velocity - b.velocity).max() < 1e-9 * np.abs(a.velocity).max()
    assert a.pressure == pytest.approx(b.pressure, rel=1e-9)


def test_reused_solver_gives_same_answer_on_moved_mesh():
    # the cached pattern / symbolic analysis must not leak between geometries
    mesh = eighth_mesh(0.1)
    solver = ash.ShellSolver(PAPER)
    first = solver.solve(SolveRequest(mesh, 0.02, BAND))
    moved = mesh.with_nodes(mesh.nodes * 1.05)
    again = solver.solve(SolveRequest(moved, 0.02, BAND))
    fresh = ash.solve_step(moved, 0.02, BAND, material=PAPER)
    assert np.abs(again.velocity - fresh.velocity).max() < 1e-10 * np.abs(fresh.velocity).max()
    assert np.abs(again.velocity - first.velocity).max() > 1e-3


def test_gaussian_band_profile():
    act = ash.make_activity("gaussian_band", basal=1.0, overactivity=20.0, width=0.15,
                            axis=(0.0, 0.0, 2.0))
    pts = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 0.15], [0.0, 0.0, 1.0]])
    expected = 1.0 + 19.0 * np.exp(-0.5 * (pts[:, 2] / 0.15) ** 2)
    assert np.allclose(act(pts), expected, rtol=1e-14)
    assert act(pts)[0] == pytest.approx(20.0)


def test_solver_reuse_across_different_meshes():
    # a reused ShellSolver must notice a new connectivity (no stale pattern or analysis)
    solver = ash.ShellSolver(PAPER)
    for h in (0.2, 0.15):
        mesh = ash.eighth_sphere(1.0, h)
        reused = solver.solve(SolveRequest(mesh, 0.02, BAND))
        fresh = ash.solve_step(mesh, 0.02, BAND, material=PAPER)
        assert np.abs(reused.velocity - fresh.velocity).max() < 1e-10 * np.abs(
            fresh.velocity).max()
