"""Toy check of the penalty law of docs/confinement.md §2: the same drop (tension gamma, volume
4/3 pi R^3) between plates z = +-h, but the plates act through a quadratic penalty,
traction k <z - h>_+ along -e_z per unit shell area (a Winkler foundation of stiffness k).
Axisymmetric meridian from the pole to the equator solved as a BVP (scipy solve_bvp) in
arclength; unknowns the arclength L and the pressure P.  Compares the plate force
F_k = int p_c dA with the exact F(h) and with F(h + P/k) (the "effective gap" prediction),
and reports the penetration at the pole (P/k expected) and the smearing length sqrt(gamma/k).
"""
import numpy as np
from plates_on_sphere import mirrored_profile, solve_closed
from scipy.integrate import solve_bvp


def penalty_drop(h, k, R=1.0, gamma=1.0, n=4000):
    V = 4 / 3 * np.pi * R ** 3
    eps = 1e-3 * 2 * gamma / (R * k)          # 1e-3 of the expected penetration: a C-infinity
    def pc(z):                                 # <z - h>_+ for the collocation; changes F by ~eps
        x = (z - h) / eps
        return k * eps * np.where(x > 30, x, np.log1p(np.exp(np.minimum(x, 30))))

    def f(s, y, p):
        L, P = p
        r, z, phi, v, _ = y
        load = (P - pc(z)) / gamma
        safe = np.where(r > 1e-12, r, 1.0)
        dphi = np.where(r > 1e-12, load - np.sin(phi) / safe, 0.5 * load)
        return np.vstack([L * np.cos(phi), -L * np.sin(phi), L * dphi,
                          L * np.pi * r ** 2 * np.sin(phi),
                          L * 2 * np.pi * r * pc(z)])            # running plate force

    def bc(ya, yb, p):
        return np.array([ya[0], ya[2], ya[3], ya[4], yb[1], yb[2] - np.pi / 2, yb[3] - V / 2])

    # initial guess: the exact shape (arclength-parametrised)
    pts = mirrored_profile(h)
    arc = np.concatenate([[0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
    s = np.linspace(0, 1, n)
    r = np.interp(s * arc[-1], arc, pts[:, 0])
    z = np.interp(s * arc[-1], arc, pts[:, 1])
    phi = np.unwrap(np.arctan2(-np.gradient(z), np.gradient(r)))
    phi[0] = 0
    a, c, P, F, _ = solve_closed(h, R, gamma)
    y0 = np.vstack([r, z, phi, np.zeros_like(s), np.zeros_like(s)])
    sol = solve_bvp(f, bc, s, y0, p=[arc[-1], P], tol=1e-7, max_nodes=200000)
    assert sol.success, sol.message
    L, Pk = sol.p
    return Pk, sol.y[4, -1], sol.y[1, 0] - h


if __name__ == "__main__":
    h, gamma = 0.8, 1.0
    a, c, P, F, _ = solve_closed(h)
    dh = 1e-4
    slope = (solve_closed(h + dh)[3] - solve_closed(h - dh)[3]) / (2 * dh)
    print(f"exact: F({h}) = {F:.6f}, P = {P:.6f}, dF/dh = {slope:.4f}")
    print(f"{'k':>7} {'pen.':>9} {'P/k':>9} {'ell_k':>7} {'F_k':>10} {'F_k - F':>10} "
          f"{'F(h+P/k)-F':>11} {'P_k - P':>10}")
    for k in [250, 500, 1000, 2000, 4000]:
        Pk, Fk, pen = penalty_drop(h, k)
        Fe = solve_closed(h + Pk / k)[3]
        print(f"{k:7d} {pen:9.2e} {Pk / k:9.2e} {np.sqrt(gamma / k):7.4f} {Fk:10.6f} "
              f"{Fk - F:10.2e} {Fe - F:11.2e} {Pk - P:10.2e}")
