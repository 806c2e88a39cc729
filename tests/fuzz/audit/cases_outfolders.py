"""Audit class U (issue 18, parts 2 and 5): output folders that cannot eat user data, and no
test hook in the release binary. Each case prepares an earlier result or a user's folder with
the binary itself, then runs the command under test; `check` reports a lost or changed user
file (the run's exit code and message are judged by the harness)."""
from harness import case, BIN
import hashlib, json, os, pathlib, subprocess
from cases import wr, rd, small, SMALL_SS

def sh(d, *args):
    r = subprocess.run([BIN, *args], cwd=d, capture_output=True, timeout=120)
    assert r.returncode == 0, r.stderr.decode(errors="replace")

def lab(d, out="res"):  # an earlier result of the report's lab case in d/out
    sh(d, "simulate", "studies/nrc-flow-h3-t5.toml", "--out", out, "--no-plots"); return out
def again(out="res"): return ["simulate", "studies/nrc-flow-h3-t5.toml", "--out", out, "--no-plots"]
def manifest(d, out):  # make d/out a result folder by the manifest rule (every file listed)
    p = d / out; files = []
    for f in sorted(x for x in p.rglob("*") if x.is_file() and x.name != ".wavepump-manifest.json"):
        b = f.read_bytes()
        files.append(dict(path=str(f.relative_to(p)), bytes=len(b), sha256=hashlib.sha256(b).hexdigest()))
    (p / ".wavepump-manifest.json").write_text(json.dumps(dict(tool="wavepump", version="0.1.0", files=files)))
def kept(rel, text):
    def check(d, rc, err, so):
        f = d / rel
        return None if f.is_file() and f.read_text() == text else f"{rel} lost or changed"
    return check
def count(d, rel): return len(list((d / rel).iterdir())) if (d / rel).is_dir() else 0
def campaign(d):
    sh(d, "synth-campaign", "--out", "camp", "--cycles", "2"); return "camp/campaign.toml"

@case("U01-added-file", "a file the user added to a result folder (was: deleted by the next run)", needles=("res", "notes.txt", "does not list"))
def _(d):
    lab(d); wr(d, "res/notes.txt", "mine")
    return dict(args=again(), check=kept("res/notes.txt", "mine"))
@case("U02-edited-result", "a result file the user edited (was: replaced)", needles=("summary.json", "changed since"))
def _(d):
    lab(d); wr(d, "res/summary.json", "{\"mine\": 1}\n")
    return dict(args=again(), check=kept("res/summary.json", "{\"mine\": 1}\n"))
@case("U03-empty-manifest", "a user folder with an empty manifest (was: all deleted)", needles=("mine", "is empty", "data.csv"))
def _(d):
    wr(d, "mine/data.csv", "1,2\n"); wr(d, "mine/.wavepump-manifest.json", "")
    return dict(args=again("mine"), check=kept("mine/data.csv", "1,2\n"))
@case("U04-linked-manifest", "a user folder whose manifest is a symlink (was: all deleted)", needles=("mine", "symbolic link", "data.csv"))
def _(d):
    lab(d); wr(d, "mine/data.csv", "1,2\n")
    os.symlink(d / "res/.wavepump-manifest.json", d / "mine/.wavepump-manifest.json")
    return dict(args=again("mine"), check=kept("mine/data.csv", "1,2\n"))
@case("U05-seastate-inside-out", "the study's sea-state file inside --out, spelled o/../o (was: deleted)", needles=("holds the input", "ss.toml"))
def _(d):
    wr(d, "o/ss.toml", SMALL_SS); manifest(d, "o")
    wr(d, "studies/s.toml", small(d).replace('"ss.toml"', f'"{d}/o/../o/ss.toml"'))
    return dict(args=["study", "studies/s.toml", "--out", "o"], check=kept("o/ss.toml", SMALL_SS))
@case("U06-spectrum-inside-out", "a measured spectrum file inside --out (was: deleted)", needles=("holds the input", "swden.txt"))
def _(d):
    src = (d / "sea-states/data/mhkit_ndbc_swden_2018-01.txt").read_text()
    wr(d, "o/swden.txt", src); manifest(d, "o")
    wr(d, "studies/m.toml", 'name = "m"\n[[sea_state]]\nname = "m"\nprobability = 1.0\nspectrum = "ndbc"\n'
       f'file = "{d}/o/swden.txt"\nrecord = "2018-01-01 00:40"\n')
    wr(d, "studies/s.toml", small(d).replace('"ss.toml"', '"m.toml"'))
    return dict(args=["study", "studies/s.toml", "--out", "o"], check=kept("o/swden.txt", src))
