#!/bin/bash
# Issue 23's Done-when, run on lab-style virtual campaigns built the way the issue says
# (docs/calibration.md, "Issue 23: the Done-when checked"):
#   synth-campaign --matrix report20 --cycles 10 --third-harmonic 0.02 --creep-m-s 1e-5
#                  --hose-follows-column
# with the seeds and effects of benches/calibrate.rs:
#   (a) fluid inertia 3 + 5 m, regularised friction 35 N at v_reg 2 mm/s (seed 2);
#   (b) fluid inertia 8 + 3 m, gaseous cavitation at 70 kPa absolute (seed 1);
#   (c) clean campaigns, seeds 1..N (N = 20 by default).
# Usage: studies/issue23/done-when.sh BIN OUTROOT [N]
# Then:  python3 studies/issue23/done_when.py OUTROOT   (prints the verdicts; exit 1 on a failure)
# (d), a zero-gain term rejected, is the test zero_gain_passenger_is_rejected (tests/calibrate.rs).
set -e
BIN=$(readlink -f "$1"); OUT=$2; N=${3:-20}
[ -x "$BIN" ] && [ -n "$OUT" ] || { echo "usage: $0 BIN OUTROOT [N]" >&2; exit 2; }
mkdir -p "$OUT"
LAB="--matrix report20 --cycles 10 --third-harmonic 0.02 --creep-m-s 1e-5 --hose-follows-column"
one() { # name seed effects...
  local name=$1 seed=$2; shift 2
  local eff=(); for e in "$@"; do eff+=(--effect "$e"); done
  "$BIN" synth-campaign --out "$OUT/$name/camp" --seed "$seed" $LAB "${eff[@]}" > "$OUT/$name.log" 2>&1
  local t0=$(date +%s.%N)
  "$BIN" calibrate "$OUT/$name/camp/campaign.toml" --out "$OUT/$name/out" >> "$OUT/$name.log" 2>&1
  echo "$name $(echo "$(date +%s.%N) - $t0" | bc) s" >> "$OUT/times.txt"
}
one regularised 2 fluid_inertia:inlet_hose_length_m=3,outlet_hose_length_m=5 \
  coulomb_friction:force_n=35,regularisation_velocity_m_s=0.002
one long-hose-gaseous 1 fluid_inertia:inlet_hose_length_m=8,outlet_hose_length_m=3 \
  cavitation:release_pressure_pa=70000,void_persistence=0
for s in $(seq 1 "$N"); do one "clean-$s" "$s"; done
