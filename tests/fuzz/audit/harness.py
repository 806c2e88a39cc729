#!/usr/bin/env python3
"""Outside audit of wavepump (issue 8): each case writes its bad input into a fresh scratch
folder (a copy of studies/ and sea-states/), runs the release binary with a timeout and
records the exit code, the run time, the first `error:` line and any non-finite value in the
outputs of a run that exited 0 (IEC matrices excepted: their empty bins are NaN by format).
Not part of the Rust tests; the findings are in AUDIT.md, each fixed one has a regression
test in tests/hardening.rs.

    cargo build --release && python3 tests/fuzz/audit/harness.py [ID-PREFIX...]

Scratch folders go to $AUDIT_DIR (default /tmp/wavepump-audit)."""
import json, os, re, shutil, subprocess, sys, time, pathlib
REPO = pathlib.Path(__file__).resolve().parents[3]
BIN = os.environ.get("WAVEPUMP", str(REPO / "target/release/wavepump"))
ROOT = pathlib.Path(os.environ.get("AUDIT_DIR", "/tmp/wavepump-audit")) / "cases"
CASES = []
# Cases with `unprivileged` run the binary as `nobody` (the audit runs as root, for whom
# permission bits do not stop reads or writes): setpriv, else runuser.
UNPRIVILEGED = (["setpriv", "--reuid=65534", "--regid=65534", "--clear-groups"] if shutil.which("setpriv")
                else ["runuser", "-u", "nobody", "--"])
def case(cid, desc, expect="refuse", needles=(), timeout=30):
    def deco(fn):
        CASES.append(dict(id=cid, desc=desc, expect=expect, needles=needles, fn=fn, timeout=timeout))
        return fn
    return deco

def fresh(cid):
    d = ROOT / cid
    if d.exists():
        for p in d.rglob("*"):
            try: os.chmod(p, 0o755)
            except OSError: pass
        shutil.rmtree(d)
    d.mkdir(parents=True)
    shutil.copytree(REPO / "studies", d / "studies")
    shutil.copytree(REPO / "sea-states", d / "sea-states")
    return d

def nonfinite(outdir):
    bad = []
    if not outdir or not pathlib.Path(outdir).exists(): return bad
    p = pathlib.Path(outdir)
    files = [p] if p.is_file() else list(p.rglob("*"))
    for f in files:
        if f.suffix in (".csv", ".json", ".md", ".toml") and f.is_file() and not f.name.startswith("iec_"):
            t = f.read_text(errors="replace")
            # `null` only for a quantity with a unit (an absent option is `null` by format).
            for pat in (r"\bNaN\b", r"(?<![A-Za-z_])-?inf(?![A-Za-z_])", r"_(m|s|n|w|pa|hz|m3_s|kg|m2|n_m)\": null", r"\bnan\b"):
                m = re.search(pat, t)
                if m:
                    bad.append(f"{f.name}:{pat}:{t[max(0,m.start()-40):m.end()+20]!r}")
    return bad

def run_case(c):
    d = fresh(c["id"])
    spec = c["fn"](d)
    args = spec["args"]; out = spec.get("out")
    t0 = time.time()
    try:
        cmd = ([*UNPRIVILEGED, BIN] if spec.get("unprivileged") else [BIN]) + args
        r = subprocess.run(cmd, cwd=d, capture_output=True, timeout=c["timeout"], env={**os.environ, **spec.get("env", {})})
        rc = r.returncode; err = r.stderr.decode(errors="replace"); so = r.stdout.decode(errors="replace")
    except subprocess.TimeoutExpired:
        rc = "TIMEOUT"; err = ""; so = ""
    dt = time.time() - t0
    msg = [l for l in err.strip().splitlines() if l.startswith("error")]
    msg = msg[0] if msg else (err.strip().splitlines()[-1] if err.strip() else "")
    nf = nonfinite(d / out) if (rc == 0 and out) else []
    problems = []
    if "panicked" in err: problems.append("PANIC")
    if rc == "TIMEOUT": problems.append("TIMEOUT")
    elif isinstance(rc, int) and rc < 0: problems.append(f"SIGNAL{-rc}")
    if c["expect"] == "refuse":
        if rc == 0: problems.append("EXIT0")
        for n in c["needles"]:
            if n not in err: problems.append(f"missing `{n}`")
    elif c["expect"] == "ok":
        if rc != 0: problems.append("FAILED")
    if nf: problems.append("NONFINITE " + "; ".join(nf[:2]))
    if dt > 10: problems.append(f"SLOW {dt:.1f}s")
    if "check" in spec:
        extra = spec["check"](d, rc, err, so)
        if extra: problems.append(extra)
    return dict(id=c["id"], desc=c["desc"], expect=c["expect"], rc=rc, time=round(dt, 2), msg=msg[:300], problems=problems, stdout_tail=so.strip().splitlines()[-1:] )

def main():
    import importlib
    import cases  # noqa registers
    # Further classes live in cases_<class>.py beside cases.py (issue 18's groups), each
    # registering its cases with @case as cases.py does.
    for extra in sorted(pathlib.Path(__file__).parent.glob("cases_*.py")):
        importlib.import_module(extra.stem)
    sel = sys.argv[1:]
    res = []
    for c in CASES:
        if sel and not any(c["id"].startswith(s) for s in sel): continue
        r = run_case(c)
        flag = "OK " if not r["problems"] else "GAP"
        print(f"{flag} {r['id']:<28} rc={r['rc']} {r['time']:>6}s  {r['msg'][:200]}  {r['problems']}", flush=True)
        res.append(r)
    json.dump(res, open(ROOT.parent / ("results.json" if not sel else "results-part.json"), "w"), indent=1)

if __name__ == "__main__":
    sys.modules["harness"] = sys.modules["__main__"]
    main()
