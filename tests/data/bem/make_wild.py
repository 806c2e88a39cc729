"""BEM files as users bring them ("from the wild"), for tests/bem.rs and tests/bem_wild.rs.

Pinned: capytaine 3.0.0, numpy 2.4.6, xarray 2026.9.0, netCDF4 1.7.6, h5py 3.16.0
(pip install capytaine==3.0.0 h5py==3.16.0 netCDF4==1.7.6). Run from this folder:
python3 make_wild.py  (about a minute on 2 cores).

Single body: the Lord's Cove float of ../../../studies/data/bem/lords-cove-float.nc (Capytaine
3.0.0, see make_bem.py there) rewritten in other layouts, so each must give the same
coefficients as that NetCDF:

* wamit-header.1/.3/.hst/.out: WAMIT text with header lines (two in .1, one in .3 and .hst),
  nondimensionalised with ULEN = 2 m as WAMIT documents, the .out giving `Length scale:`,
  `Gravity:`, `Water depth:` and the period output;
* wamit-freq.1/.3/.hst/.out: WAMIT text with frequencies (IPEROUT = 2) in the first column,
  ULEN = 1 m, the .out saying so;
* bemio.h5: WEC-Sim BEMIO layout (/simulation_parameters, /body1/properties,
  /body1/hydro_coeffs), normalised A/rho, B/(rho w), X/(rho g), C/(rho g), WAMIT's e^{+iwt}
  (the conjugate of Capytaine's excitation, as BEMIO's readCAPYTAINE does), 6 dofs with only
  heave non-zero (BEMIO fills the dofs a run did not compute with zeros);
* period-coord.nc, freq-coord.nc: the Capytaine file with `period` (omega kept as a
  coordinate of it) or `freq` (no omega variable) as the main coordinate;
* nan-rows.nc: the Capytaine file with NaN in every coefficient at its two lowest frequencies
  (as Capytaine 2.x writes them when a low-frequency solve fails);
* negative-damping.1/.3/.hst: WAMIT text (header, ULEN 1) whose damping at the three highest
  frequencies is -0.2 %, -1 % and -2 % of its peak (panel-code noise);
* inertia-1e12.nc: the Capytaine file with an inertia of 1e12 kg (issue 18: a value far
  outside the range of `drive.mass_kg`, refused by name);
* declared-1e8.nc: a NetCDF-4 file of about 20 kB declaring 1e8 frequencies (chunked and
  compressed, nothing written): a reader that trusts the declared sizes allocates gigabytes.

Two bodies (a Capytaine 3.0.0 run here): cylinder r 1.0 m, T 0.8 m at x = -3 m ("big") and
the Lord's Cove float r 0.3 m, T 0.5 m at x = +2 m ("small"), heave each, depth 20 m, coarse
meshes, 25 frequencies 0.3 to 9 rad/s and omega = inf; coupling included:

* two-body.nc (Capytaine, dofs big__Heave, small__Heave), two-body.1/.3/.hst (WAMIT with a
  header, dofs 3 and 9), two-body.h5 (BEMIO, body1 and body2).

rho 1025 kg/m^3, g 9.81 m/s^2, one wave heading (0).
"""
import sys
import time
from pathlib import Path

import capytaine as cpt
import h5py
import numpy as np
import xarray as xr

RHO, G = 1025.0, 9.81
HERE = Path(__file__).resolve().parent
LORDS_COVE = HERE.parent.parent.parent / "studies" / "data" / "bem" / "lords-cove-float.nc"
DOF_INDEX = {"Surge": 1, "Sway": 2, "Heave": 3, "Roll": 4, "Pitch": 5, "Yaw": 6}


def n_rot(*dofs):
    return sum(1 for d in dofs if (d - 1) % 6 >= 3)


