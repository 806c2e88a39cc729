"""The audit cases (see harness.py): I = the issue's reproducers, A = files, F = CLI flags,
O = optimiser keys, S = study and sea-state files, C = campaigns, M = merge."""
from harness import case
import os, pathlib, math

def rd(d, rel): return (d / rel).read_text()
def wr(d, rel, text):
    p = d / rel; p.parent.mkdir(parents=True, exist_ok=True)
    (p.write_bytes(text) if isinstance(text, bytes) else p.write_text(text)); return str(p)
def sim(d, text, name="bad.toml"):
    wr(d, name, text); return dict(args=["simulate", name, "--out", "o"], out="o")
def cos(d): return rd(d, "studies/nrc-force-cosine.toml")
def sine(d): return rd(d, "studies/nrc-flow-h3-t5.toml")
SMALL_SS = ('name = "three"\n[[sea_state]]\nname = "a"\nhours_per_year = 4000\nspectrum = "jonswap"\nhs_m = 1.0\ntp_s = 7.0\n'
            '[[sea_state]]\nname = "b"\nhours_per_year = 4766\nspectrum = "jonswap"\nhs_m = 1.5\ntp_s = 8.0\n')
def small(d):
    wr(d, "studies/ss.toml", SMALL_SS)
    t = rd(d, "studies/lords-cove.toml")
    return (t.replace('"../sea-states/lords-cove.toml"', '"ss.toml"').replace("realisations = 8", "realisations = 1")
             .replace("duration_s = 1200.0", "duration_s = 200.0")
             .replace("periods_s = [3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0, 11.0, 12.0, 14.0]", "periods_s = [5.0]")
             .replace("heights_m = [0.5, 1.0, 2.0]", "heights_m = [1.0]")
             .replace("sample_time_series_s = 300.0", "sample_time_series_s = 50.0").replace("plots = true", "plots = false"))
def study(d, text, name="studies/bad.toml", extra=()):
    wr(d, name, text); return dict(args=["study", name, "--out", "o", *extra], out="o")
def ss(d, text):  # a study on sea-state text
    wr(d, "studies/bad-ss.toml", text)
    return study(d, small(d).replace('"ss.toml"', '"bad-ss.toml"'))
CAMP_HEAD = ('name = "c"\n[pump]\npiston_mass_kg = 1.8303\npiston_diameter_m = 0.0635\nrod_diameter_m = 0.03\ncylinder_length_m = 0.43\n'
             'orifice_diameter_m = 0.0158\nlower_valve_height_m = 0.68\nupper_valve_height_m = 1.166\nhose_inner_diameter_m = 0.0159\n'
             '[fluid]\ndensity_kg_m3 = 1000.0\ntemperature_c = 17.0\n')
def run_toml(csv="runs/r.csv", period=3.0, stroke=0.24):
    return f'[[run]]\nname = "r"\ncsv = "{csv}"\nperiod_s = {period}\nstroke_m = {stroke}\ninlet_head_m = 0.3\noutlet_head_m = 0.64\n'
def sine_csv(bad=None, extra_cols=(), crlf=False, rows=1500):
    w = 2 * math.pi / 3
    lines = ["time_s,position_m,velocity_m_s,force_n" + "".join("," + h for h, _ in extra_cols)]
    for i in range(rows + 1):
        t = i * 0.01; x = 0.12 * math.sin(w * t)
        if bad and i + 2 == bad[0]: x = bad[1]
        lines.append(f"{t},{x},{0.12*w*math.cos(w*t)},{150*math.cos(w*t)}" + "".join(f",{v}" for _, v in extra_cols))
    return ("\r\n" if crlf else "\n").join(lines) + "\n"
def camp(d, csv_text, period=3.0, stroke=0.24, extra=(), head=CAMP_HEAD):
    wr(d, "camp/runs/r.csv", csv_text); wr(d, "camp/camp.toml", head + run_toml(period=period, stroke=stroke))
    return dict(args=["calibrate", "camp/camp.toml", "--out", "co", *extra], out="co")

# ---------------- the list ----------------
@case("I01-duration-1e308", "case drive.duration_s = 1e308 (was: capacity overflow panic)", needles=("bad.toml", "drive.duration_s"))
def _(d): return sim(d, cos(d).replace("duration_s = 120.0", "duration_s = 1e308"))
@case("I02-sample-ts-inf", "study outputs.sample_time_series_s = inf (was: index panic, half folder)", needles=("bad.toml", "outputs.sample_time_series_s"))
def _(d): return study(d, small(d).replace("sample_time_series_s = 50.0", "sample_time_series_s = inf"))
@case("I03-cycles-1e9", "case drive.cycles = 1e9", needles=("bad.toml", "drive.cycles"))
def _(d): return sim(d, sine(d).replace("cycles = 5", "cycles = 1e9"))
@case("I04-case-duration-1e9", "case drive.duration_s = 1e9", needles=("bad.toml", "drive.duration_s"))
def _(d): return sim(d, cos(d).replace("duration_s = 120.0", "duration_s = 1e9"))
@case("I05-study-duration-1e9", "study study.duration_s = 1e9", needles=("bad.toml", "study.duration_s"))
def _(d): return study(d, small(d).replace("duration_s = 200.0", "duration_s = 1e9"))
@case("I06-realisations-1e9", "study study.realisations = 1e9", needles=("bad.toml", "study.realisations"))
def _(d): return study(d, small(d).replace("realisations = 1", "realisations = 1000000000"))
@case("I07-case-dt-1e-9", "case solver.dt_s = 1e-9", needles=("bad.toml", "solver.dt_s"))
def _(d): return sim(d, cos(d) + "\n[solver]\ndt_s = 1e-9\n")
@case("I08-study-dt-1e-9", "study study.dt_s = 1e-9", needles=("bad.toml", "study."))
def _(d): return study(d, small(d).replace("dt_s = 0.05", "dt_s = 1e-9"))
@case("I09-force-gap-1e6", "force series with a 1e6 s gap", needles=("gap.toml", "drive.csv"))
def _(d):
    wr(d, "force.csv", "time_s,force_n\n0,0\n0.001,10\n1e6,10\n")
    t = cos(d).replace('kind = "force_cosine"\namplitude_n = 120.0\nperiod_s = 5.0\nduration_s = 120.0', 'kind = "force_series"\ncsv = "force.csv"')
    return sim(d, t, "gap.toml")
