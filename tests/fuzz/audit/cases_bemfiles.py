"""Audit class B (issue 18, part 1 and 4; issue 22 part 1): values read from BEM and RAO
files against the documented ranges (docs/limits.md), NetCDF declared sizes, and the BEM
layouts users bring (tests/data/bem/make_wild.py). Each B case is a study on the Lord's Cove
BEM float (studies/lords-cove-bem.toml, one realisation) with one file changed; the
regression tests are in tests/bem.rs. Run the declared-size case on a binary without the
bound only under a memory cap (`prlimit --as=4000000000 python3 harness.py B`)."""
from harness import case, REPO
import shutil
from cases import rd, wr, study

WILD = REPO / "tests/data/bem"


def bem(d, drive_file, extra=""):
    """The BEM study on `drive_file` (relative to studies/), one realisation, constant radiation."""
    t = (rd(d, "studies/lords-cove-bem.toml").replace("data/bem/lords-cove-float.nc", drive_file)
         .replace("realisations = 8", "realisations = 1").replace('radiation = "memory"', 'radiation = "constant"'))
    if extra:
        t = t.replace('dof = "Heave"', 'dof = "Heave"\n' + extra)
    return study(d, t, "studies/bem.toml")


def wamit(d, stem="w", edit=None, mass=True):
    """The Lord's Cove WAMIT files copied to studies/data/bem/<stem>.*, `edit(ext, lines)`."""
    for ext in ("1", "3", "hst"):
        lines = rd(d, f"studies/data/bem/lords-cove-float.{ext}").splitlines()
        if edit:
            lines = edit(ext, lines)
        wr(d, f"studies/data/bem/{stem}.{ext}", "\n".join(lines) + "\n")
    return f"data/bem/{stem}.1", ("mass_kg = 140.0" if mass else "")


def scaled(ext_target, col, factor, cols=()):
    def edit(ext, lines):
        if ext != ext_target:
            return lines
        out = []
        for line in lines:
            c = line.split()
            for k in (col, *cols):
                c[k] = f"{float(c[k]) * factor:e}"
            out.append(" ".join(c))
        return out
    return edit


def wild(d, *names):
    for n in names:
        shutil.copy(WILD / n, d / "studies/data/bem" / n)


@case("B01-bem-excitation-1e12", "WAMIT .3 excitation x 1e12 (|X| ~ 1e12 N/m)", needles=("w.3", "excitation_force"))
def _(d):
    f, m = wamit(d, edit=scaled("3", 5, 1e12, cols=(3, 6)))
    return bem(d, f, m)


@case("B02-bem-added-mass-1e12", "WAMIT .1 added mass x 1e12", needles=("w.1", "added_mass"))
def _(d):
    f, m = wamit(d, edit=scaled("1", 3, 1e12))
    return bem(d, f, m)


@case("B03-bem-damping-1e300", "WAMIT .1 damping x 1e300", needles=("w.1", "radiation_damping"))
def _(d):
    def edit(ext, lines):
        if ext != "1":
            return lines
        return [" ".join(c[:4] + [f"{float(c[4]) * 1e300:e}"]) if len(c) == 5 else " ".join(c)
                for c in (line.split() for line in lines)]
    f, m = wamit(d, edit=edit)
    return bem(d, f, m)


@case("B04-bem-stiffness-1e12", "WAMIT .hst stiffness x 1e12", needles=("w.hst", "hydrostatic_stiffness"))
def _(d):
    f, m = wamit(d, edit=scaled("hst", 2, 1e12))
    return bem(d, f, m)


@case("B05-bem-inertia-1e12", "Capytaine inertia_matrix 1e12 kg (no drive.mass_kg)", needles=("inertia-1e12.nc", "inertia_matrix"))
def _(d):
    wild(d, "inertia-1e12.nc")
    return bem(d, "data/bem/inertia-1e12.nc")


