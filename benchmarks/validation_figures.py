"""Print the figures quoted in docs/validation.md (the tests assert bounds on the same numbers)."""

from __future__ import annotations

import sys

import numpy as np
import scipy.sparse.linalg as spla

import activeshell as ash
from activeshell.fem.element_geometry import element_geometry
from activeshell.fem.forms import stiffness_and_mass
from activeshell.geometry.closest_point import evaluate_p2, locate

sys.path.insert(0, "tests")
from test_convergence import l2_change  # noqa: E402
from test_sphere_pressure import STEADY_TERMS, T0  # noqa: E402

PAPER = ash.Material()
BAND = ash.make_activity("gaussian_band", basal=1.0, overactivity=20.0, width=0.15,
                         axis=(0.0, 1.0, 0.0))
EXACT = np.array([0.0] + [2.0] * 3 + [6.0] * 5)


def eigen() -> None:
    print("Laplace-Beltrami eigenvalues of the unit sphere, max |λ_h - l(l+1)| over l = 0..2")
    for space in ("P2", "CR"):
        for h in (0.4, 0.2, 0.1):
            m = ash.sphere(1.0, h)
            K, M = stiffness_and_mass(m, element_geometry(m), space)
            vals = np.sort(spla.eigsh(K.tocsc(), k=9, M=M.tocsc(), sigma=-0.5,
                                      return_eigenvectors=False))
            print(f"  {space} h={h:<5} error {np.abs(vals - EXACT).max():.3e}")


def pressure() -> None:
    for h in (0.1, 0.05):
        res = ash.solve_step(ash.sphere(1.0, h), T0, 1.0, material=PAPER)
        exact = sum(STEADY_TERMS.values())
        print(f"uniform sphere h={h}: P = {res.pressure:.8f}, derived {exact:.8f}, rel error "
              f"{res.pressure / exact - 1:.2e}, max|U| = {np.abs(res.velocity).max():.2e}, "
              f"weak-form residual {res.residual:.1e}")


def symmetry_and_convergence() -> None:
    e8 = ash.eighth_sphere(1.0, 0.08)
    full = ash.sphere(1.0, 0.08)
    r8 = ash.solve_step(e8, 0.02, BAND)
    rf = ash.solve_step(full, 0.02, BAND)
    u = evaluate_p2(full, locate(full, e8.nodes), rf.velocity)
    gap = np.abs(u - r8.velocity).max() / np.abs(r8.velocity).max()
    print(f"eighth vs independent full sphere, h=0.08: max |ΔU|/max|U| = {gap:.2e}, "
          f"P {r8.pressure:.8f} vs {rf.pressure:.8f}")
    for name, make in (("eighth", ash.eighth_sphere), ("full", ash.sphere)):
        hs = (0.08, 0.04, 0.02) if name == "eighth" or "--full" in sys.argv else (0.08, 0.04)
        meshes = [make(1.0, h) for h in hs]
        sols = [ash.solve_step(m, 0.02, BAND).velocity for m in meshes]
        rel = []
        for i in range(len(hs) - 1):
            d, n = l2_change(meshes[i], sols[i], meshes[i + 1], sols[i + 1])
            rel.append(d / n)
        order = (np.log(rel[0] / rel[1]) / np.log(2.0)) if len(rel) > 1 else float("nan")
        print(f"convergence {name} h={hs}: relative L2 changes {np.round(rel, 6).tolist()}, "
              f"order {order:.2f}")


def shear_penalty() -> None:
    m = ash.eighth_sphere(1.0, 0.04)
    geo = element_geometry(m)
    ref = None
    rows = []
    for k in (1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6):
        mat = ash.Material(shear_penalty=k)
        r = ash.solve_step(m, 0.02, BAND, material=mat)
        g = r.strain_rates[..., 6:8]
        gam = np.sqrt(((g**2).sum(-1) * geo.weights).sum())
        dtot = sum(r.totals[x] for x in ("D_stretch", "D_bend", "D_cross", "D_shear"))
        rows.append((k, gam, r.totals["D_shear"] / dtot, r.totals["D_bend"], r.velocity))
    ref = rows[2][4]
    print("k_pen study (eighth sphere h=0.04, band): k, ||γ||_L2, D_shear/D, D_bend, "
          "max|U - U(k=100)|/max|U|")
    for k, gam, share, db, u in rows:
        print(f"  {k:8.0e} {gam:.3e} {share:.3e} {db:.5e} "
              f"{np.abs(u - ref).max() / np.abs(ref).max():.2e}")


if __name__ == "__main__":
    eigen()
    pressure()
    symmetry_and_convergence()
    shear_penalty()