@case("I10-grid-100000", "optimise --grid 100000", needles=("--grid",))
def _(d): return dict(args=["optimise", "studies/optimise-lords-cove.toml", "--grid", "100000", "--out", "o"], out="o")
@case("I11-synth-rate-1e9", "synth-campaign --sample-rate-hz 1e9", needles=("--sample-rate-hz",))
def _(d): return dict(args=["synth-campaign", "--out", "o", "--sample-rate-hz", "1e9"], out="o")
@case("I12-amplitude-1e308", "case drive.amplitude_n = 1e308 (was: hang in plotting)", needles=("bad.toml", "drive.amplitude_n"))
def _(d): return sim(d, cos(d).replace("amplitude_n = 120.0", "amplitude_n = 1e308"))
@case("I13-coulomb-1e308", "case coulomb force_n = 1e308 (was: hang)", needles=("bad.toml", "effects.coulomb_friction.force_n"))
def _(d): return sim(d, cos(d).replace("[drive]", "[effects.coulomb_friction]\nenabled = true\nforce_n = 1e308\n\n[drive]"))
@case("I14-calib-pos-1e300", "calibrate, one position of 1e300 (was: SVD hang)", needles=("r.csv", "position_m", "line 40"))
def _(d): return camp(d, sine_csv(bad=(40, 1e300)))
@case("I15-amplitude-1e12", "case amplitude 1e12 (was: energy 417x off, exit 0)", needles=("bad.toml", "drive.amplitude_n"))
def _(d): return sim(d, cos(d).replace("amplitude_n = 120.0", "amplitude_n = 1e12"))
@case("I16-radius-1e308", "study float.radius_m = 1e308 (was: zero flow, exit 0)", needles=("bad.toml", "float.radius_m"))
def _(d): return study(d, small(d).replace("radius_m = 0.30", "radius_m = 1e308"))
@case("I17-hours-1e308", "sea state hours_per_year = 1e308 (was: probabilities 0)", needles=("bad-ss.toml", "hours_per_year"))
def _(d): return ss(d, SMALL_SS.replace("hours_per_year = 4766", "hours_per_year = 1e308"))
@case("I18-tp-0.01", "tp_s = 0.01 (was: no energy on grid, reported Hs 1 m)", needles=("bad-ss.toml", "tp_s"))
def _(d): return ss(d, SMALL_SS.replace("tp_s = 8.0", "tp_s = 0.01"))
@case("I19-tp-1e4", "tp_s = 1e4", needles=("bad-ss.toml", "tp_s"))
def _(d): return ss(d, SMALL_SS.replace("tp_s = 8.0", "tp_s = 1e4"))
@case("I20-rao-not-covering", "RAO table 0.5-1 Hz (was: zero force)", needles=("rao-study.toml", "drive.file"))
def _(d):
    wr(d, "studies/rao.csv", "freq_hz,magnitude_n_m,phase_rad\n0.5,1900.0,-0.4\n1.0,800.0,-0.9\n")
    t = small(d); head, rest = t.split("[float]", 1); _, tail = rest.split("[study]", 1)
    return study(d, head + '[drive]\nkind = "rao"\nfile = "rao.csv"\nmass_kg = 143.0\nstiffness_n_m = 2840.0\n\n[study]' + tail, "studies/rao-study.toml")
@case("I21-period-wrong", "campaign period_s 8 on a 3 s run (was: stroke 14 um fitted)", needles=("r.csv", "period"))
def _(d): return camp(d, sine_csv(), period=8.0)
@case("I22-pos-4.3e9-writepump", "one position 4.3e9 m, --write-pump (was: clamped pump written)", needles=("r.csv", "position_m"))
def _(d):
    s = camp(d, sine_csv(bad=(40, 4.3e9)), extra=("--write-pump", "pump.toml"))
    s["check"] = lambda d, rc, err, so: "pump written" if (d / "pump.toml").exists() else None
    return s
@case("I23-opt-float-radius", "optimise variables.float_radius_m (was: accepted and ignored)", needles=("opt.toml", "float_radius_m"))
def _(d):
    t = rd(d, "studies/optimise-lords-cove.toml") + "\n[optimise.variables.float_radius_m]\nmin = 0.2\nmax = 0.4\n"
    wr(d, "studies/opt.toml", t); return dict(args=["optimise", "studies/opt.toml", "--out", "o"], out="o")
@case("I24-repeated-effect", "synth-campaign --effect twice (was: last kept)", needles=("coulomb_friction",))
def _(d): return dict(args=["synth-campaign", "--out", "o", "--effect", "coulomb_friction:force_n=30", "--effect", "coulomb_friction:force_n=50"], out="o")
@case("I25-unknown-column", "run CSV unknown column flow_m3s", needles=("r.csv", "flow_m3s"))
def _(d): return camp(d, sine_csv(extra_cols=[("flow_m3s", 1e-4)]))
@case("I26-dup-column", "run CSV duplicated column", needles=("r.csv", "flow_m3_s"))
def _(d): return camp(d, sine_csv(extra_cols=[("flow_m3_s", 1e-4), ("flow_m3_s", 2e-4)]))
@case("I27-stale-rerun", "complete rerun into an old folder (plots on, then off): stale files", expect="ok", timeout=120)
def _(d):
    import subprocess, sys
    wr(d, "studies/p.toml", small(d).replace("plots = false", "plots = true"))
    subprocess.run([__import__("harness").BIN, "study", "studies/p.toml", "--out", "o"], cwd=d, capture_output=True)
    wr(d, "studies/np.toml", small(d))
    def check(d, rc, err, so):
        names = sorted(p.name for p in (d / "o").iterdir())
        return f"stale {names}" if any(n.endswith((".png", ".svg")) for n in names) else None
    return dict(args=["study", "studies/np.toml", "--out", "o"], out="o", check=check)
@case("I28-opt-out-first", "optimise --out under a file: checked before the run", needles=("afile/o",))
def _(d):
    wr(d, "afile", "x")
    return dict(args=["optimise", "studies/optimise-lords-cove.toml", "--out", "afile/o"], check=lambda d, rc, err, so: "computed first" if "excitation" in err + so else None)
@case("I29-readonly-out", "--out a read-only (chmod 555) folder with a manifest", needles=("ro",))
def _(d):
    import subprocess
    subprocess.run([__import__("harness").BIN, "simulate", "studies/nrc-flow-h3-t5.toml", "--out", "ro", "--no-plots"], cwd=d, capture_output=True)
    os.chmod(d / "ro", 0o555)
    return dict(args=["simulate", "studies/nrc-flow-h3-t5.toml", "--out", "ro"], check=lambda d, rc, err, so: "temp name" if ".tmp-" in err else None)

# ---------------- unreadable files, unwritable --out: run as nobody ----------------
def as_nobody(d, spec, locked):
    """`spec` run as nobody in `d` (world-writable, so `--out` can be made), with `locked`
    (paths relative to `d`) chmod 000. Checks first that nobody really cannot read them."""
    os.chmod(d, 0o777)
    for rel in locked: os.chmod(d / rel, 0o000)
    def check(d, rc, err, so):
        import subprocess
        from harness import UNPRIVILEGED
        for rel in locked:
            probe = subprocess.run([*UNPRIVILEGED, "test", "-r", str(d / rel)], capture_output=True)
            if probe.returncode == 0: return f"NOT LOCKED: nobody can read {rel}"
        return None
    return dict(spec, unprivileged=True, check=check)