@case("B06-bem-omega-1e6", "WAMIT period 1e-5 s (omega 6e5 rad/s) on one row", needles=("w.1", "omega"))
def _(d):
    def edit(ext, lines):
        row = {"1": 1, "3": 0}.get(ext)  # the shortest period's row (.1 starts with PER 0)
        if row is not None:
            c = lines[row].split(); c[0] = "1e-5"; lines[row] = " ".join(c)
        return lines
    f, m = wamit(d, edit=edit)
    return bem(d, f, m)


@case("B07-bem-declared-1e8", "9 kB NetCDF declaring 1e8 frequencies (7.8 GB if trusted)", needles=("declared-1e8.nc", "at most 10000"))
def _(d):
    wild(d, "declared-1e8.nc")
    return bem(d, "data/bem/declared-1e8.nc")


@case("B08-rao-freq-1e12", "RAO table freq_hz 1e12 on the last row", needles=("rao.csv", "freq_hz"))
def _(d):
    rows = "".join(f"{i * 0.01},2000.0,-0.1\n" for i in range(1, 200)) + "1e12,2000.0,-0.1\n"
    wr(d, "studies/rao.csv", "freq_hz,magnitude_n_m,phase_rad\n" + rows)
    t = rd(d, "studies/lords-cove-bem.toml").replace("realisations = 8", "realisations = 1")
    head, rest = t.split("[drive]", 1)
    _, tail = rest.split("[study]", 1)
    drive = '[drive]\nkind = "rao"\nfile = "rao.csv"\nmass_kg = 143.0\nstiffness_n_m = 2840.0\n\n'
    return study(d, head + drive + "[study]" + tail, "studies/bem.toml")


@case("B09-rao-phase-1e300", "RAO table phase_rad 1e300 on one row", needles=("rao.csv", "phase_rad"))
def _(d):
    rows = "".join(f"{i * 0.01},2000.0,{1e300 if i == 50 else -0.1}\n" for i in range(1, 201))
    wr(d, "studies/rao.csv", "freq_hz,magnitude_n_m,phase_rad\n" + rows)
    t = rd(d, "studies/lords-cove-bem.toml").replace("realisations = 8", "realisations = 1")
    head, rest = t.split("[drive]", 1)
    _, tail = rest.split("[study]", 1)
    drive = '[drive]\nkind = "rao"\nfile = "rao.csv"\nmass_kg = 143.0\nstiffness_n_m = 2840.0\n\n'
    return study(d, head + drive + "[study]" + tail, "studies/bem.toml")


@case("B10-wamit-header", "WAMIT files with header lines and ULEN 2 m in their .out (issue 22)", expect="ok")
def _(d):
    wild(d, "wamit-header.1", "wamit-header.3", "wamit-header.hst", "wamit-header.out")
    return bem(d, "data/bem/wamit-header.1", "mass_kg = 140.0")


@case("B11-two-body-no-body", "two-body Capytaine file without drive.body", needles=("two-body.nc", "drive.body"))
def _(d):
    wild(d, "two-body.nc")
    return bem(d, "data/bem/two-body.nc")


@case("B12-two-body-h5-body-2", "BEMIO .h5, two bodies, body = 2 (issue 22)", expect="ok")
def _(d):
    wild(d, "two-body.h5")
    return bem(d, "data/bem/two-body.h5", "body = 2\nmass_kg = 140.0")


@case("B13-nan-rows", "Capytaine file with NaN rows at its two lowest frequencies (issue 22): dropped, then the range no longer covers Tp 8 s",
      needles=("nan-rows.nc", "outside the frequency range 0.6000"))
def _(d):
    wild(d, "nan-rows.nc")
    return bem(d, "data/bem/nan-rows.nc")


@case("B14-negative-damping-tail", "WAMIT damping -0.2 % to -2 % of its peak at the 3 highest frequencies (issue 22)", expect="ok")
def _(d):
    wild(d, "negative-damping.1", "negative-damping.3", "negative-damping.hst")
    return bem(d, "data/bem/negative-damping.1", "mass_kg = 140.0")
