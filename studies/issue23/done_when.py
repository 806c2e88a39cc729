#!/usr/bin/env python3
"""Verdicts of issue 23's Done-when on the outputs of studies/issue23/done-when.sh OUTROOT.

(a) regularised friction named (`stribeck_friction` accepted), F_c and v_reg and both hose
    lengths within 10 % of the truth, held-out force error within 1.2 x the noise floor;
(b) gaseous cavitation named with fluid inertia, release pressure and both hose lengths within
    10 %, void persistence 0 (gaseous), held-out force error within 1.2 x the noise floor;
(c) nothing added over every clean seed.
Prints one line per check and exits 1 when any fails.  Usage: done_when.py OUTROOT
"""
import json
import pathlib
import sys

root = pathlib.Path(sys.argv[1])
failed = []


def load(name):
    cal = json.loads((root / name / "out" / "calibration.json").read_text())
    truth = json.loads((root / name / "camp" / "truth.json").read_text())
    return cal, truth


def check(label, ok, detail):
    print(f"{'PASS' if ok else 'FAIL'} {label}: {detail}")
    if not ok:
        failed.append(label)


def near(cal, key, want, tol=0.10):
    got = cal["fitted"].get(key)
    ok = isinstance(got, (int, float)) and abs(got - want) <= tol * abs(want)
    return ok, f"{key} {got if got is None else f'{got:.6g}'} (truth {want:g})"


def ratio(cal):
    return cal["final"]["heldout_force_rmse_n"] / cal["noise_floor_force_n"]


def named(label, name, effects, params):
    cal, truth = load(name)
    hidden = truth["hidden"]["pump_effects"]
    acc = cal["final"]["effects"]
    check(f"{label} named", all(e in acc for e in effects), f"accepted {acc}")
    for key, want in params(hidden):
        ok, detail = near(cal, key, want)
        check(f"{label} {key} within 10 %", ok, detail)
    r = ratio(cal)
    check(f"{label} held-out force within 1.2 x floor", r <= 1.2, f"{r:.3f} x")
    return cal


inertia = lambda h: [
    ("fluid_inertia.inlet_hose_length_m", h["fluid_inertia"]["inlet_hose_length_m"]),
    ("fluid_inertia.outlet_hose_length_m", h["fluid_inertia"]["outlet_hose_length_m"]),
]
named("(a) regularised friction", "regularised", ["fluid_inertia", "stribeck_friction"],
      lambda h: inertia(h) + [
          ("stribeck_friction.force_n", h["coulomb_friction"]["force_n"]),
          ("stribeck_friction.regularisation_velocity_m_s",
           h["coulomb_friction"]["regularisation_velocity_m_s"])])
cal = named("(b) gaseous cavitation", "long-hose-gaseous", ["fluid_inertia", "cavitation"],
            lambda h: inertia(h) + [
                ("cavitation.release_pressure_pa", h["cavitation"]["release_pressure_pa"])])
limit = cal["fitted"].get("cavitation.limit")
check("(b) gaseous limit", limit == "gaseous", f"limit {limit}")

clean = sorted(p.name for p in root.glob("clean-*") if (p / "out" / "calibration.json").exists())
added, ratios, flagged = [], [], []
for name in clean:
    cal, _ = load(name)
    if cal["final"]["effects"]:
        added.append((name, cal["final"]["effects"]))
    if cal["unexplained_residual"]["value"]:
        flagged.append(name)
    ratios.append(ratio(cal))
check(f"(c) nothing added over {len(clean)} clean seeds", not added and len(clean) > 0,
      f"added {added}; residual flagged on {flagged}; held-out force "
      f"{min(ratios, default=float('nan')):.3f}-{max(ratios, default=float('nan')):.3f} x floor")
sys.exit(1 if failed else 0)