@case("P01-case-unreadable", "case file chmod 000, run as nobody", needles=("bad.toml", "ermission denied"))
def _(d): return as_nobody(d, sim(d, sine(d)), ["bad.toml"])
@case("P02-study-unreadable", "study file chmod 000, run as nobody", needles=("bad.toml", "ermission denied"))
def _(d): return as_nobody(d, study(d, small(d)), ["studies/bad.toml"])
@case("P03-sea-state-unreadable", "sea-state file chmod 000, run as nobody", needles=("ss.toml", "ermission denied"))
def _(d): return as_nobody(d, study(d, small(d)), ["studies/ss.toml"])
@case("P04-campaign-unreadable", "campaign file chmod 000, run as nobody", needles=("camp.toml", "ermission denied"))
def _(d): return as_nobody(d, camp(d, sine_csv()), ["camp/camp.toml"])
@case("P05-run-csv-unreadable", "run CSV chmod 000, run as nobody", needles=("r.csv", "ermission denied"))
def _(d): return as_nobody(d, camp(d, sine_csv()), ["camp/runs/r.csv"])
@case("P06-force-series-unreadable", "force series CSV chmod 000, run as nobody", needles=("force.csv", "ermission denied"))
def _(d):
    wr(d, "force.csv", "time_s,force_n\n0,0\n1,10\n2,0\n3,-10\n4,0\n")
    t = cos(d).replace('kind = "force_cosine"\namplitude_n = 120.0\nperiod_s = 5.0\nduration_s = 120.0', 'kind = "force_series"\ncsv = "force.csv"')
    return as_nobody(d, sim(d, t, "series.toml"), ["force.csv"])
@case("P07-spectrum-csv-unreadable", "measured spectrum CSV chmod 000, run as nobody", needles=("spec.csv", "ermission denied"))
def _(d):
    rows = "".join(f"{0.02 * i:.2f},{0.5 if 4 <= i <= 20 else 0.01}\n" for i in range(1, 60))
    wr(d, "studies/spec.csv", "freq_hz,density_m2_hz\n" + rows)
    spec = ss(d, 'name = "m"\n[[sea_state]]\nname = "m"\nhours_per_year = 8766\nspectrum = "csv"\nfile = "spec.csv"\n')
    return as_nobody(d, spec, ["studies/spec.csv"])
@case("P08-out-unwritable", "--out an empty folder of root's (755), run as nobody", needles=("locked",))
def _(d):
    (d / "locked").mkdir(); spec = sim(d, sine(d)); spec["args"][-1] = "locked"
    return as_nobody(d, spec, [])
@case("P09-out-parent-unwritable", "--out inside a folder of root's (755), run as nobody", needles=("sub",))
def _(d):
    (d / "sub").mkdir(); spec = sim(d, sine(d)); spec["args"][-1] = "sub/o"
    return as_nobody(d, spec, [])

# ---------------- my own ----------------
@case("A01-empty-case", "empty case file", needles=("bad.toml",))
def _(d): return sim(d, "")
@case("A02-case-is-dir", "case path is a folder", needles=("adir",))
def _(d): (d / "adir").mkdir(); return dict(args=["simulate", "adir", "--out", "o"], out="o")
@case("A03-case-missing", "case file does not exist", needles=("nope.toml",))
def _(d): return dict(args=["simulate", "nope.toml", "--out", "o"], out="o")
@case("A04-case-nul", "NUL bytes in a case file", needles=("bad.toml",))
def _(d): return sim(d, cos(d).replace("period_s = 5.0", "period_s = 5.0\x00\x00").encode())
@case("A05-case-latin1", "non-UTF-8 byte in a case file", needles=("bad.toml",))
def _(d): return sim(d, cos(d).encode().replace(b'description = "NRC', b'description = "\xe9NRC'))
@case("A06-case-crlf", "CRLF case file (should run)", expect="ok")
def _(d): return sim(d, cos(d).replace("\n", "\r\n"))
@case("A07-case-bom", "UTF-8 BOM at the start of a case file", expect="any")
def _(d): return sim(d, "\ufeff" + cos(d))
@case("A08-case-truncated", "case truncated mid-key", needles=("bad.toml",))
def _(d): t = cos(d); return sim(d, t[: t.index("period_s = 5.0") + 10])
@case("A09-case-unknown-key", "unknown key amplitude_N", needles=("bad.toml", "amplitude_N"))
def _(d): return sim(d, cos(d).replace("amplitude_n = 120.0", "amplitude_n = 120.0\namplitude_N = 3"))
@case("A10-case-dup-key", "duplicated TOML key", needles=("bad.toml", "period_s"))
def _(d): return sim(d, cos(d).replace("period_s = 5.0", "period_s = 5.0\nperiod_s = 6.0"))
@case("A11-case-string-num", "piston_mass_kg = \"1.8\"", needles=("bad.toml", "piston_mass_kg"))
def _(d): return sim(d, cos(d).replace("piston_mass_kg = 1.8303", 'piston_mass_kg = "1.8"'))
@case("A12-case-1e400", "period_s = 1e400 (overflows f64 to inf)", needles=("bad.toml", "period_s"))
def _(d): return sim(d, cos(d).replace("period_s = 5.0", "period_s = 1e400"))
@case("A13-case-neg-zero", "piston_diameter_m = -0.0", needles=("bad.toml", "piston_diameter_m"))
def _(d): return sim(d, cos(d).replace("piston_diameter_m = 0.0635", "piston_diameter_m = -0.0"))
@case("A14-case-huge-int", "cycles = 99999999999999999999 (integer overflow)", needles=("bad.toml", "cycles"))
def _(d): return sim(d, sine(d).replace("cycles = 5", "cycles = 99999999999999999999"))
@case("A15-pos-series-empty", "position_series CSV header only", needles=("m.csv",))
def _(d):
    wr(d, "m.csv", "time_s,position_m\n")
    return sim(d, sine(d).replace('kind = "sinusoid"\nstroke_m = 0.24\nperiod_s = 5\ncycles = 5', 'kind = "position_series"\ncsv = "m.csv"'))
@case("A16-pos-series-nan", "position_series with NaN and 1e308 rows", needles=("m.csv",))
def _(d):
    wr(d, "m.csv", "time_s,position_m\n0,0\n0.01,NaN\n0.02,1e308\n")
    return sim(d, sine(d).replace('kind = "sinusoid"\nstroke_m = 0.24\nperiod_s = 5\ncycles = 5', 'kind = "position_series"\ncsv = "m.csv"'))
@case("A17-pos-series-huge-pos", "position_series positions of 1e300 (finite)", needles=("m.csv",))
def _(d):
    rows = "".join(f"{i*0.01},{1e300 if i==50 else 0.1*math.sin(i*0.01)}\n" for i in range(1000))
    wr(d, "m.csv", "time_s,position_m\n" + rows)
    return sim(d, sine(d).replace('kind = "sinusoid"\nstroke_m = 0.24\nperiod_s = 5\ncycles = 5', 'kind = "position_series"\ncsv = "m.csv"'))
@case("A18-force-series-dir", "force_series csv is a folder", needles=("fdir",))
def _(d):
    (d / "fdir").mkdir()
    return sim(d, cos(d).replace('kind = "force_cosine"\namplitude_n = 120.0\nperiod_s = 5.0\nduration_s = 120.0', 'kind = "force_series"\ncsv = "fdir"'))