class Coefficients:
    """Dimensional coefficients over finite omega (increasing), WAMIT dof indices, e^{+iwt}."""

    def __init__(self, ds, index_of):
        om = ds["omega"].values
        fin = np.isfinite(om) & (om > 0)
        self.omega = om[fin]
        rad = [str(d) for d in ds["radiating_dof"].values]
        inf = [str(d) for d in ds["influenced_dof"].values]
        self.dofs = [index_of(d) for d in rad]
        self.a = {}
        self.b = {}
        self.a_inf = {}
        self.x = {}
        self.c = {}
        for i, di in enumerate(inf):
            for j, dj in enumerate(rad):
                key = (index_of(di), index_of(dj))
                am = ds["added_mass"].isel(influenced_dof=i, radiating_dof=j).values
                self.a[key] = am[fin]
                self.b[key] = ds["radiation_damping"].isel(influenced_dof=i, radiating_dof=j).values[fin]
                if np.isinf(om).any():
                    self.a_inf[key] = float(am[np.isinf(om)][0])
                self.c[key] = float(ds["hydrostatic_stiffness"].isel(influenced_dof=i, radiating_dof=j))
            ex = ds["excitation_force"].isel(influenced_dof=i, wave_direction=0)
            re = ex.sel(complex="re").values[fin]
            im = ex.sel(complex="im").values[fin]
            self.x[index_of(di)] = re - 1j * im  # conjugate: e^{-iwt} -> e^{+iwt}


def header_lines(name, n):
    lines = [f" WAMIT Numeric Output -- Filename  {name}   (written by make_wild.py)"]
    if n > 1:
        lines.append(" PER           I     J      Abar(I,J)      Bbar(I,J)")
    return "".join(line + "\n" for line in lines[:n])


def write_wamit(c, stem, ulen=1.0, period_output=True, headers=(2, 1, 1), damping=None):
    """.1/.3/.hst nondimensionalised as WAMIT documents (A / (rho L^k), ...)."""
    first = (lambda w: 2 * np.pi / w) if period_output else (lambda w: w)
    inf_code = 0.0 if period_output else -1.0  # the omega = inf row (PER = 0; -1 as omega)
    order = np.argsort(first(c.omega))
    with open(f"{stem}.1", "w") as f:
        f.write(header_lines(Path(stem).name + ".1", headers[0]))
        for (i, j), a in sorted(c.a_inf.items()):
            k = 3 + n_rot(i, j)
            f.write(f"{inf_code:14.6e} {i:5d} {j:5d} {a / (RHO * ulen ** k):14.6e}\n")
        for n in order:
            w = c.omega[n]
            for (i, j) in sorted(c.a):
                k = 3 + n_rot(i, j)
                b = (damping if damping is not None and (i, j) == (3, 3) else c.b[(i, j)])[n]
                f.write(f"{first(w):14.6e} {i:5d} {j:5d} {c.a[(i, j)][n] / (RHO * ulen ** k):14.6e}"
                        f" {b / (RHO * w * ulen ** k):14.6e}\n")
    with open(f"{stem}.3", "w") as f:
        f.write(header_lines(Path(stem).name + ".3", headers[1]))
        for n in order:
            w = c.omega[n]
            for i in sorted(c.x):
                x = c.x[i][n] / (RHO * G * ulen ** (2 + n_rot(i)))
                f.write(f"{first(w):14.6e} {0.0:10.4f} {i:5d} {abs(x):14.6e} {np.degrees(np.angle(x)):10.4f}"
                        f" {x.real:14.6e} {x.imag:14.6e}\n")
    with open(f"{stem}.hst", "w") as f:
        f.write(header_lines(Path(stem).name + ".hst", headers[2]))
        for (i, j), v in sorted(c.c.items()):
            f.write(f"{i:5d} {j:5d} {v / (RHO * G * ulen ** (2 + n_rot(i, j))):14.6e}\n")


def write_out(stem, ulen, period_output, depth):
    mode = "periods (sec)" if period_output else "frequencies (radians/sec)"
    with open(f"{stem}.out", "w") as f:
        f.write(" -----------------------------------------------------------------------\n")
        f.write("                        WAMIT  Version 7.4 (excerpt written by make_wild.py)\n")
        f.write(" -----------------------------------------------------------------------\n\n")
        f.write(f" Input/output {mode}\n\n")
        f.write(f" Gravity:     {G:.5f}                Length scale:        {ulen:.5f}\n")
        f.write(f" Water depth:     {depth:.5f}          Water density:      1.00000\n")


