"""One step of the paper's cytokinesis setting: Gaussian band of over-activity at the equator.

Prints the pressure, the dissipation and power of every term, and the power balance.
"""

import activeshell as ash

material = ash.Material(viscosity=1.0, depolymerization=4.0, polymerization=0.08)
mesh = ash.sphere(radius=1.0, h=0.08)
band = ash.make_activity("gaussian_band", basal=1.0, overactivity=20.0, width=0.15,
                         axis=(0.0, 0.0, 1.0))
result = ash.solve_step(mesh, thickness=0.02, activity=band, material=material, volume_rate=0.0)

print(f"mesh: {mesh.n_elements} triangles, {result.n_dofs} dofs, solver {result.solver}")
print(f"pressure P = {result.pressure:.6f}   max |U| = {abs(result.velocity).max():.4f}")
for name, value in sorted(result.totals.items()):
    print(f"  {name:32s} {value: .6e}")
dissipation = sum(v for k, v in result.totals.items() if k.startswith("D_"))
inputs = sum(result.totals["P_" + k] for k in ash.model.operator.ACTIVE_TERMS
             if "P_" + k in result.totals) + result.totals["P_pressure"]
# Under the default (Rayleighian) formulation the velocity makes R = D - P_in stationary.
# D is quadratic in the strain rates, so at the stationary point the power input is twice
# the dissipation: 2 D = P_in (docs/model.md §2). Under model.formulation = "virtual_power"
# the passive stresses are counted once, and D = P_in.
print(f"power balance: 2 x dissipation {2 * dissipation:.6e} = power input {inputs:.6e}")
