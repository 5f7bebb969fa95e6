"""Quasi-static compression of a tension-only closed membrane ("liquid drop") between two
frictionless parallel plates at z = +-h, conserved volume V = 4/3 pi R^3, uniform isotropic
tension gamma.  See docs/confinement.md, section 1.

Free surface: axisymmetric constant-mean-curvature (Delaunay) surface, kappa_1 + kappa_2 = P/gamma,
tangent to the plates at the contact line r = a (contact angle 180 deg).  With c = P/(2 gamma)
and phi the angle of the meridian tangent below the horizontal, the first integral (vertical
force balance on a horizontal cut) is

    sin(phi) = c (r - a^2/r),   so   r(phi) = (sin(phi) + S)/(2c),  S = sqrt(sin^2 + 4 c^2 a^2),

from the contact line (phi = 0, r = a) to the equator (phi = pi/2, r = r_m).  Plate force
F = P pi a^2 = 2 pi gamma c a^2  (= pi P r_m^2 - 2 pi gamma r_m).

Three independent evaluations are printed:
  F_closed : P pi a^2 from the first-integral solution (quadrature in phi);
  F_shoot  : the same with the meridian integrated as an ODE in arclength from Laplace's law
             (no first integral used), a and c found by shooting;
  F_work   : -gamma dA/d(2h) at fixed volume (virtual work / power balance), central FD.

Run:  python plates_on_sphere.py            (prints the table for R = 1, gamma = 1)
"""

import numpy as np
from scipy.integrate import quad, solve_ivp
from scipy.optimize import fsolve

from activeshell.analysis.liquid_drop import liquid_drop


def solve_closed(h, R=1.0, gamma=1.0):
    """(a, c, P, F, A_total) for half-gap h, volume 4/3 pi R^3, tension gamma: the package's
    closed form (activeshell.analysis.liquid_drop)."""
    d = liquid_drop(h, R, gamma)
    return d.a, d.c, d.pressure, d.force, d.area


def _shoot(a, c):
    """Integrate r' = cos phi, z' = -sin phi, phi' = 2c - sin(phi)/r (Laplace, arclength s) from
    the contact line (r=a, z=0, phi=0) to phi = pi/2.  Returns (drop in z, half volume)."""
    def rhs(s, y):
        r, z, phi, v = y
        return [np.cos(phi), -np.sin(phi), 2 * c - np.sin(phi) / r, np.pi * r * r * np.sin(phi)]

    def equator(s, y):
        return y[2] - np.pi / 2
    equator.terminal, equator.direction = True, 1
    sol = solve_ivp(rhs, [0, 20.0], [a, 0.0, 0.0, 0.0], events=equator, rtol=1e-12, atol=1e-14,
                    method="DOP853")
    y = sol.y_events[0][0]
    drop = -y[1]
    return drop, y[3]          # int pi r(z)^2 dz over the half: the whole half volume


def solve_shoot(h, R=1.0, gamma=1.0, guess=None):
    V = 4.0 / 3.0 * np.pi * R ** 3

    def eqs(x):
        a, c = x
        drop, v = _shoot(a, c)
        return [drop - h, 2 * v - V]
    a, c = fsolve(eqs, guess, xtol=1e-13)
    return a, c, 2 * gamma * c * np.pi * a * a


def main(R=1.0, gamma=1.0, hs=(0.9, 0.8, 0.7), dh=1e-4):
    print(f"R = {R}, gamma = {gamma}, V = 4/3 pi R^3;  plates at z = +-h")
    print(f"{'h':>5} {'a':>10} {'r_m':>10} {'P':>10} {'F=P pi a^2':>12} {'F_shoot':>12} "
          f"{'F_work':>12} {'cut':>9} {'A/4piR^2':>9}")
    for h in hs:
        a, c, P, F, A = solve_closed(h, R, gamma)
        r_m = (1 + np.sqrt(1 + 4 * c * c * a * a)) / (2 * c)
        cut = np.pi * P * r_m ** 2 - 2 * np.pi * gamma * r_m - F     # second form of F: 0
        _, _, Fs = solve_shoot(h, R, gamma, guess=[a, c])
        Ap = solve_closed(h + dh, R, gamma)[4]
        Am = solve_closed(h - dh, R, gamma)[4]
        Fw = -gamma * (Ap - Am) / (2 * dh) / 2            # F = -gamma dA/d(gap), gap = 2h
        print(f"{h:5.2f} {a:10.6f} {r_m:10.6f} {P:10.6f} {F:12.8f} {Fs:12.8f} {Fw:12.8f} "
              f"{cut:9.1e} {A / (4 * np.pi * R * R):9.6f}")
    # small compression: F -> 0, P -> 2 gamma/R
    a, c, P, F, A = solve_closed(0.999 * R, R, gamma)
    print(f"h = 0.999 R: a = {a:.5f}, P = {P:.6f} (2 gamma/R = {2 * gamma / R}), F = {F:.6f}")



def mirrored_profile(h, R=1.0, gamma=1.0, n_free=2000, n_plate=400):
    """(r, z) points of the compressed cell's upper half, from the north pole along the plate
    (z = h) to the contact line r = a, then down the free surface to the equator (r_m, 0):
    the input of geometry.profile = "file" with geometry.mirror = true (the exact drop shape,
    for the single-solve check of docs/confinement.md §1.6)."""
    a, c, *_ = solve_closed(h, R, gamma)
    plate = np.stack([np.linspace(0, a, n_plate, endpoint=False), np.full(n_plate, h)], 1)
    phi = np.linspace(0, np.pi / 2, n_free)
    S = np.sqrt(np.sin(phi) ** 2 + 4 * c * c * a * a)
    r = (np.sin(phi) + S) / (2 * c)
    z = np.array([h - quad(lambda p: np.sin(p) / (2 * c) * (1 + np.sin(p) / np.sqrt(
        np.sin(p) ** 2 + 4 * c * c * a * a)), 0, q, epsabs=1e-14)[0] for q in phi])
    z[-1] = 0.0
    return np.concatenate([plate, np.stack([r, z], 1)])


if __name__ == "__main__":
    main()
