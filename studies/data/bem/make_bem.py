"""Generate the BEM fixtures of wavepump with Capytaine 3.0.0 (pip install capytaine==3.0.0).

Heave-only vertical cylinders (surface piercing, flat bottom), lid for irregular frequencies:

* lords-cove-float: r 0.30 m, draft 0.50 m, water depth 20 m (the Lord's Cove study float);
* large-float:      r 2.00 m, draft 1.00 m, water depth 20 m (radiation memory matters);

each written as Capytaine NetCDF (`<name>.nc`) and as WAMIT text (`<name>.1`, `.3`, `.hst`,
nondimensionalised with L = 1 m as WAMIT documents), plus `../../../tests/data/bem/surge-only.nc`
(a coarse surge-only body: a file without the heave dof, for the refusal test).
rho 1025 kg/m^3, g 9.81 m/s^2; the first frequency of each grid is omega = inf (the
infinite-frequency added mass, radiation only).

Run from this folder: python3 make_bem.py   (about 10 minutes on 2 cores)
"""
import sys
import time
from pathlib import Path

import capytaine as cpt
import numpy as np
import xarray as xr

RHO, G = 1025.0, 9.81
HERE = Path(__file__).resolve().parent


def cylinder(r, draft, resolution, dofs=("Heave",)):
    nr, nth, nz = resolution
    hull = cpt.mesh_vertical_cylinder(length=2 * draft, radius=r, center=(0, 0, 0),
                                      resolution=(nr, nth, 2 * nz)).immersed_part()
    lid = hull.generate_lid(z=-0.02 * draft)
    body = cpt.FloatingBody(mesh=hull, lid_mesh=lid, dofs=cpt.rigid_body_dofs(only=list(dofs)),
                            center_of_mass=(0, 0, -draft / 2), name=f"cylinder_r{r}_T{draft}")
    body.inertia_matrix = body.compute_rigid_body_inertia(rho=RHO)
    body.hydrostatic_stiffness = body.compute_hydrostatic_stiffness(rho=RHO, g=G)
    return body


def solve(body, omegas, depth):
    test = xr.Dataset(coords={"omega": np.asarray(omegas), "wave_direction": [0.0],
                              "radiating_dof": list(body.dofs), "water_depth": [depth],
                              "rho": [RHO], "g": [G]})
    t = time.time()
    ds = cpt.BEMSolver().fill_dataset(test, body)
    print(f"{body.name}: {len(omegas)} frequencies in {time.time() - t:.0f} s", file=sys.stderr)
    return ds


def write_wamit_hst(ds, path):
    """WAMIT .hst: I J C(I,J) / (rho g L^2) for the translational dofs (L = 1 m)."""
    index = {"Surge": 1, "Sway": 2, "Heave": 3}
    c = ds["hydrostatic_stiffness"]
    with open(path, "w") as f:
        for di in c.coords["influenced_dof"].values:
            for dj in c.coords["radiating_dof"].values:
                v = float(c.sel(influenced_dof=di, radiating_dof=dj)) / (RHO * G)
                f.write(f"{index[str(di)]:5d} {index[str(dj)]:5d} {v:12.6e}\n")


def plain_dof_names(ds):
    """numpy 2 string dtypes do not survive xarray's NetCDF encoder: use Python strings."""
    for c in ("radiating_dof", "influenced_dof"):
        ds[c] = np.array([str(v) for v in ds[c].values], dtype=object)
    return ds


def export(ds, name, out=HERE):
    ds = plain_dof_names(ds)
    cpt.export_dataset(str(out / f"{name}.nc"), ds, format="netcdf")
    cpt.export_dataset(str(out / name), ds, format="wamit", exports=("1", "3"))
    write_wamit_hst(ds, out / f"{name}.hst")


def main():
    small = np.concatenate([[np.inf], np.linspace(0.2, 1.0, 5), np.linspace(1.25, 8.0, 28),
                            np.linspace(8.5, 12.0, 8)])
    export(solve(cylinder(0.30, 0.50, (6, 40, 10)), small, 20.0), "lords-cove-float")
    large = np.concatenate([[np.inf], np.linspace(0.1, 1.0, 10), np.linspace(1.2, 5.0, 20),
                            np.linspace(5.5, 8.0, 6)])
    export(solve(cylinder(2.0, 1.0, (14, 84, 7)), large, 20.0), "large-float")
    tests = HERE.parent.parent.parent / "tests" / "data" / "bem"
    tests.mkdir(parents=True, exist_ok=True)
    surge = solve(cylinder(0.30, 0.50, (3, 16, 4), dofs=("Surge",)), [1.0, 2.0, 3.0], 20.0)
    cpt.export_dataset(str(tests / "surge-only.nc"), plain_dof_names(surge), format="netcdf")


if __name__ == "__main__":
    main()