def write_bemio(path, bodies, omega, depth):
    """bodies: list of (name, Coefficients rows for this body's 6 dofs, all 6N columns)."""
    nb = len(bodies)
    nf = len(omega)
    with h5py.File(path, "w") as f:
        sp = f.create_group("simulation_parameters")
        sp["w"] = omega.reshape(nf, 1)
        sp["T"] = (2 * np.pi / omega).reshape(nf, 1)
        sp["rho"] = RHO
        sp["g"] = G
        sp["water_depth"] = depth
        sp["wave_dir"] = np.array([[0.0]])
        sp["scaled"] = 0
        f.create_group("bem_data")["code"] = "CAPYTAINE"
        for b, (name, c) in enumerate(bodies):
            rows = range(6 * b + 1, 6 * b + 7)
            cols = range(1, 6 * nb + 1)
            g = f.create_group(f"body{b + 1}")
            p = g.create_group("properties")
            p["name"] = name
            p["body_number"] = b + 1
            p["cg"] = np.zeros((1, 3))
            p["cb"] = np.zeros((1, 3))
            p["disp_vol"] = 0.0
            p["dof"] = 6
            p["dof_start"] = 6 * b + 1
            p["dof_end"] = 6 * b + 6
            h = g.create_group("hydro_coeffs")
            am = np.zeros((6, 6 * nb, nf))
            rd = np.zeros((6, 6 * nb, nf))
            ai = np.zeros((6, 6 * nb))
            for r, i in enumerate(rows):
                for s, j in enumerate(cols):
                    if (i, j) in c.a:
                        am[r, s] = c.a[(i, j)] / RHO
                        rd[r, s] = c.b[(i, j)] / (RHO * omega)
                        ai[r, s] = c.a_inf[(i, j)] / RHO
            h["added_mass/all"] = am
            h["added_mass/inf_freq"] = ai
            h["radiation_damping/all"] = rd
            ex = np.zeros((6, 1, nf), dtype=complex)
            for r, i in enumerate(rows):
                if i in c.x:
                    ex[r, 0] = c.x[i] / (RHO * G)
            h["excitation/re"] = ex.real
            h["excitation/im"] = ex.imag
            h["excitation/mag"] = np.abs(ex)
            h["excitation/phase"] = np.angle(ex)
            k = np.zeros((6, 6))
            for r, i in enumerate(rows):
                for s, j in enumerate(rows):
                    if (i, j) in c.c:
                        k[r, s] = c.c[(i, j)] / (RHO * G)
            h["linear_restoring_stiffness"] = k


def plain_strings(ds):
    for name in ("radiating_dof", "influenced_dof", "complex"):
        if name in ds.coords:
            ds[name] = np.array([str(v) for v in ds[name].values], dtype=object)
    return ds


def single_body():
    ds = xr.open_dataset(LORDS_COVE).load()
    c = Coefficients(ds, lambda d: DOF_INDEX[d])
    write_wamit(c, str(HERE / "wamit-header"), ulen=2.0)
    write_out(str(HERE / "wamit-header"), 2.0, True, 20.0)
    write_wamit(c, str(HERE / "wamit-freq"), period_output=False, headers=(1, 1, 1))
    write_out(str(HERE / "wamit-freq"), 1.0, False, 20.0)
    b = c.b[(3, 3)].copy()
    peak = b.max()
    b[-3:] = [-0.002 * peak, -0.01 * peak, -0.02 * peak]
    write_wamit(c, str(HERE / "negative-damping"), headers=(1, 1, 1), damping=b)
    write_bemio(HERE / "bemio.h5", [("lords_cove_float", c)], c.omega, 20.0)
    base = plain_strings(ds.copy())
    base.attrs = {"capytaine_version": "3.0.0", "note": "rewritten by make_wild.py"}
    per = base.swap_dims({"omega": "period"}).drop_vars(["freq", "wavenumber", "wavelength"])
    per.to_netcdf(HERE / "period-coord.nc")
    fr = base.swap_dims({"omega": "freq"}).drop_vars(["omega", "period", "wavenumber", "wavelength"])
    fr.to_netcdf(HERE / "freq-coord.nc")
    nan = base.copy(deep=True)
    low = np.argsort(nan["omega"].values)[:2]
    for v in ("added_mass", "radiation_damping", "excitation_force", "Froude_Krylov_force",
              "diffraction_force"):
        arr = nan[v].values
        axis = nan[v].dims.index("omega")
        idx = [slice(None)] * arr.ndim
        idx[axis] = low
        arr[tuple(idx)] = np.nan
        nan[v].values = arr
    nan.to_netcdf(HERE / "nan-rows.nc")
    big = base.copy(deep=True)
    big["inertia_matrix"].values = np.full_like(big["inertia_matrix"].values, 1e12)
    big.to_netcdf(HERE / "inertia-1e12.nc")


