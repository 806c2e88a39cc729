#!/usr/bin/env python3
"""AUDIT.md's table from the harness's results.json (python3 table.py [results.json])."""
import json, sys, os
path = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.environ.get("AUDIT_DIR", "/tmp/wavepump-audit"), "results.json")
res = json.load(open(path))
# What the release binary did before this pass's fixes (commit 28af782), where it was wrong.
BEFORE = {
    "I07-case-dt-1e-9": "refused, message named drive.duration_s only",
    "A28-ndbc-huge-density": "PANIC capacity overflow (study::iec::matrices)",
    "A31-spec-csv-huge-freq": "refused as a `study.dt_s` problem, not the file's",
    "A32-spec-csv-huge-density": "PANIC capacity overflow (study::iec::matrices)",
    "A35-rao-huge-mag": "exit 0, peak rod force 9e299 N in the summary",
    "A38-study-name-escape": "exit 0, wrote ../../escape outside out/",
    "A46-campaign-force-1e300": "exit 0, C_orifice NaN and inf in calibration.md",
    "F02-5-rate-1e-300": "exit 0, runs of 0 samples",
    "F08-effect-1e308": "exit 0, inf in the run CSVs",
    "F11-effect-cav-1e308": "exit 0, NaN in the run CSVs",
    "F15-1-years-0": "refused naming `years`, not the flag",
    "F16-3-start-year-99999999999": "exit 0",
    "F17-0-hs-median-1e308": "exit 0",
    "F17-5-hs-median-1e-300": "exit 0",
    "F18-0-seasonal-1e308": "exit 0", "F18-2-seasonal-nan": "exit 0", "F18-3-seasonal-inf": "exit 0",
    "F19-0-sigma-1e308": "exit 0",
    "F20-0-persist-1e308": "exit 0",
    "F25-7-shard-0/1000000000": "exit 0 (a merge then allocates a slot per shard)",
    "F39-shard-env-count-huge": "exit 0",
    "O02-particles-1e9": "TIMEOUT (> 60 s)", "O04-swarm-iter-1e9": "TIMEOUT (> 60 s)",
    "O06-check-factor-1e9": "TIMEOUT (> 60 s)", "O03-iterations-1e12": "exit 0 (converged; unbounded)",
    "O05-polish-1e9": "exit 0 (converged; unbounded)",
    "O09-var-1e308": "refused after the run as `infeasible`, no file or key",
    "O10-q-min-1e308": "refused after the run as `infeasible`, no file or key",
    "O16-margin-1e308": "refused after the run as `infeasible`, no file or key",
    "S01-iec-bin-tiny": "not run before the fix; read in the code: (0, 10] let 1e-300 m bins through to `iec::matrices`",
    "S06-hindcast-hs-1e200": "not run before the fix; `hs_m` had no upper bound",
    "S07-hindcast-tp-1e4": "not run before the fix; `tp_s` had no upper bound",
    "S08-hindcast-tp-0.01": "not run before the fix; records had no on-grid variance check",
    "S09-hindcast-dup-col": "not run before the fix; read in the code: the last column of the name won",
    "S14-ndbc-zero-record-records": "exit 0, Te NaN in records.csv",
    "M01-merge-shard-huge-count": "not run before the fix; read in the code: `vec![None; shards]` before any check",
    "C07-run-bad-line-after-comments": "refused, but at line 40: the data index, comment lines not counted",
    # Fixed on 17 December 2026; "before" is the binary of the 16 December audit (branch hard).
    "C03-run-time-1e308": "16 Dec: refused as `rows`: only 0.0 samples per cycle, no line or `time_s`",
    "S04-regular-many": "16 Dec: exit 0 after about 45 s (the list had no limit)",
    "S05-many-sea-states": "16 Dec: refused by the study's size limit after about 12 s of loading, naming the study only",
    "C04-run-pressure-1e300": "not run before the fix; no bound (as A46)", "C05-run-velocity-1e300": "not run before the fix; no bound (as A46)",
    # Issue 18, class U (output folders, test hook); "before" is main at 273c314.
    "U01-added-file": "main 273c314: exit 0, res/notes.txt lost or changed",
    "U02-edited-result": "main 273c314: exit 0, res/summary.json lost or changed",
    "U03-empty-manifest": "main 273c314: exit 0, mine/data.csv lost or changed",
    "U04-linked-manifest": "main 273c314: exit 0, mine/data.csv lost or changed",
    "U05-seastate-inside-out": "main 273c314: exit 0, o/ss.toml lost or changed",
    "U06-spectrum-inside-out": "main 273c314: exit 0, o/swden.txt lost or changed",
    "U07-runs-inside-out": "main 273c314: exit 0, run CSVs lost: 14 -> 0",
    "U08-force-series-inside-out": "main 273c314: exit 0, res/f.csv lost or changed",
    "U09-write-pump-dot": "main 273c314: exit 0, pump file lost (reported written)",
    "U10-write-pump-dotdot": "main 273c314: exit 0, pump file lost (reported written)",
    "U11-write-pump-campaign": "main 273c314: exit 0, camp/campaign.toml lost or changed",
    "U12-stale-staging-foreign": "main 273c314: exit 0, .res.staging-4000000000-0 removed",
    "U13-out-symlink": "main 273c314: exit 0, link replaced",
    "U14-out-dangling-symlink": "main 273c314: exit 2, `I/O error on dangling: Not a directory`, no word of the link",
    "U15-test-pause-env": "main 273c314: TIMEOUT (slept 600 s after each file)",
    # Issue 18 part 1 (cases_physics.py); "before" is the binary of the original main (273c314).
    "Y01-rao-stiff-1e6": "exit 0: 7.7e-3 m3/s with 3.1e4 impacts/h (converged 4.3e-4 m3/s)",
    "Y02-rao-stiff-1e8": "exit 0: 0.19 m3/s with 5.8e5 impacts/h",
    "Y04-wamit-hst-1e6": "exit 0, `null` in summary.json",
    "Y05-netcdf-stiffness-1e6": "exit 0",
    "Y06-bem-added-mass-neg": "exit 0, `null` in summary.json",
    "Y07-float-r5-200kg": "exit 0",
    "Y09-study-energy": "exit 0 (energy balance off by 28 %)",
    "Y10-records-energy": "exit 0",
    "Y11-optimise-energy": "refused as `infeasible: constraint cavitation`, from runs whose energy balance is off by up to 100 %",
    "Y12-optimise-report-says-passed": "no `physics_checks_passed` in optimum.json",
}
def cell(t): return str(t).replace("|", "\\|").replace("\n", " ")
print("| id | input | expected | got now (exit, s, message) | before | fixed? |")
print("|---|---|---|---|---|---|")
for r in res:
    exp = {"refuse": "exit 2 naming file/flag + key", "ok": "runs, finite outputs", "any": "no panic/hang, finite outputs"}.get(r.get("expect", "refuse"), "")
    msg = r["msg"][:110] + ("..." if len(r["msg"]) > 110 else "")
    got = f'{r["rc"]}, {r["time"]}, {msg}' + (f' **{"; ".join(r["problems"])[:80]}**' if r["problems"] else "")
    before = BEFORE.get(r["id"], "same")
    fixed = "yes" if r["id"] in BEFORE and not r["problems"] else ("open" if r["problems"] else "-")
    print(f'| {r["id"]} | {cell(r["desc"])} | {exp} | {cell(got)} | {cell(before)} | {fixed} |')
