"""Fixtures for tests/records.rs, from the committed NDBC month sea-states/data/mhkit_ndbc_swden_2018-01.txt.

* mhkit_ndbc_swden_2018-01.txt.gz: the month gzipped unchanged (NDBC distributes history files so).
* ndbc_2018-01_first6.data_spec: its first six records REFORMATTED into NDBC's realtime
  `.data_spec` layout (`YYYY MM DD hh mm sep_freq d1 (f1) d2 (f2) ...`, newest record first,
  sep_freq written as the missing code 9.999); densities and frequencies copied as text.
* ndbc_missing.txt: the month's first five records with the third's densities at .0325 and
  .0375 set to NDBC's missing code 999.00 (REFORMATTED, for the skipped-record count).
Run: python3 make_fixtures.py
"""
import gzip

src = "../../../sea-states/data/mhkit_ndbc_swden_2018-01.txt"
raw = open(src, "rb").read()
with gzip.GzipFile("mhkit_ndbc_swden_2018-01.txt.gz", "wb", mtime=0) as f:
    f.write(raw)
lines = raw.decode().splitlines()
head = lines[0].split()
freqs = head[5:]
rows = [l.split() for l in lines[1:7]]
with open("ndbc_2018-01_first6.data_spec", "w") as f:
    f.write("#YY  MM DD hh mm Sep_Freq  < spec_1 (freq_1) spec_2 (freq_2) spec_3 (freq_3) ... >\n")
    for r in reversed(rows):
        pairs = " ".join(f"{d} ({fr})" for d, fr in zip(r[5:], freqs))
        f.write(" ".join(r[:5]) + " 9.999 " + pairs + "\n")
with open("ndbc_missing.txt", "w") as f:
    f.write(lines[0] + "\n")
    for i, l in enumerate(lines[1:6]):
        if i == 2:
            t = l.split()
            t[6] = "999.00"
            t[7] = "999.00"
            l = " ".join(t)
        f.write(l + "\n")
