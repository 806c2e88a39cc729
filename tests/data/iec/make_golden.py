"""Golden values of MHKiT 1.1.2's IEC TS 62600-100 performance matrices for tests/iec.rs.

Writes records.csv (a per-record table: hm0_m, te_s, capture_width_m, energy_flux_w_m; random
but seeded, numpy default_rng(62600)) and golden.json (the matrices and the mean annual energy
production computed by mhkit.wave.performance on it, bin centres 0.5 m x 1 s multiples).
Run: pip install mhkit==1.1.2 statsmodels scikit-learn; python3 make_golden.py
"""
import json
import numpy as np
import pandas as pd
import mhkit
from mhkit.wave import performance as perf

assert mhkit.__version__.lstrip("v") == "1.1.2", mhkit.__version__
rng = np.random.default_rng(62600)
n = 400
hm0 = np.round(rng.lognormal(np.log(1.5), 0.5, n), 6)
te = np.round(5.0 + 1.6 * hm0 ** 0.6 + rng.normal(0, 0.8, n), 6)
cw = np.round(np.abs(rng.normal(0.02, 0.008, n)), 9)
J = np.round(0.49 * hm0 ** 2 * te * 1000.0, 6)
pd.DataFrame({"hm0_m": hm0, "te_s": te, "capture_width_m": cw, "energy_flux_w_m": J}).to_csv(
    "records.csv", index=False, float_format="%.9g"
)
t = pd.read_csv("records.csv")  # exactly the values the Rust test reads
hm0, te, cw, J = (t[c].to_numpy() for c in ["hm0_m", "te_s", "capture_width_m", "energy_flux_w_m"])
kh = max(2, int(np.ceil(hm0.max() / 0.5 - 0.5)))
kt = max(2, int(np.ceil(te.max() / 1.0 - 0.5)))
hb = np.arange(1, kh + 1) * 0.5
tb = np.arange(1, kt + 1) * 1.0
out = {"hm0_centres_m": hb.tolist(), "te_centres_s": tb.tolist()}
for stat in ["mean", "std", "count", "min", "max", "frequency"]:
    m = perf.capture_width_matrix(hm0, te, cw, stat, hb, tb)
    out["capture_width_" + stat] = [[None if np.isnan(v) else float(v) for v in r] for r in m.to_numpy()]
CWM = perf.capture_width_matrix(hm0, te, cw, "mean", hb, tb)
JM = perf.wave_energy_flux_matrix(hm0, te, J, "mean", hb, tb)
F = perf.capture_width_matrix(hm0, te, cw, "frequency", hb, tb)
PM = perf.power_matrix(CWM, JM)
out["wave_energy_flux_mean"] = [[None if np.isnan(v) else float(v) for v in r] for r in JM.to_numpy()]
out["power_matrix"] = [[None if np.isnan(v) else float(v) for v in r] for r in PM.to_numpy()]
out["maep_wh"] = float(perf.mean_annual_energy_production_matrix(CWM, JM, F))
out["mhkit_version"] = mhkit.__version__
with open("golden.json", "w") as f:
    json.dump(out, f, indent=1)
print("maep", out["maep_wh"], "bins", kh, kt)