@case("A19-force-series-crlf-unsorted", "force series time going backwards", needles=("f.csv",))
def _(d):
    wr(d, "f.csv", "time_s,force_n\r\n0,0\r\n1,10\r\n0.5,10\r\n2,0\r\n")
    return sim(d, cos(d).replace('kind = "force_cosine"\namplitude_n = 120.0\nperiod_s = 5.0\nduration_s = 120.0', 'kind = "force_series"\ncsv = "f.csv"'))
@case("A20-ss-empty", "empty sea-state file", needles=("bad-ss.toml",))
def _(d): return ss(d, "")
@case("A21-ss-is-dir", "study.sea_states is a folder", needles=("bad.toml", "sea_states"))
def _(d): (d / "studies/ssdir").mkdir(); return study(d, small(d).replace('"ss.toml"', '"ssdir"'))
@case("A22-ss-no-states", "sea-state file with a name and no states", needles=("bad-ss.toml",))
def _(d): return ss(d, 'name = "x"\n')
@case("A23-ss-hs-nan", "hs_m = nan", needles=("bad-ss.toml", "hs_m"))
def _(d): return ss(d, SMALL_SS.replace("hs_m = 1.5", "hs_m = nan"))
@case("A24-ss-both-weights", "hours_per_year and probability both given", needles=("bad-ss.toml",))
def _(d): return ss(d, SMALL_SS.replace("hours_per_year = 4766", "hours_per_year = 4766\nprobability = 0.5"))
@case("A25-ss-all-zero-hours", "all hours_per_year = 0", needles=("bad-ss.toml", "hours_per_year"))
def _(d): return ss(d, SMALL_SS.replace("hours_per_year = 4000", "hours_per_year = 0").replace("hours_per_year = 4766", "hours_per_year = 0"))
@case("A26-ndbc-truncated", "NDBC file cut mid-line", needles=("cut.txt",))
def _(d):
    t = rd(d, "sea-states/data/mhkit_ndbc_swden_2018-01.txt"); lines = t.splitlines()
    wr(d, "sea-states/data/cut.txt", "\n".join(lines[:3]) + "\n" + lines[3][:60])
    s = rd(d, "sea-states/ndbc-jan-2018.toml").replace("mhkit_ndbc_swden_2018-01.txt", "cut.txt").replace('record = "2018-01-01 00:40"', 'record = "2018-01-01 02:40"')
    wr(d, "sea-states/x.toml", s)
    return study(d, rd(d, "studies/ndbc-jan-2018.toml").replace("ndbc-jan-2018.toml", "x.toml").replace("realisations = 8", "realisations = 1").replace("duration_s = 1200.0", "duration_s = 400.0"))
@case("A27-ndbc-garbage", "NDBC file of random bytes", needles=("junk.txt",))
def _(d):
    wr(d, "sea-states/data/junk.txt", os.urandom(4000))
    wr(d, "sea-states/x.toml", rd(d, "sea-states/ndbc-jan-2018.toml").replace("mhkit_ndbc_swden_2018-01.txt", "junk.txt"))
    return study(d, rd(d, "studies/ndbc-jan-2018.toml").replace("ndbc-jan-2018.toml", "x.toml"))
@case("A28-ndbc-huge-density", "NDBC density 1e300 in a record", needles=("x.txt",))
def _(d):
    t = rd(d, "sea-states/data/mhkit_ndbc_swden_2018-01.txt"); lines = t.splitlines()
    lines[1] = lines[1].replace("1.10", "1e300", 1)
    wr(d, "sea-states/data/x.txt", "\n".join(lines) + "\n")
    wr(d, "sea-states/x.toml", rd(d, "sea-states/ndbc-jan-2018.toml").replace("mhkit_ndbc_swden_2018-01.txt", "x.txt"))
    return study(d, rd(d, "studies/ndbc-jan-2018.toml").replace("ndbc-jan-2018.toml", "x.toml").replace("realisations = 8", "realisations = 1").replace("duration_s = 1200.0", "duration_s = 400.0"))
@case("A29-ndbc-gzip-bomb", "NDBC .txt.gz that inflates to 2 GB", needles=("bomb",), timeout=60)
def _(d):
    import zlib, gzip
    co = zlib.compressobj(9, zlib.DEFLATED, 31); chunk = b"0" * (1 << 20); parts = [co.compress(chunk) for _ in range(2048)]; parts.append(co.flush())
    wr(d, "sea-states/data/bomb.txt.gz", b"".join(parts))
    wr(d, "sea-states/x.toml", rd(d, "sea-states/ndbc-jan-2018-records.toml").replace("mhkit_ndbc_swden_2018-01.txt", "bomb.txt.gz"))
    return study(d, rd(d, "studies/ndbc-jan-2018-records.toml").replace("ndbc-jan-2018-records.toml", "x.toml"))
@case("A30-spec-csv-bad", "spectrum CSV: non-increasing freq", needles=("s.csv",))
def _(d):
    wr(d, "studies/s.csv", "freq_hz,density_m2_hz\n0.1,0.5\n0.1,0.6\n0.2,0.1\n")
    return ss(d, 'name = "x"\n[[sea_state]]\nname = "m"\nhours_per_year = 8766\nspectrum = "csv"\nfile = "s.csv"\n')
@case("A31-spec-csv-huge-freq", "spectrum CSV with freq 1e308", needles=("s.csv",))
def _(d):
    wr(d, "studies/s.csv", "freq_hz,density_m2_hz\n0.1,0.5\n0.2,0.6\n1e308,0.1\n")
    return ss(d, 'name = "x"\n[[sea_state]]\nname = "m"\nhours_per_year = 8766\nspectrum = "csv"\nfile = "s.csv"\n')
@case("A32-spec-csv-huge-density", "spectrum CSV density 1e200 (Hs 1e100 m)", needles=("s.csv",))
def _(d):
    wr(d, "studies/s.csv", "freq_hz,density_m2_hz\n0.05,0\n0.1,1e200\n0.15,0.6\n0.2,0.1\n0.3,0\n")
    return ss(d, 'name = "x"\n[[sea_state]]\nname = "m"\nhours_per_year = 8766\nspectrum = "csv"\nfile = "s.csv"\n')
@case("A33-spec-csv-empty", "spectrum CSV empty file", needles=("s.csv",))
def _(d):
    wr(d, "studies/s.csv", "")
    return ss(d, 'name = "x"\n[[sea_state]]\nname = "m"\nhours_per_year = 8766\nspectrum = "csv"\nfile = "s.csv"\n')
@case("A34-rao-nan", "RAO table with NaN phase and unsorted freq", needles=("rao.csv",))
def _(d):
    wr(d, "studies/rao.csv", "freq_hz,magnitude_n_m,phase_rad\n0.02,1900.0,nan\n1.0,800.0,-0.9\n0.5,800,0\n")
    t = small(d); head, rest = t.split("[float]", 1); _, tail = rest.split("[study]", 1)
    return study(d, head + '[drive]\nkind = "rao"\nfile = "rao.csv"\nmass_kg = 143.0\nstiffness_n_m = 2840.0\n\n[study]' + tail)
