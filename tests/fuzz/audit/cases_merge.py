"""Audit class for issue 18, parts 3 and 4 (see harness.py): V = verified shard merges,
R = resources (regular files only, bounded reading, the thread pool). Each case has a
regression test in tests/shard.rs (V) or tests/hardening.rs (R)."""
from harness import case
import json, os, subprocess
from cases import rd, wr, small, study
import harness

SS = "studies/ss.toml"
RECORDS = ('name = "m"\n[[records]]\nkind = "ndbc"\nfiles = ["../sea-states/data/mhkit_ndbc_swden_2018-01.txt"]\n'
           'end = "2018-01-01T20:00Z"\n')
RAO = ("freq_hz,magnitude_n_m,phase_rad\n0.01,2800.0,0.0\n0.1,2600.0,-0.2\n0.3,1500.0,-0.6\n"
       "0.6,500.0,-1.2\n1.0,150.0,-1.8\n2.0,20.0,-2.5\n")
ARRAY_VARS = ("SLURM_ARRAY_TASK_ID", "SLURM_ARRAY_TASK_MIN", "SLURM_ARRAY_TASK_STEP",
              "SLURM_ARRAY_TASK_COUNT", "AWS_BATCH_JOB_ARRAY_INDEX")

def run(d, args, env=None):
    e = {k: v for k, v in os.environ.items() if k not in ARRAY_VARS}
    e.update(env or {})
    return subprocess.run([harness.BIN, *args], cwd=d, capture_output=True, env=e)

def shards(d, name, n=2):
    for i in range(n):
        run(d, ["study", name, "--shard", f"{i}/{n}", "--out", "sh"])

def scatter(d):
    wr(d, "studies/s.toml", small(d)); shards(d, "studies/s.toml")

def records(d):
    wr(d, "studies/rec-ss.toml", RECORDS)
    text = small(d).replace('"ss.toml"', '"rec-ss.toml"')
    head, rest = text.split("[regular]", 1)
    tail = rest.split("\n[", 1)[1] if "\n[" in rest else ""
    wr(d, "studies/r.toml", head + ("[" + tail if tail else "")); shards(d, "studies/r.toml")

def tamper(d, name, edit, rehash):
    f = d / "sh" / name; j = json.loads(f.read_text()); edit(j["rows"])
    if rehash and "rows_sha256" in j:
        import hashlib
        j["rows_sha256"] = hashlib.sha256("".join(",".join(r) + "\n" for r in j["rows"]).encode()).hexdigest()
    f.write_text(json.dumps(j))

def merge(): return dict(args=["merge", "o", "sh"], out="o")

def set_cell(r, c, v):
    def edit(rows): rows[r][c] = v
    return edit

@case("V01-shard-number-edited", "merge a shard with one flow edited by 1 %", needles=("shard-1-of-2.json", "rows", "SHA-256"))
def _(d):
    scatter(d)
    tamper(d, "shard-1-of-2.json", lambda rows: rows[0].__setitem__(0, repr(float(rows[0][0]) * 1.01)), False)
    return merge()
@case("V02-shard-nan-rehashed", "merge a shard with a NaN flow, rows hash recomputed", needles=("shard-1-of-2.json", "column `mean_flow_m3_s`", "NaN"))
def _(d): scatter(d); tamper(d, "shard-1-of-2.json", set_cell(0, 0, "NaN"), True); return merge()
@case("V03-shard-inf-rehashed", "merge a shard with an infinite power, rows hash recomputed", needles=("shard-0-of-2.json", "column `mean_hydraulic_power_w`"))
def _(d): scatter(d); tamper(d, "shard-0-of-2.json", set_cell(0, 1, "inf"), True); return merge()
@case("V04-shard-fraction-1.5", "merge a shard with a cavitation time fraction of 1.5", needles=("column `cavitation_time_fraction`",))
def _(d): scatter(d); tamper(d, "shard-0-of-2.json", set_cell(0, 5, "1.5"), True); return merge()
@case("V05-records-reordered", "merge a records shard with two rows swapped, hash recomputed", needles=("shard-0-of-2.json", "column `time_s`"), timeout=120)
def _(d): records(d); tamper(d, "shard-0-of-2.json", lambda rows: rows.__setitem__(slice(0, 2), rows[1::-1]), True); return merge()
@case("V06-records-year-9166", "merge a records shard whose time is in the year 9166", needles=("shard-1-of-2.json", "column `time_s`", "not the time of the study's record"), timeout=120)
def _(d): records(d); tamper(d, "shard-1-of-2.json", set_cell(0, 0, "227081865600"), True); return merge()
def rao_study(d):
    wr(d, "studies/rao.csv", RAO)
    t = small(d); head, rest = t.split("[float]", 1); _, tail = rest.split("[study]", 1)
    wr(d, "studies/rao-study.toml", head + '[drive]\nkind = "rao"\nfile = "rao.csv"\nmass_kg = 143.0\nstiffness_n_m = 2840.0\n\n[study]' + tail)
@case("V07-rao-changed-between-tasks", "the RAO table changed between shard 0 and shard 1", needles=("rao.csv", "different inputs"), timeout=120)
def _(d):
    rao_study(d); run(d, ["study", "studies/rao-study.toml", "--shard", "0/2", "--out", "sh"])
    wr(d, "studies/rao.csv", RAO.replace("2600.0", "2700.0"))
    run(d, ["study", "studies/rao-study.toml", "--shard", "1/2", "--out", "sh"]); return merge()
