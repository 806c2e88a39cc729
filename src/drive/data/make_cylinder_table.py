"""The nondimensional heave table of the plain float drive (src/drive/float.rs), computed once
with Capytaine 3.0.0 (pip install capytaine==3.0.0) and committed as cylinder_heave.csv.

A surface-piercing vertical cylinder of radius r = 1 m and draft T in deep water, heave only,
lid for irregular frequencies, rho 1025 kg/m^3, g 9.81 m/s^2. Columns:

  draft_over_radius   T / r
  omega_nondim        omega sqrt(r / g)
  added_mass_nondim   A / (rho r^3)
  damping_ratio       B / B_FK, B_FK = omega^3 |X_FK|^2 / (2 rho g^3) the deep-water Haskind
                      damping of the long-wave Froude-Krylov force X_FK = rho g pi r^2 e^{-k T}
                      (the float drive's own excitation model), so the drive's finite-depth
                      Haskind damping times this ratio follows the BEM damping.

Both ratios are Froude-scale invariant (any r), so the table serves every radius.
Run from this folder: python3 make_cylinder_table.py   (about 5 minutes on 2 cores)
"""
import sys
import time

import capytaine as cpt
import numpy as np
import xarray as xr

RHO, G = 1025.0, 9.81
DRAFTS = [0.25, 0.5, 1.0, 1.5, 2.0, 3.0, 4.0]
OMEGA_ND = [0.05, 0.1, 0.15, 0.2, 0.3, 0.4, 0.5, 0.7, 1.0]


def cylinder(draft):
    nz = max(4, int(round(8 * draft)))
    hull = cpt.mesh_vertical_cylinder(length=2 * draft, radius=1.0, center=(0, 0, 0),
                                      resolution=(8, 48, 2 * nz)).immersed_part()
    lid = hull.generate_lid(z=-0.02 * draft)
    return cpt.FloatingBody(mesh=hull, lid_mesh=lid, dofs=cpt.rigid_body_dofs(only=["Heave"]),
                            center_of_mass=(0, 0, -draft / 2), name=f"T{draft}")


def main():
    omegas = np.array(OMEGA_ND) * np.sqrt(G)
    rows = []
    for draft in DRAFTS:
        t = time.time()
        test = xr.Dataset(coords={"omega": omegas, "wave_direction": [0.0],
                                  "radiating_dof": ["Heave"], "water_depth": [np.inf],
                                  "rho": [RHO], "g": [G]})
        ds = cpt.BEMSolver().fill_dataset(test, cylinder(draft))
        print(f"T/r {draft}: {time.time() - t:.0f} s", file=sys.stderr)
        for w, wn in zip(omegas, OMEGA_ND):
            a = float(ds.added_mass.sel(omega=w).squeeze())
            b = float(ds.radiation_damping.sel(omega=w).squeeze())
            k = w * w / G
            x_fk = RHO * G * np.pi * np.exp(-k * draft)
            b_fk = w ** 3 * x_fk ** 2 / (2 * RHO * G ** 3)
            rows.append((draft, wn, a / RHO, b / b_fk))
    with open("cylinder_heave.csv", "w") as f:
        f.write("# Heave of a vertical cylinder in deep water, Capytaine "
                f"{cpt.__version__} (make_cylinder_table.py)\n")
        f.write("draft_over_radius,omega_nondim,added_mass_nondim,damping_ratio\n")
        for r in rows:
            f.write(f"{r[0]},{r[1]},{r[2]:.6e},{r[3]:.6e}\n")


if __name__ == "__main__":
    main()