@case("A35-rao-huge-mag", "RAO magnitude 1e300 N/m", needles=("rao.csv",))
def _(d):
    wr(d, "studies/rao.csv", "freq_hz,magnitude_n_m,phase_rad\n0.01,1e300,0\n2.0,1e300,0\n")
    t = small(d); head, rest = t.split("[float]", 1); _, tail = rest.split("[study]", 1)
    return study(d, head + '[drive]\nkind = "rao"\nfile = "rao.csv"\nmass_kg = 143.0\nstiffness_n_m = 2840.0\n\n[study]' + tail)
@case("A36-bem-truncated-nc", "BEM NetCDF truncated to half", needles=("lords-cove-float.nc",))
def _(d):
    p = d / "studies/data/bem/lords-cove-float.nc"; b = p.read_bytes(); p.write_bytes(b[: len(b) // 2])
    return study(d, rd(d, "studies/lords-cove-bem.toml").replace("realisations = 8", "realisations = 1"))
@case("A37-bem-garbage-nc", "BEM NetCDF of random bytes with HDF5 magic", needles=("lords-cove-float.nc",))
def _(d):
    p = d / "studies/data/bem/lords-cove-float.nc"; p.write_bytes(b"\x89HDF\r\n\x1a\n" + os.urandom(30000))
    return study(d, rd(d, "studies/lords-cove-bem.toml"))
@case("A38-study-name-escape", "study name = \"../../escape\" with no --out", expect="any")
def _(d):
    wr(d, "studies/esc.toml", small(d).replace('name = "lords-cove"', 'name = "../../escape"'))
    def check(d, rc, err, so):
        return "wrote outside out/" if (d.parent / "escape").exists() or (d / "escape").exists() else None
    return dict(args=["study", "studies/esc.toml"], check=check)
@case("A39-study-name-empty", "study name = \"\" with no --out", expect="any")
def _(d):
    wr(d, "studies/e.toml", small(d).replace('name = "lords-cove"', 'name = ""'))
    def check(d, rc, err, so):
        if rc == 0 and (d / "out").exists() and (d / "out" / ".wavepump-manifest.json").exists(): return "wrote into out/ itself"
    return dict(args=["study", "studies/e.toml"], check=check)
@case("A40-campaign-csv-empty", "run CSV empty file", needles=("r.csv",))
def _(d): return camp(d, "")
@case("A41-campaign-csv-dir", "run CSV path is a folder", needles=("r.csv",))
def _(d):
    wr(d, "camp/camp.toml", CAMP_HEAD + run_toml()); (d / "camp/runs/r.csv").mkdir(parents=True)
    return dict(args=["calibrate", "camp/camp.toml", "--out", "co"], out="co")
@case("A42-campaign-csv-crlf", "run CSV with CRLF line ends (should run)", expect="ok", timeout=120)
def _(d): return camp(d, sine_csv(crlf=True))
@case("A43-campaign-no-runs", "campaign with no [[run]]", needles=("camp.toml",))
def _(d): wr(d, "camp/camp.toml", CAMP_HEAD); return dict(args=["calibrate", "camp/camp.toml", "--out", "co"], out="co")
@case("A44-campaign-dup-run", "two runs with the same name", needles=("camp.toml",))
def _(d):
    wr(d, "camp/runs/r.csv", sine_csv()); wr(d, "camp/camp.toml", CAMP_HEAD + run_toml() + run_toml())
    return dict(args=["calibrate", "camp/camp.toml", "--out", "co"], out="co")
@case("A45-campaign-garbled-csv", "run CSV of random bytes", needles=("r.csv",))
def _(d): return camp(d, os.urandom(5000))
@case("A46-campaign-force-1e300", "run CSV force_n 1e300 on one line", needles=("r.csv", "force_n"))
def _(d):
    t = sine_csv().splitlines(); parts = t[50].split(","); parts[3] = "1e300"; t[50] = ",".join(parts)
    return camp(d, "\n".join(t) + "\n")
@case("A47-write-pump-dir", "--write-pump to a folder", needles=("pdir", "is a folder"))
def _(d):
    (d / "pdir").mkdir(); return camp(d, sine_csv(), extra=("--write-pump", "pdir"))
@case("A48-write-pump-missing-dir", "--write-pump into a missing folder", expect="any", timeout=120)
def _(d): return camp(d, sine_csv(), extra=("--write-pump", "no/such/pump.toml"))

# ---------------- CLI flags ----------------
def flag_case(cid, args, needles, expect="refuse", timeout=30):
    # A negative value goes as --flag=-1 (clap reads a bare -1 as a flag).
    joined = []
    for a in args:
        if a.startswith("-") and a[1:2].isdigit() and joined and joined[-1].startswith("--"):
            joined[-1] += "=" + a
        else:
            joined.append(a)
    @case(cid, "wavepump " + " ".join(joined), expect=expect, needles=needles, timeout=timeout)
    def _(d): return dict(args=joined, out="o")
for i, v in enumerate(["1e9", "0", "-1", "nan", "inf", "1e308", "0.5"]):
    flag_case(f"F01-{i}-cycles-{v}", ["synth-campaign", "--out", "o", "--cycles", v], ("--cycles",))
for i, v in enumerate(["0", "-5", "nan", "inf", "1e308", "1e-300"]):
    flag_case(f"F02-{i}-rate-{v}", ["synth-campaign", "--out", "o", "--sample-rate-hz", v], ("--sample-rate-hz",))
flag_case("F03-seed-huge", ["synth-campaign", "--out", "o", "--seed", "1e30"], ("--seed",))
flag_case("F04-seed-neg", ["synth-campaign", "--out", "o", "--seed", "-1"], ("--seed",))
flag_case("F05-effect-noname", ["synth-campaign", "--out", "o", "--effect", "force_n=3"], ("--effect",))
flag_case("F06-effect-unknown", ["synth-campaign", "--out", "o", "--effect", "warp_drive:k=1"], ("warp_drive",))
flag_case("F07-effect-inf", ["synth-campaign", "--out", "o", "--effect", "coulomb_friction:force_n=inf"], ("force_n",))
flag_case("F08-effect-1e308", ["synth-campaign", "--out", "o", "--effect", "coulomb_friction:force_n=1e308"], ("force_n",))
flag_case("F09-effect-badkey", ["synth-campaign", "--out", "o", "--effect", "coulomb_friction:forse_n=3"], ("forse_n",))
flag_case("F10-effect-dupkey", ["synth-campaign", "--out", "o", "--effect", "coulomb_friction:force_n=3,force_n=4"], ("force_n",))
flag_case("F11-effect-cav-1e308", ["synth-campaign", "--out", "o", "--effect", "fluid_inertia:inlet_hose_length_m=1e308"], ("inlet_hose_length_m",))
flag_case("F12-noise-bad", ["synth-campaign", "--out", "o", "--noise", "loud"], ("--noise",))
flag_case("F13-matrix-bad", ["synth-campaign", "--out", "o", "--matrix", "report99"], ("--matrix",))
flag_case("F14-synth-no-out", ["synth-campaign"], ("--out",))
for i, v in enumerate(["1e9", "0", "-1", "nan", "1e308", "100000"]):
    flag_case(f"F15-{i}-years-{v}", ["synth-hindcast", "--out", "h.csv", "--years", v], ("--years",))
for i, v in enumerate(["1e9", "-1e9", "nan", "99999999999"]):
    flag_case(f"F16-{i}-start-year-{v}", ["synth-hindcast", "--out", "h.csv", "--years", "1", "--start-year", v], ("--start-year",))
for i, v in enumerate(["1e308", "0", "-1", "nan", "inf", "1e-300"]):
    flag_case(f"F17-{i}-hs-median-{v}", ["synth-hindcast", "--out", "h.csv", "--years", "1", "--hs-median-m", v], ("--hs-median-m",))
for i, v in enumerate(["1e308", "-1", "nan", "inf"]):
    flag_case(f"F18-{i}-seasonal-{v}", ["synth-hindcast", "--out", "h.csv", "--years", "1", "--seasonal-amplitude", v], ("--seasonal-amplitude",))
for i, v in enumerate(["1e308", "-1", "nan", "inf", "0"]):
    flag_case(f"F19-{i}-sigma-{v}", ["synth-hindcast", "--out", "h.csv", "--years", "1", "--sigma", v], ("--sigma",), expect="any" if v == "0" else "refuse")
for i, v in enumerate(["1e308", "0", "-1", "nan", "inf", "1e-300"]):
    flag_case(f"F20-{i}-persist-{v}", ["synth-hindcast", "--out", "h.csv", "--years", "1", "--persistence-h", v], ("--persistence-h",), expect="any" if v == "1e-300" else "refuse")
flag_case("F21-seed-hindcast-huge", ["synth-hindcast", "--out", "h.csv", "--seed", "1e30"], ("--seed",))
for i, v in enumerate(["0", "2", "-1", "nan", "1e308", "101"]):
    flag_case(f"F22-{i}-grid-{v}", ["optimise", "studies/optimise-lords-cove.toml", "--out", "o", "--grid", v], ("--grid",))
flag_case("F23-solver-bad", ["optimise", "studies/optimise-lords-cove.toml", "--solver", "newton"], ("--solver",))
flag_case("F24-optimise-plain-study", ["optimise", "studies/lords-cove.toml", "--out", "o"], ("lords-cove.toml", "optimise"))
for i, v in enumerate(["5/3", "0/0", "1e20/2", "-1/2", "3", "a/b", "0/99999999999999999999", "0/1000000000"]):
    flag_case(f"F25-{i}-shard-{v}", ["study", "studies/lords-cove.toml", "--shard", v, "--out", "sh"], ("--shard",), timeout=30)
flag_case("F26-shard-auto-noenv", ["study", "studies/lords-cove.toml", "--shard", "auto", "--out", "sh"], ("auto",))
flag_case("F27-shard-count-0", ["study", "studies/lords-cove.toml", "--shard", "auto", "--shard-count", "0", "--out", "sh"], ("shard",))
flag_case("F28-shard-count-huge", ["study", "studies/lords-cove.toml", "--shard", "auto", "--shard-count", "1e30", "--out", "sh"], ("--shard-count",))
flag_case("F29-merge-nodir", ["merge", "o", "nope"], ("nope",))
flag_case("F30-merge-empty", ["merge", "o", "studies"], ("studies",))
flag_case("F31-merge-no-args", ["merge"], ("OUT",))
flag_case("F32-unknown-sub", ["simulatee", "x"], ("simulatee",))
flag_case("F33-unknown-flag", ["simulate", "studies/nrc-flow-h3-t5.toml", "--outt", "o"], ("--outt",))
flag_case("F34-out-empty-string", ["simulate", "studies/nrc-flow-h3-t5.toml", "--out", ""], ("--out",))
flag_case("F35-out-dot", ["simulate", "studies/nrc-flow-h3-t5.toml", "--out", "."], ("out",))
flag_case("F36-out-slash", ["simulate", "studies/nrc-flow-h3-t5.toml", "--out", "/"], ("/",))
@case("F37-out-unicode", "--out with Unicode and spaces (should run)", expect="ok")
def _(d): return dict(args=["simulate", "studies/nrc-flow-h3-t5.toml", "--out", "résultats é/ø ☃", "--no-plots"], out="résultats é/ø ☃")
@case("F38-shard-env-huge", "--shard auto with SLURM_ARRAY_TASK_ID=1e30", needles=("SLURM",))
def _(d): return dict(args=["study", "studies/lords-cove.toml", "--shard", "auto", "--out", "sh"], env={"SLURM_ARRAY_TASK_ID": "99999999999999999999", "SLURM_ARRAY_TASK_COUNT": "4"})
@case("F39-shard-env-count-huge", "--shard auto with SLURM_ARRAY_TASK_COUNT=1e12", needles=("--shard auto", "limit"))
def _(d): return dict(args=["study", "studies/lords-cove.toml", "--shard", "auto", "--out", "sh"], env={"SLURM_ARRAY_TASK_ID": "0", "SLURM_ARRAY_TASK_COUNT": "1000000000000"})
@case("F40-aws-env-huge", "--shard auto with AWS_BATCH_JOB_ARRAY_INDEX huge", needles=("AWS",))
def _(d): return dict(args=["study", "studies/lords-cove.toml", "--shard", "auto", "--shard-count", "4", "--out", "sh"], env={"AWS_BATCH_JOB_ARRAY_INDEX": "99999999999999999999"})

# ---------------- second round ----------------
def opt(d, edit, name="studies/opt.toml", extra=()):
    t = edit(rd(d, "studies/optimise-lords-cove.toml").replace("realisations = 2", "realisations = 1").replace("duration_s = 300.0", "duration_s = 150.0").replace("sample_time_series_s = 300.0", "sample_time_series_s = 100.0"))
    wr(d, name, t); return dict(args=["optimise", name, "--out", "o", "--no-plots", *extra], out="o")
def opt_case(cid, desc, edit, needles, expect="refuse", timeout=60):
    @case(cid, desc, expect=expect, needles=needles, timeout=timeout)
    def _(d): return opt(d, edit)
opt_case("O01-sea-state-index-99", "optimise flow sea_states = [99]", lambda t: t.replace("sea_states = [7, 8, 13]", "sea_states = [99]"), ("opt.toml", "sea_states"))
opt_case("O02-particles-1e9", "optimise solver particles = 1000000000", lambda t: t.replace("particles = 8", "particles = 1000000000"), ("opt.toml", "particles"))
opt_case("O03-iterations-1e12", "optimise solver max_iterations = 1e12", lambda t: t.replace("max_iterations = 15", "max_iterations = 1000000000000"), ("opt.toml", "max_iterations"))
opt_case("O04-swarm-iter-1e9", "optimise swarm_iterations = 1e9", lambda t: t.replace("swarm_iterations = 6", "swarm_iterations = 1000000000"), ("opt.toml", "swarm_iterations"))
opt_case("O05-polish-1e9", "optimise polish_iterations = 1e9", lambda t: t.replace("polish_iterations = 40", "polish_iterations = 1000000000"), ("opt.toml", "polish_iterations"))
opt_case("O06-check-factor-1e9", "optimise check_realisation_factor = 1e9", lambda t: t.replace('objective = "minimise_swept_volume"', 'objective = "minimise_swept_volume"\ncheck_realisation_factor = 1000000000'), ("opt.toml", "check_realisation_factor"))
opt_case("O07-check-seed-offset-max", "optimise check_seed_offset = u64 max (seed overflow)", lambda t: t.replace("seed = 20260101", "seed = 18446744073709551615").replace('objective = "minimise_swept_volume"', 'objective = "minimise_swept_volume"\ncheck_seed_offset = 18446744073709551615'), ("opt.toml",), expect="any", timeout=200)
opt_case("O08-var-min-gt-max", "optimise variable min > max", lambda t: t.replace("min = 0.035\nmax = 0.10", "min = 0.10\nmax = 0.035"), ("opt.toml", "piston_diameter_m"))
opt_case("O09-var-1e308", "optimise variable max = 1e308", lambda t: t.replace("max = 0.10", "max = 1e308"), ("opt.toml", "piston_diameter_m"))
opt_case("O10-q-min-1e308", "optimise flow q_min_m3_s = 1e308", lambda t: t.replace("q_min_m3_s = 0.0002", "q_min_m3_s = 1e308"), ("opt.toml", "q_min_m3_s"))
opt_case("O11-fd-step-0", "optimise fd_step = 0", lambda t: t.replace("seed = 1\n", "seed = 1\nfd_step = 0.0\n"), ("opt.toml", "fd_step"))
opt_case("O12-tolerance-nan", "optimise tolerance = nan", lambda t: t.replace("seed = 1\n", "seed = 1\ntolerance = nan\n"), ("opt.toml", "tolerance"))
opt_case("O13-force-max-n-neg", "optimise force max_n = -1", lambda t: t.replace("max_n = 15000.0", "max_n = -1.0"), ("opt.toml", "max_n"))
opt_case("O14-percentile-200", "optimise force percentile = 200", lambda t: t.replace("percentile = 90", "percentile = 200"), ("opt.toml", "percentile"))
opt_case("O15-buckling-young-inf", "optimise buckling youngs_modulus_pa = inf", lambda t: t.replace("youngs_modulus_pa = 200e9", "youngs_modulus_pa = inf"), ("opt.toml", "youngs_modulus_pa"))
opt_case("O16-margin-1e308", "optimise cavitation margin_pa = 1e308", lambda t: t.replace("margin_pa = ", "margin_pa = 1e308 #"), ("opt.toml", "margin_pa"))
opt_case("O17-impacts-nan", "optimise stroke max_impacts_per_hour = nan", lambda t: t + "\n[optimise.constraints.stroke]\nmax_impacts_per_hour = nan\n", ("opt.toml", "max_impacts_per_hour"))
opt_case("O18-objective-percentile", "optimise objective_percentile = -5", lambda t: t.replace('objective = "minimise_swept_volume"', 'objective = "minimise_peak_force"\nobjective_percentile = -5'), ("opt.toml", "objective_percentile"))
@case("S01-iec-bin-tiny", "study iec.hm0_bin_m = 1e-300 (bins overflow)", needles=("bad.toml", "iec.hm0_bin_m"))
def _(d): return study(d, small(d) + "\n[iec]\nhm0_bin_m = 1e-300\n")
@case("S02-regular-period-tiny", "regular.periods_s = [1e-9]", needles=("bad.toml", "regular.periods_s"))
def _(d): return study(d, small(d).replace("periods_s = [5.0]", "periods_s = [1e-9]"))
@case("S03-regular-height-1e308", "regular.heights_m = [1e308]", needles=("bad.toml", "regular.heights_m"))
def _(d): return study(d, small(d).replace("heights_m = [1.0]", "heights_m = [1e308]"))
@case("S04-regular-many", "1e5 regular periods (ran ~45 s; limit 1000)", needles=("bad.toml", "regular.periods_s"), timeout=60)
def _(d): return study(d, small(d).replace("periods_s = [5.0]", "periods_s = [" + ",".join(str(3 + i * 1e-4) for i in range(100000)) + "]"))
@case("S05-many-sea-states", "100000 sea states x 1 realisation (refused after ~12 s of loading)", needles=("bad-ss.toml", "sea_state"), timeout=120)
def _(d):
    body = "".join(f'[[sea_state]]\nname = "s{i}"\nhours_per_year = 0.08\nspectrum = "jonswap"\nhs_m = 1.0\ntp_s = 7.0\n' for i in range(100000))
    return ss(d, 'name = "many"\n' + body)
@case("S06-hindcast-hs-1e200", "hindcast CSV hs_m = 1e200", needles=("h.csv", "hs_m"))
def _(d):
    wr(d, "studies/h.csv", "time,hs_m,tp_s\n2030-01-01T00:00:00Z,1.0,7.0\n2030-01-01T01:00:00Z,1e200,7.0\n")
    wr(d, "studies/rec.toml", 'name = "r"\n[[records]]\nkind = "csv"\nfiles = ["h.csv"]\n')
    return study(d, small(d).replace('"ss.toml"', '"rec.toml"'))
@case("S07-hindcast-tp-1e4", "hindcast CSV tp_s = 1e4", needles=("h.csv", "tp_s"))
def _(d):
    wr(d, "studies/h.csv", "time,hs_m,tp_s\n2030-01-01T00:00:00Z,1.0,7.0\n2030-01-01T01:00:00Z,1.0,1e4\n")
    wr(d, "studies/rec.toml", 'name = "r"\n[[records]]\nkind = "csv"\nfiles = ["h.csv"]\n')
    return study(d, small(d).replace('"ss.toml"', '"rec.toml"'))
@case("S08-hindcast-tp-0.01", "hindcast CSV tp_s = 0.01 (energy off the grid)", needles=("h.csv", "tp_s"))
def _(d):
    wr(d, "studies/h.csv", "time,hs_m,tp_s\n2030-01-01T00:00:00Z,1.0,7.0\n2030-01-01T01:00:00Z,1.0,0.01\n")
    wr(d, "studies/rec.toml", 'name = "r"\n[[records]]\nkind = "csv"\nfiles = ["h.csv"]\n')
    return study(d, small(d).replace('"ss.toml"', '"rec.toml"'))
@case("S09-hindcast-dup-col", "hindcast CSV hs_m twice", needles=("h.csv", "hs_m"))
def _(d):
    wr(d, "studies/h.csv", "time,hs_m,tp_s,hs_m\n2030-01-01T00:00:00Z,1.0,7.0,2.0\n")
    wr(d, "studies/rec.toml", 'name = "r"\n[[records]]\nkind = "csv"\nfiles = ["h.csv"]\n')
    return study(d, small(d).replace('"ss.toml"', '"rec.toml"'))
@case("S10-records-months-13", "records months = [13]", needles=("rec.toml", "months"))
def _(d):
    wr(d, "studies/rec.toml", 'name = "r"\n[[records]]\nkind = "ndbc"\nfiles = ["../sea-states/data/mhkit_ndbc_swden_2018-01.txt"]\nmonths = [13]\n')
    return study(d, small(d).replace('"ss.toml"', '"rec.toml"'))
@case("S11-records-start-after-end", "records start after end", needles=("rec.toml",))
def _(d):
    wr(d, "studies/rec.toml", 'name = "r"\n[[records]]\nkind = "ndbc"\nfiles = ["../sea-states/data/mhkit_ndbc_swden_2018-01.txt"]\nstart = "2018-01-20T00:00Z"\nend = "2018-01-02T00:00Z"\n')
    return study(d, small(d).replace('"ss.toml"', '"rec.toml"'))
@case("S12-records-weight-inf", "records max_weight_s = inf", needles=("rec.toml", "max_weight_s"))
def _(d):
    wr(d, "studies/rec.toml", 'name = "r"\n[[records]]\nkind = "ndbc"\nfiles = ["../sea-states/data/mhkit_ndbc_swden_2018-01.txt"]\nmax_weight_s = inf\n')
    return study(d, small(d).replace('"ss.toml"', '"rec.toml"'))
@case("S13-ndbc-zero-record", "NDBC record of all zeros (no energy)", needles=("x.toml",), expect="any")
def _(d):
    t = rd(d, "sea-states/data/mhkit_ndbc_swden_2018-01.txt"); lines = t.splitlines()
    parts = lines[1].split(); lines[1] = " ".join(parts[:5] + ["0.00"] * (len(parts) - 5))
    wr(d, "sea-states/data/x.txt", "\n".join(lines) + "\n")
    wr(d, "sea-states/x.toml", rd(d, "sea-states/ndbc-jan-2018.toml").replace("mhkit_ndbc_swden_2018-01.txt", "x.txt"))
    return study(d, rd(d, "studies/ndbc-jan-2018.toml").replace("ndbc-jan-2018.toml", "x.toml").replace("realisations = 8", "realisations = 1").replace("duration_s = 1200.0", "duration_s = 400.0"))
@case("S14-ndbc-zero-record-records", "NDBC all-zero record in a record study", needles=("x.txt",), expect="any", timeout=120)
def _(d):
    t = rd(d, "sea-states/data/mhkit_ndbc_swden_2018-01.txt"); lines = t.splitlines()[:30]
    parts = lines[3].split(); lines[3] = " ".join(parts[:5] + ["0.00"] * (len(parts) - 5))
    wr(d, "sea-states/data/x.txt", "\n".join(lines) + "\n")
    wr(d, "studies/rec.toml", 'name = "r"\n[[records]]\nkind = "ndbc"\nfiles = ["../sea-states/data/x.txt"]\n')
    return study(d, small(d).replace('"ss.toml"', '"rec.toml"').replace("duration_s = 200.0", "duration_s = 100.0").replace("ramp_s = 60.0", "ramp_s = 10.0"))
@case("S15-bem-missing", "BEM file missing", needles=("bem.toml", "drive.file"))
def _(d):
    return study(d, rd(d, "studies/lords-cove-bem.toml").replace("lords-cove-float.nc", "nope.nc"), "studies/bem.toml")
@case("S16-bem-dof-bad", "BEM dof = Warp (not in the file)", needles=("lords-cove-float.nc", "dof"))
def _(d):
    return study(d, rd(d, "studies/lords-cove-bem.toml").replace('dof = "Heave"', 'dof = "Warp"'), "studies/bem.toml")
@case("S17-wamit-garbled", "WAMIT .1 file with 1e308 and NaN", needles=("lords-cove-float.1",))
def _(d):
    p = d / "studies/data/bem/lords-cove-float.1"; t = p.read_text().splitlines()
    t[2] = " ".join(["1e308" if i == 3 else x for i, x in enumerate(t[2].split())]); t[3] = t[3].replace(t[3].split()[3], "NaN", 1)
    p.write_text("\n".join(t) + "\n")
    return study(d, rd(d, "studies/lords-cove-bem.toml").replace("lords-cove-float.nc", "lords-cove-float.1"), "studies/bem.toml")
@case("C01-campaign-effects-1e308", "campaign [effects] coulomb force 1e308", needles=("camp.toml", "force_n"))
def _(d): return camp(d, sine_csv(), head=CAMP_HEAD + "[effects.coulomb_friction]\nenabled = true\nforce_n = 1e308\n")
@case("C02-run-one-row", "run CSV with one data row", needles=("r.csv",))
def _(d): return camp(d, "time_s,position_m,velocity_m_s,force_n\n0,0,0,0\n")
@case("C03-run-time-1e308", "run CSV time 1e308 on the last row", needles=("r.csv", "time_s"))
def _(d):
    t = sine_csv().splitlines(); t[-1] = "1e308," + ",".join(t[-1].split(",")[1:])
    return camp(d, "\n".join(t) + "\n")
@case("C04-run-pressure-1e300", "run CSV p_supply_pa 1e300", needles=("r.csv", "p_supply_pa"))
def _(d):
    t = sine_csv(extra_cols=[("p_supply_pa", 3000.0)]).splitlines(); t[30] = t[30].rsplit(",", 1)[0] + ",1e300"
    return camp(d, "\n".join(t) + "\n")
@case("C05-run-velocity-1e300", "run CSV velocity_m_s 1e300", needles=("r.csv", "velocity_m_s"))
def _(d):
    t = sine_csv().splitlines(); p = t[30].split(","); p[2] = "1e300"; t[30] = ",".join(p)
    return camp(d, "\n".join(t) + "\n")
@case("C06-run-comment-lines", "run CSV with # comment lines and blank lines (should run)", expect="ok", timeout=120)
def _(d):
    t = sine_csv().splitlines(); t.insert(1, "# a comment"); t.insert(5, "")
    return camp(d, "\n".join(t) + "\n")
@case("C07-run-bad-line-after-comments", "run CSV with 3 comment lines, a bad position at data line 40: line number right?", needles=("r.csv", "line 43"))
def _(d):
    t = sine_csv(bad=(40, 4.3e9)).splitlines(); t = [t[0], "# a", "# b", "# c"] + t[1:]
    return camp(d, "\n".join(t) + "\n")
@case("M01-merge-shard-huge-count", "merge a shard file saying shards = 1e15", needles=("shard",))
def _(d):
    import json, subprocess
    subprocess.run([__import__("harness").BIN, "study", "studies/lords-cove.toml", "--shard", "0/40", "--out", "sh"], cwd=d, capture_output=True)
    f = d / "sh/shard-0-of-40.json"; j = json.loads(f.read_text()); j["shards"] = 10**15
    f.write_text(json.dumps(j))
    return dict(args=["merge", "o", "sh"], out="o")
@case("M02-merge-garbled-shard", "merge a truncated shard file", needles=("shard-0-of-40.json",))
def _(d):
    import subprocess
    subprocess.run([__import__("harness").BIN, "study", "studies/lords-cove.toml", "--shard", "0/40", "--out", "sh"], cwd=d, capture_output=True)
    f = d / "sh/shard-0-of-40.json"; b = f.read_bytes(); f.write_bytes(b[: len(b) // 2])
    return dict(args=["merge", "o", "sh"], out="o")