@case("V08-resubmitted-task-recomputes", "a task resubmitted after its RAO table changed recomputes", expect="ok", timeout=120)
def _(d):
    rao_study(d); run(d, ["study", "studies/rao-study.toml", "--shard", "0/2", "--out", "sh"])
    wr(d, "studies/rao.csv", RAO.replace("2600.0", "2700.0"))
    def check(d, rc, err, so): return "said already finished" if "already finished" in so else None
    return dict(args=["study", "studies/rao-study.toml", "--shard", "0/2", "--out", "sh"], check=check)
@case("V09-input-changed-after-shards", "the sea-state file edited after every shard finished", needles=("ss.toml", "changed since the shards were run"))
def _(d): scatter(d); wr(d, SS, rd(d, SS).replace("hs_m = 1.0", "hs_m = 1.1")); return merge()
@case("V10-slurm-step", "--shard auto on --array=1-9:4, task 9 (shard 2 of 3)", expect="ok")
def _(d):
    wr(d, "studies/s.toml", small(d))
    def check(d, rc, err, so): return None if (d / "sh/shard-2-of-3.json").exists() else "no shard-2-of-3.json"
    return dict(args=["study", "studies/s.toml", "--shard", "auto", "--out", "sh"], check=check,
                env={"SLURM_ARRAY_TASK_ID": "9", "SLURM_ARRAY_TASK_MIN": "1", "SLURM_ARRAY_TASK_STEP": "4", "SLURM_ARRAY_TASK_COUNT": "3"})
@case("V11-shard-count-vs-slurm", "--shard-count 5 with SLURM_ARRAY_TASK_COUNT=3", needles=("--shard-count 5", "SLURM_ARRAY_TASK_COUNT=3"))
def _(d):
    wr(d, "studies/s.toml", small(d))
    return dict(args=["study", "studies/s.toml", "--shard", "auto", "--shard-count", "5", "--out", "sh"],
                env={"SLURM_ARRAY_TASK_ID": "1", "SLURM_ARRAY_TASK_COUNT": "3"})
@case("V12-explicit-shard-vs-slurm", "--shard 1/4 inside an array of 3 tasks", needles=("1/4", "SLURM_ARRAY_TASK_COUNT=3"))
def _(d):
    wr(d, "studies/s.toml", small(d))
    return dict(args=["study", "studies/s.toml", "--shard", "1/4", "--out", "sh"],
                env={"SLURM_ARRAY_TASK_ID": "1", "SLURM_ARRAY_TASK_COUNT": "3"})

@case("R01-fifo-study", "a FIFO as the study file (was: blocks)", needles=("fifo.toml", "not a regular file"), timeout=10)
def _(d): os.mkfifo(d / "fifo.toml"); return dict(args=["study", "fifo.toml", "--out", "o"], out="o")
@case("R02-force-series-dev-zero", "force_series csv = /dev/zero (was: abort)", needles=("/dev/zero", "not a regular file"))
def _(d):
    t = rd(d, "studies/nrc-force-cosine.toml").replace('kind = "force_cosine"\namplitude_n = 120.0\nperiod_s = 5.0\nduration_s = 120.0', 'kind = "force_series"\ncsv = "/dev/zero"')
    wr(d, "z.toml", t); return dict(args=["simulate", "z.toml", "--out", "o"], out="o")
@case("R03-rao-dev-zero", "RAO table file = /dev/zero", needles=("drive.file", "not a regular file"))
def _(d):
    t = small(d); head, rest = t.split("[float]", 1); _, tail = rest.split("[study]", 1)
    return study(d, head + '[drive]\nkind = "rao"\nfile = "/dev/zero"\nmass_kg = 143.0\nstiffness_n_m = 2840.0\n\n[study]' + tail)
@case("R04-hindcast-long-field", "a hindcast CSV with one 2 MiB field", needles=("h.csv", "line 3", "longer than"))
def _(d):
    wr(d, "studies/h.csv", "time,hs_m,tp_s\n2030-01-01T00:00:00Z,1.0,7.0\n2030-01-01T01:00:00Z,1." + "0" * (2 << 20) + ",7.0\n")
    wr(d, "studies/h-ss.toml", 'name = "h"\n[[records]]\nkind = "csv"\nfiles = ["h.csv"]\n')
    return study(d, small(d).replace('"ss.toml"', '"h-ss.toml"'))
@case("R05-sparse-17mib-study", "a 17 MiB (sparse) study file", needles=("big.toml", "above the limit"))
def _(d):
    with open(d / "big.toml", "wb") as f: f.truncate(17 << 20)
    return dict(args=["study", "big.toml", "--out", "o"], out="o")
@case("R06-rayon-100000", "RAYON_NUM_THREADS=100000 (was: thousands of threads, panic under a memory cap)", expect="ok", timeout=60)
def _(d):
    wr(d, "studies/s.toml", small(d))
    def check(d, rc, err, so): return None if "above the cap" in err else "no notice of the cap"
    return dict(args=["study", "studies/s.toml", "--out", "o"], out="o", check=check, env={"RAYON_NUM_THREADS": "100000"})
@case("R07-rayon-not-a-number", "RAYON_NUM_THREADS=many (was: silently the default)", needles=("RAYON_NUM_THREADS",))
def _(d):
    wr(d, "studies/s.toml", small(d))
    return dict(args=["study", "studies/s.toml", "--out", "o"], out="o", env={"RAYON_NUM_THREADS": "many"})
