"""Hypo-osmotic shock: mean thickness against eq:ode_T; writes docs/figures/hypo_thickness.png
and prints the errors quoted in docs/validation.md."""

from __future__ import annotations

import sys

import numpy as np

sys.path.insert(0, "tests")
from test_evolution import _hypo  # noqa: E402


def main() -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 3.6))
    shipped = ['time.scheme="bdf2"', 'time.geometry_update="linearly_implicit"',
               'time.implicit_tension="total"']  # the example's step (the others: the paper's)
    for dt, scheme, style, extra in ((0.05, "semi_implicit", "o", []),
                                     (0.02, "semi_implicit", "s", []),
                                     (0.05, "exponential", "^", []),
                                     (0.1, "conservative", "d", shipped)):
        rows, t, V, T, R, ode = _hypo([f"time.dt={dt}", f'time.thickness_scheme="{scheme}"',
                                       *extra])
        err = T / ode.sol(t)[0] - 1
        verr = np.abs(V / (4 / 3 * np.pi * R(t) ** 3) - 1).max()
        spread = max(r["radius_spread"] for r in rows)
        name = f"{scheme}{', BDF2 (shipped)' if extra else ''}"
        print(f"{name:30s} dt={dt}: max |T/T_ode - 1| = {np.abs(err).max():.2e}, "
              f"volume error {verr:.1e}, radius spread {spread:.1e}")
        ax.plot(t[::2], T[::2], style, ms=3, label=f"FEM {name}, dt={dt}")
        bx.plot(t, err * 100, label=f"{name}, dt={dt}")
    tt = np.linspace(0, 5, 400)
    ax.plot(tt, ode.sol(tt)[0], "k-", lw=1, label="eq:ode_T (scipy)")
    ax.set_xlabel("time")
    ax.set_ylabel("mean thickness")
    ax.legend(fontsize=7)
    bx.set_xlabel("time")
    bx.set_ylabel("relative error [%]")
    bx.axhline(0.5, color="r", lw=0.5)
    bx.axhline(-0.5, color="r", lw=0.5)
    bx.legend(fontsize=7)
    fig.suptitle("hypo-osmotic shock, eighth sphere h = 0.1")
    fig.tight_layout()
    fig.savefig("docs/figures/hypo_thickness.png", dpi=110)


if __name__ == "__main__":
    main()
