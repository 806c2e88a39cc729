"""Issue 18 part 1, physical consistency (ids Y): bodies the step cannot resolve, a negative
BEM inertia, a float that does not float at its draft, and runs that break the energy
balance in `study`, a record study and `optimise`. Each of the refusals ran to exit 0 with an
impossible answer on the original main; the `ok` cases are the same bodies made consistent.
The regression tests are in tests/physics_checks.rs."""
from harness import case
from cases import rd, wr, small, study
import shutil

def rao(d, k, mass=143.0, dt=None):
    wr(d, "studies/raok.csv", f"freq_hz,magnitude_n_m,phase_rad\n0.01,{k},-0.4\n2.0,{k},-0.9\n")
    t = small(d); head, rest = t.split("[float]", 1); _, tail = rest.split("[study]", 1)
    t = head + f'[drive]\nkind = "rao"\nfile = "raok.csv"\nmass_kg = {mass}\nstiffness_n_m = {k}\n\n[study]' + tail
    if dt is not None: t = t.replace("dt_s = 0.05", f"dt_s = {dt}")
    return study(d, t, "studies/rao-stiff.toml")

def wamit(d, edit_1=lambda t: t, hst=None):
    src = d / "studies/data/bem"
    (src / "w.1").write_text(edit_1((src / "lords-cove-float.1").read_text()))
    shutil.copy(src / "lords-cove-float.3", src / "w.3")
    (src / "w.hst").write_text(hst if hst is not None else (src / "lords-cove-float.hst").read_text())
    t = small(d); head, rest = t.split("[float]", 1); _, tail = rest.split("[study]", 1)
    drive = '[drive]\nkind = "bem"\nfile = "data/bem/w.1"\ndof = "Heave"\nradiation = "constant"\nmass_kg = 143.0\n\n'
    return study(d, head + drive + "[study]" + tail, "studies/bem.toml")

def negative_a(text):
    out = []
    for l in text.splitlines():
        f = l.split()
        if len(f) >= 4 and f[1] == "3" and f[2] == "3":
            f[3] = f"{-1e5 / 1025.0:e}"; l = "\t".join(f)
        out.append(l)
    return "\n".join(out) + "\n"

HARD = '[drive]\nkind = "direct"\nforce_per_m_n_m = 3e5\n\n'
def with_drive(t, drive):
    head, rest = t.split("[float]", 1); _, tail = rest.split("[study]", 1)
    return head + drive + "[study]" + tail

@case("Y01-rao-stiff-1e6", "RAO drive 143 kg on 1e6 N/m at dt 0.05 (was: 7.7e-3 m3/s, 3e4 impacts/h)", needles=("rao-stiff.toml", "study.dt_s", "drive.stiffness_n_m", "dt_s <="))
def _(d): return rao(d, 1e6)
@case("Y02-rao-stiff-1e8", "RAO drive 143 kg on 1e8 N/m at dt 0.05 (was: 0.19 m3/s, 5.8e5 impacts/h)", needles=("rao-stiff.toml", "study.dt_s", "drive.stiffness_n_m", "dt_s <="))
def _(d): return rao(d, 1e8)
@case("Y03-rao-stiff-usable-dt", "the 1e6 N/m body at the largest usable dt the refusal names (6.0e-3 s)", expect="ok", timeout=60)
def _(d): return rao(d, 1e6, dt=0.006)
@case("Y04-wamit-hst-1e6", "WAMIT .hst heave stiffness 1e6 N/m at dt 0.05", needles=("bem.toml", "study.dt_s", "w.1", "dt_s <="))
def _(d): return wamit(d, hst=f"    3     3 {1e6 / (1025 * 9.81):e}\n")
@case("Y05-netcdf-stiffness-1e6", "Capytaine NetCDF hydrostatic_stiffness 1e6 N/m at dt 0.05", needles=("bem.toml", "study.dt_s", "lords-cove-float.nc", "dt_s <="))
def _(d):
    import h5py
    with h5py.File(d / "studies/data/bem/lords-cove-float.nc", "r+") as f:
        f["hydrostatic_stiffness"][...] = 1e6
    t = rd(d, "studies/lords-cove-bem.toml")
    t = (t.replace("realisations = 8", "realisations = 1").replace("duration_s = 1200.0", "duration_s = 200.0")
          .replace("sample_time_series_s = 300.0", "sample_time_series_s = 50.0").replace("plots = true", "plots = false"))
    return study(d, t, "studies/bem.toml")
@case("Y06-bem-added-mass-neg", "WAMIT added mass -1e5 kg at every frequency (m + A < 0; was: stroke above the travel)", needles=("w.1", "added_mass", "not positive"))
def _(d): return wamit(d, edit_1=negative_a)
@case("Y07-float-r5-200kg", "float radius 5 m, draft 2 m, mass 200 kg (displaces 161 t)", needles=("bad.toml", "float.mass_kg"))
def _(d): return study(d, small(d).replace("radius_m = 0.30", "radius_m = 5.0").replace("draft_m = 0.50", "draft_m = 2.0\nmass_kg = 200.0"))
@case("Y08-float-r5-ballasted", "the same float at its ballasted mass (default): within its kinematic bounds", expect="ok", timeout=60)
def _(d): return study(d, small(d).replace("radius_m = 0.30", "radius_m = 5.0").replace("draft_m = 0.50", "draft_m = 2.0"))
@case("Y09-study-energy", "study, direct drive 3e5 N/m on the bare piston: energy balance off", needles=("sea state `a` (sea_state[0]), realisation 0", "physical check", "energy balance"))
def _(d): return study(d, with_drive(small(d), HARD))
@case("Y10-records-energy", "record study (NDBC month), direct drive 3e5 N/m", needles=("record ", "realisation 0", "physical check"), timeout=120)
def _(d):
    t = rd(d, "studies/ndbc-jan-2018-records.toml")
    return study(d, with_drive(t, HARD), "studies/rec.toml")
@case("Y11-optimise-energy", "optimise on the direct drive 3e5 N/m: no optimum on violating runs", needles=("physical check",), timeout=120)
def _(d):
    opt = rd(d, "studies/optimise-lords-cove.toml"); _, table = opt.split("[optimise]", 1)
    t = with_drive(small(d), HARD) + "\n[optimise]" + table.replace("sea_states = [7, 8, 13]", "sea_states = [0, 1]")
    wr(d, "studies/opt.toml", t)
    return dict(args=["optimise", "studies/opt.toml", "--out", "o"], out="o")
@case("Y12-optimise-report-says-passed", "optimise-lords-cove with 1 realisation, 2 swarm iterations: the optimum's report says its checks passed", expect="ok", timeout=600)
def _(d):
    import json
    t = rd(d, "studies/optimise-lords-cove.toml").replace("realisations = 2", "realisations = 1").replace("swarm_iterations = 6", "swarm_iterations = 2")
    wr(d, "studies/optimise-lords-cove.toml", t)
    def check(d, rc, err, so):
        if rc != 0: return None
        j = json.loads((d / "o/optimum.json").read_text())
        if j["optimum"].get("physics_checks_passed") is not True: return "optimum.physics_checks_passed is not true"
        if "physical checks" not in so: return "terminal does not say the checks passed"
        return None
    return dict(args=["optimise", "studies/optimise-lords-cove.toml", "--out", "o"], out="o", check=check)
