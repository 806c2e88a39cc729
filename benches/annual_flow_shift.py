#!/usr/bin/env python3
"""Shift of a record study's mean flow between two runs against its Monte Carlo error.

usage: benches/annual_flow_shift.py BEFORE_DIR AFTER_DIR   (two `wavepump study --out` folders)

Each record's flow comes from one random realisation. When the two runs draw different
realisations of every record (the FFT length changed, so each phase falls on another
frequency), d_i = q_after_i - q_before_i has variance 2 s_i^2, s_i the record's Monte Carlo
standard deviation, and the mean flow's Monte Carlo standard error is
SE = sqrt(sum d_i^2 / 2) / N (paired estimate). Prints the shift, SE and shift / SE.
"""
import csv, json, math, sys

def flows(folder):
    with open(f"{folder}/records.csv") as f:
        return {r["time_utc"]: (float(r["mean_flow_m3_s"]), float(r["duration_weight_s"]))
                for r in csv.DictReader(f)}

b, a = flows(sys.argv[1]), flows(sys.argv[2])
assert b.keys() == a.keys(), "the runs cover different records"
w = sum(b[k][1] for k in b)
d = [(a[k][0] - b[k][0], b[k][1] / w) for k in b]
shift = sum(x * wt for x, wt in d)
se = math.sqrt(sum((x * wt) ** 2 for x, wt in d) / 2.0)
mb = json.load(open(f"{sys.argv[1]}/summary.json"))["mean_flow_m3_s"]
ma = json.load(open(f"{sys.argv[2]}/summary.json"))["mean_flow_m3_s"]
print(f"records {len(d)}; mean flow before {mb:.6e} after {ma:.6e} m3/s")
print(f"shift {shift:.3e} m3/s ({shift / mb:+.3%}); Monte Carlo SE {se:.3e} m3/s; shift/SE {shift / se:+.2f}")