def declared_huge():
    import netCDF4
    with netCDF4.Dataset(HERE / "declared-1e8.nc", "w", format="NETCDF4") as f:
        f.createDimension("omega", 100_000_000)
        f.createDimension("radiating_dof", 1)
        f.createDimension("influenced_dof", 1)
        f.createVariable("omega", "f8", ("omega",), zlib=True, chunksizes=(1_000_000,))
        f.createVariable("added_mass", "f8", ("omega", "influenced_dof", "radiating_dof"),
                         zlib=True, chunksizes=(1_000_000, 1, 1))
        f.createVariable("radiation_damping", "f8", ("omega", "influenced_dof", "radiating_dof"),
                         zlib=True, chunksizes=(1_000_000, 1, 1))
        r = f.createVariable("radiating_dof", str, ("radiating_dof",))
        r[0] = "Heave"
        i = f.createVariable("influenced_dof", str, ("influenced_dof",))
        i[0] = "Heave"


def cylinder(r, draft, resolution, name, x):
    nr, nth, nz = resolution
    hull = cpt.mesh_vertical_cylinder(length=2 * draft, radius=r, center=(x, 0, 0),
                                      resolution=(nr, nth, 2 * nz)).immersed_part()
    lid = hull.generate_lid(z=-0.02 * draft)
    body = cpt.FloatingBody(mesh=hull, lid_mesh=lid, dofs=cpt.rigid_body_dofs(only=["Heave"]),
                            center_of_mass=(x, 0, -draft / 2), name=name)
    body.inertia_matrix = body.compute_rigid_body_inertia(rho=RHO)
    body.hydrostatic_stiffness = body.compute_hydrostatic_stiffness(rho=RHO, g=G)
    return body


def two_bodies():
    big = cylinder(1.0, 0.8, (6, 32, 5), "big", -3.0)
    small = cylinder(0.3, 0.5, (4, 24, 5), "small", 2.0)
    both = big + small
    omegas = np.concatenate([np.linspace(0.3, 9.0, 25), [np.inf]])
    test = xr.Dataset(coords={"omega": omegas, "wave_direction": [0.0],
                              "radiating_dof": list(both.dofs), "water_depth": [20.0],
                              "rho": [RHO], "g": [G]})
    t = time.time()
    ds = cpt.BEMSolver().fill_dataset(test, both)
    print(f"two bodies: {len(omegas)} frequencies in {time.time() - t:.0f} s", file=sys.stderr)
    ds = plain_strings(ds)
    cpt.export_dataset(str(HERE / "two-body.nc"), ds, format="netcdf")
    ds = xr.open_dataset(HERE / "two-body.nc").load()
    index = {"big__Heave": 3, "small__Heave": 9}
    c = Coefficients(ds, lambda d: index[d])
    write_wamit(c, str(HERE / "two-body"), headers=(1, 1, 1))
    write_bemio(HERE / "two-body.h5", [("big", c), ("small", c)], c.omega, 20.0)


if __name__ == "__main__":
    single_body()
    declared_huge()
    two_bodies()