@case("U07-runs-inside-out", "a campaign's run CSVs inside --out (was: 14 lab files down to 0)", needles=("holds the input", "runs"))
def _(d):
    campaign(d)
    wr(d, "outside.toml", rd(d, "camp/campaign.toml").replace('csv = "runs/', 'csv = "camp/runs/'))
    n = count(d, "camp/runs")
    return dict(args=["calibrate", "outside.toml", "--out", "camp"],
                check=lambda d, rc, err, so: None if count(d, "camp/runs") == n else f"run CSVs lost: {n} -> {count(d, 'camp/runs')}")
@case("U08-force-series-inside-out", "a case's force series inside --out (was: deleted)", needles=("holds the input", "f.csv"))
def _(d):
    lab(d); series = "time_s,force_n\n" + "".join(f"{i*0.05},100\n" for i in range(201))
    wr(d, "res/f.csv", series); manifest(d, "res")
    t = rd(d, "studies/nrc-force-cosine.toml").replace('kind = "force_cosine"\namplitude_n = 120.0\nperiod_s = 5.0\nduration_s = 120.0', 'kind = "force_series"\ncsv = "../res/f.csv"')
    wr(d, "studies/fs.toml", t)
    return dict(args=["simulate", "studies/fs.toml", "--out", "res"], check=kept("res/f.csv", series))
def pump_in(spelled):
    def fn(d):
        toml = campaign(d); sh(d, "calibrate", toml, "--out", "cal")
        return dict(args=["calibrate", toml, "--out", "cal", "--write-pump", spelled],
                    check=lambda d, rc, err, so: "reported written" if "wrote" in so else None if (d / "cal/calibration.json").is_file() else "earlier result lost")
    return fn
case("U09-write-pump-dot", "--write-pump ./cal/pump.toml, cal an earlier result (was: reported wrote, then deleted)", needles=("--write-pump", "lies inside the output folder"), timeout=120)(pump_in("./cal/pump.toml"))
case("U10-write-pump-dotdot", "--write-pump cal/../cal/pump.toml (was: deleted by the swap)", needles=("--write-pump", "lies inside the output folder"), timeout=120)(pump_in("cal/../cal/pump.toml"))
@case("U11-write-pump-campaign", "--write-pump camp/campaign.toml (was: the campaign overwritten)", needles=("is the input", "campaign.toml"))
def _(d):
    toml = campaign(d); before = rd(d, toml)
    return dict(args=["calibrate", toml, "--out", "cal", "--write-pump", toml], check=kept(toml, before))
@case("U12-stale-staging-foreign", "a pid-only (or other host's) staging folder beside --out (was: removed on a dead pid)", expect="ok")
def _(d):
    lab(d); wr(d, ".res.staging-4000000000-0/summary.json", "{}\n"); wr(d, ".res.staging-0123456789abcdef-1-0/summary.json", "{}\n")
    def check(d, rc, err, so):
        for n in (".res.staging-4000000000-0", ".res.staging-0123456789abcdef-1-0"):
            if not (d / n / "summary.json").is_file(): return f"{n} removed"
            if n not in err: return f"{n} not named"
    return dict(args=again(), check=check)
@case("U13-out-symlink", "--out a symlink to an earlier result (was: the link replaced by a folder)", expect="ok")
def _(d):
    lab(d); os.symlink(d / "res", d / "link")
    return dict(args=again("link"), check=lambda d, rc, err, so: None if (d / "link").is_symlink() and (d / "res/.wavepump-manifest.json").is_file() else "link replaced")
@case("U14-out-dangling-symlink", "--out a symlink to nothing", needles=("dangling", "symbolic link"))
def _(d):
    os.symlink(d / "nowhere", d / "dangling")
    return dict(args=again("dangling"), check=lambda d, rc, err, so: None if (d / "dangling").is_symlink() else "link replaced")
@case("U15-test-pause-env", "WAVEPUMP_TEST_PAUSE_AFTER_EACH_FILE_MS=600000 (was: a 10-minute sleep after each file)", expect="ok", timeout=30)
def _(d): return dict(args=again(), env={"WAVEPUMP_TEST_PAUSE_AFTER_EACH_FILE_MS": "600000"})
