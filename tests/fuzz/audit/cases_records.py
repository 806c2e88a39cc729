"""Audit class W (issue 18, record files): record times outside 1900-9998 (a u32 of minutes
since 1900 made the years 1000 and 9166 one random stream), documented ranges on every value
of a record file (densities, Tp), and an all-zero NDBC record on a *scatter* study. Each has
a regression test in tests/record_trust.rs."""
from harness import case, CASES
from cases import wr, study, small

HEAD = "#YY  MM DD hh mm  .0200  .0325  .0375  .0500  .1000  .2000\n"

def rec_study(d, sea_toml, extra_files=()):
    for rel, text in extra_files: wr(d, rel, text)
    wr(d, "studies/rec.toml", sea_toml)
    return study(d, small(d).replace('"ss.toml"', '"rec.toml"').replace("duration_s = 200.0", "duration_s = 100.0")
                 .replace("ramp_s = 60.0", "ramp_s = 10.0"))

def csv_rec(d, rows):
    return rec_study(d, 'name = "r"\n[[records]]\nkind = "csv"\nfiles = ["h.csv"]\n',
                     [("studies/h.csv", "time,hs_m,tp_s\n" + rows)])

@case("W01-hindcast-year-1000", "hindcast CSV record in the year 1000 (its stream was that of 9166-02-06)", needles=("h.csv", "1900"))
def _(d): return csv_rec(d, "1000-01-01T00:00:00Z,1.0,7.0\n1000-01-01T01:00:00Z,1.2,7.0\n")

@case("W02-hindcast-year-1899", "hindcast CSV record in 1899 (before the record times)", needles=("h.csv", "1900"))
def _(d): return csv_rec(d, "1899-12-31T22:00:00Z,1.0,7.0\n1899-12-31T23:00:00Z,1.2,7.0\n")

@case("W03-ndbc-year-1000", "NDBC record dated 1000-01-01", needles=("x.txt", "1900"))
def _(d):
    t = HEAD + "1000 01 01 00 40 0.1 0.5 0.9 1.2 0.4 0.05\n1000 01 01 01 40 0.1 0.5 0.9 1.2 0.4 0.05\n"
    return rec_study(d, 'name = "r"\n[[records]]\nkind = "ndbc"\nfiles = ["x.txt"]\n', [("studies/x.txt", t)])

@case("W04-ndbc-tp-200s", "NDBC record whose peak is at 0.005 Hz (Tp 200 s, Te 71 s)", needles=("x.txt", "Tp"))
def _(d):
    t = ("#YY  MM DD hh mm  .0050  .1000  .2000\n2018 01 01 00 40 1.0 0.99 0.99\n2018 01 01 01 40 1.0 0.99 0.99\n")
    return rec_study(d, 'name = "r"\n[[records]]\nkind = "ndbc"\nfiles = ["x.txt"]\n', [("studies/x.txt", t)])

@case("W05-ndbc-density-5e4", "NDBC density 5e4 m2/Hz on narrow bins (Hm0 inside 30 m)", needles=("x.txt", "density"))
def _(d):
    t = ("#YY  MM DD hh mm  .1000  .1001  .1002  .2000\n2018 01 01 00 40 0.0 50000.0 0.0 0.1\n"
         "2018 01 01 01 40 0.0 0.5 0.0 0.1\n")
    return rec_study(d, 'name = "r"\n[[records]]\nkind = "ndbc"\nfiles = ["x.txt"]\n', [("studies/x.txt", t)])

# The same study as S13 (which only asked for no panic), now required to refuse.
S13 = next(c["fn"] for c in CASES if c["id"] == "S13-ndbc-zero-record")

@case("W06-ndbc-zero-scatter", "all-zero NDBC record as a scatter sea state (ran with Tp 50 s)", needles=("x.toml", "record", "no energy"))
def _(d): return S13(d)

@case("W07-spectrum-csv-zero-scatter", "all-zero spectrum CSV as a scatter sea state", needles=("z.csv", "no energy"))
def _(d):
    wr(d, "studies/z.csv", "freq_hz,density_m2_hz\n0.05,0\n0.1,0\n0.2,0\n")
    wr(d, "studies/zs.toml", 'name = "z"\n[[sea_state]]\nname = "calm"\nhours_per_year = 8766\nspectrum = "csv"\nfile = "z.csv"\n')
    return study(d, small(d).replace('"ss.toml"', '"zs.toml"'))

@case("W08-realtime-year-1899", "NDBC realtime .data_spec record in 1899", needles=("x.data_spec", "1900"))
def _(d):
    t = ("#YY  MM DD hh mm Sep_Freq  < spec_1 (freq_1) spec_2 (freq_2) ... >\n"
         "1899 12 31 23 40 9.999 0.1 (0.050) 0.9 (0.100) 0.2 (0.200)\n"
         "1899 12 31 22 40 9.999 0.1 (0.050) 0.9 (0.100) 0.2 (0.200)\n")
    return rec_study(d, 'name = "r"\n[[records]]\nkind = "ndbc"\nfiles = ["x.data_spec"]\n', [("studies/x.data_spec", t)])
