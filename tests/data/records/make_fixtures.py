"""Wave-record fixtures for tests/record_readers.rs, in the layouts the models and archives
write (DEPENDENCY-FACTS "Formats users bring"), and golden.json: per record, the Hm0, Te and
Tp that wavespectra + MHKiT compute from the same file.

Spectral shapes are DERIVED from real data: the 1-D densities of the NDBC month
sea-states/data/mhkit_ndbc_swden_2018-01.txt (NDBC station 46022 via MHKiT) and the two CDIP
spectra of tests/data/mhkit_ValData2_CDiP.json, spread over direction by a cos^2s law
(s = 4 or 10, mean direction 250 or 290 degrees) for the 2-D formats.

* ww3_2stations.nc     WAVEWATCH III point output (NETCDF4): efth(time, station, frequency,
                       direction) float32 in m2 s rad-1, _FillValue 9.96921e36,
                       station_name char(station, string16), latitude/longitude(time, station),
                       time "days since 1990-01-01 00:00:00"; 5 times with a 3-hour gap,
                       station 1 has one fill value at time 3 (a missing record).
* era5_d2fd.nc         ERA5 2-D spectra (NETCDF4): d2fd(time, direction, frequency, latitude,
                       longitude) float32 log10 of m2 s radian-1, NaN where the density is 0,
                       direction and frequency as the indices 1..24 and 1..30 (ECMWF's grid),
                       latitude 47.5/47.0/46.5, longitude 306.5/307.0 (0-360), time "hours since
                       1900-01-01 00:00:00.0"; 4 times.
* ndbc_46022w9999.nc   NDBC NetCDF archive (NETCDF3_CLASSIC): spectral_wave_density(time,
                       frequency, latitude, longitude) float32 m2/Hz, _FillValue 999.0, time int
                       "seconds since 1970-01-01 00:00:00 UTC"; 6 hourly records with one hour
                       missing (a gap) and one record holding a fill value.
* swan_2loc.spec       SWAN 2-D spectral file: LONLAT 2 locations, AFREQ 16, NDIR 24, VaDens
                       m2/Hz/degr, exception value -99, per time FACTOR + integer matrix;
                       location 1 NODATA at the 3rd time, location 0 ZERO (a calm) at the 4th.
* cdip_166p1.nc        CDIP NetCDF (NETCDF4): waveEnergyDensity(waveTime, waveFrequency) float32
                       m2/Hz, _FillValue -999.99, waveBandwidth, waveFlagPrimary (1 good, 4 bad),
                       waveTime int "seconds since 1970-01-01 00:00:00 UTC"; 5 records, one with
                       a fill value, one flagged 4.

Golden metrics (golden.json): each file read by wavespectra 4.9.0 (read_ww3, read_era5,
read_swan; xarray for the 1-D NetCDF files), 2-D spectra integrated over direction with
SpecArray.oned(), cast to float64, then MHKiT 1.1.2 significant_wave_height, energy_period
and peak_period (frequency_bins = waveBandwidth for CDIP, else MHKiT's np.diff widths).

Pinned: numpy 2.2.6, xarray 2026.9.0, netCDF4 1.7.6, wavespectra 4.9.0, mhkit 1.1.2, pandas
3.1.2. Run from this folder: python3 make_fixtures.py
"""
import json
import numpy as np
import netCDF4
import pandas as pd

NDBC = "../../../sea-states/data/mhkit_ndbc_swden_2018-01.txt"
CDIP = "../mhkit_ValData2_CDiP.json"

def ndbc_month():
    lines = open(NDBC).read().splitlines()
    freq = np.array([float(x) for x in lines[0].split()[5:]])
    rows = [np.array([float(x) for x in l.split()[5:]]) for l in lines[1:40]]
    return freq, rows

def spread(dirs_deg, mean_deg, s):
    """cos^2s directional spreading normalised to integrate to 1 over radians."""
    th = np.radians(dirs_deg - mean_deg)
    d = np.cos(th / 2) ** (2 * s)
    return d / (d.sum() * np.radians(360 / len(dirs_deg)))

EPOCH = pd.Timestamp("1970-01-01T00:00Z")

def ww3():
    freq_all, rows = ndbc_month()
    sel = np.arange(3, 47, 2)  # 22 of the 47 bands (0.0425 .. 0.485 Hz, irregular spacing)
    freq = freq_all[sel].astype("float32")
    dirs = (np.arange(24) * 15.0 + 7.5).astype("float32")  # WW3's first bin off north
    hours = [0, 1, 2, 5, 6]
    t0 = pd.Timestamp("2018-01-01T00:00Z")
    nc = netCDF4.Dataset("ww3_2stations.nc", "w", format="NETCDF4")
    nc.createDimension("time", None); nc.createDimension("station", 2)
    nc.createDimension("string16", 16); nc.createDimension("frequency", len(freq)); nc.createDimension("direction", 24)
    t = nc.createVariable("time", "f8", ("time",)); t.units = "days since 1990-01-01 00:00:00"; t.calendar = "standard"
    t[:] = [((t0 + pd.Timedelta(hours=h)) - pd.Timestamp("1990-01-01T00:00Z")) / pd.Timedelta(days=1) for h in hours]
    sn = nc.createVariable("station_name", "S1", ("station", "string16"))
    sn[:] = netCDF4.stringtochar(np.array(["ARGO-A", "NOMAD-B"], dtype="S16"))
    lat = nc.createVariable("latitude", "f4", ("time", "station")); lat[:] = np.tile([47.1, 47.3], (5, 1))
    lon = nc.createVariable("longitude", "f4", ("time", "station")); lon[:] = np.tile([-53.2, -53.0], (5, 1))
    f = nc.createVariable("frequency", "f4", ("frequency",)); f.units = "s-1"; f[:] = freq
    d = nc.createVariable("direction", "f4", ("direction",)); d.units = "degree"; d[:] = dirs
    e = nc.createVariable("efth", "f4", ("time", "station", "frequency", "direction"), fill_value=np.float32(9.96921e36), zlib=True)
    e.units = "m2 s rad-1"; e.long_name = "sea surface wave directional variance spectral density"
    data = np.zeros((5, 2, len(freq), 24), dtype="float32")
    for it, h in enumerate(hours):
        for st, (mean, s) in enumerate([(250.0, 4), (290.0, 10)]):
            s1 = rows[h + 3 * st][sel] * (1.0 + 0.3 * st)
            data[it, st] = (s1[:, None] * spread(dirs.astype(float), mean, s)[None, :]).astype("float32")
    data = np.ma.masked_array(data, mask=np.zeros_like(data, dtype=bool))
    data.mask[3, 1, 4, 7] = True  # one missing bin at station 1, time 3
    e[:] = data
    nc.close()

def era5():
    freq_all, rows = ndbc_month()
    fgrid = 0.03453 * 1.1 ** np.arange(30)
    lats, lons = [47.5, 47.0, 46.5], [306.5, 307.0]
    nc = netCDF4.Dataset("era5_d2fd.nc", "w", format="NETCDF4")
    for n, k in [("time", 4), ("direction", 24), ("frequency", 30), ("latitude", 3), ("longitude", 2)]:
        nc.createDimension(n, k)
    t = nc.createVariable("time", "i4", ("time",)); t.units = "hours since 1900-01-01 00:00:00.0"; t.calendar = "gregorian"
    t[:] = [1034376 + 6 * i for i in range(4)]
    nc.createVariable("direction", "i4", ("direction",))[:] = np.arange(1, 25)
    nc.createVariable("frequency", "i4", ("frequency",))[:] = np.arange(1, 31)
    la = nc.createVariable("latitude", "f4", ("latitude",)); la.units = "degrees_north"; la[:] = lats
    lo = nc.createVariable("longitude", "f4", ("longitude",)); lo.units = "degrees_east"; lo[:] = lons
    v = nc.createVariable("d2fd", "f4", ("time", "direction", "frequency", "latitude", "longitude"), zlib=True)
    v.units = "m**2 s radian**-1"; v.long_name = "2D wave spectra (single)"
    dirs = 7.5 + 15 * np.arange(24)
    out = np.full((4, 24, 30, 3, 2), np.nan, dtype="float32")
    for it in range(4):
        for a in range(3):
            for o in range(2):
                s1 = np.interp(fgrid, freq_all, rows[6 * it + a + o] * (1 + 0.2 * a + 0.1 * o), left=0, right=0)
                e2 = s1[None, :] * spread(dirs, 260 + 10 * o, 6)[:, None]
                with np.errstate(divide="ignore"):
                    l10 = np.where(e2 > 1e-12, np.log10(np.maximum(e2, 1e-300)), np.nan)
                out[it, :, :, a, o] = l10
    v[:] = out
    nc.close()

def ndbc_nc():
    freq, rows = ndbc_month()
    nc = netCDF4.Dataset("ndbc_46022w9999.nc", "w", format="NETCDF3_CLASSIC")
    for n, k in [("time", 6), ("frequency", len(freq)), ("latitude", 1), ("longitude", 1)]:
        nc.createDimension(n, k)
    t = nc.createVariable("time", "i4", ("time",)); t.units = "seconds since 1970-01-01 00:00:00 UTC"
    hours = [0, 1, 2, 3, 5, 6]
    t[:] = [int((pd.Timestamp("2018-01-01T00:40Z") + pd.Timedelta(hours=h) - EPOCH).total_seconds()) for h in hours]
    f = nc.createVariable("frequency", "f4", ("frequency",)); f.units = "Hz"; f[:] = freq
    nc.createVariable("latitude", "f4", ("latitude",))[:] = [40.748]
    nc.createVariable("longitude", "f4", ("longitude",))[:] = [-124.527]
    v = nc.createVariable("spectral_wave_density", "f4", ("time", "frequency", "latitude", "longitude"), fill_value=np.float32(999.0))
    v.units = "(meter * meter)/Hz"
    data = np.ma.masked_array(np.array([rows[h] for h in hours], dtype="float32")[:, :, None, None])
    data.mask = np.zeros(data.shape, dtype=bool); data.mask[2, 10, 0, 0] = True
    v[:] = data
    nc.close()

def swan():
    freq_all, rows = ndbc_month()
    sel = np.arange(5, 47, 3)[:16]
    freq = freq_all[sel]
    dirs = np.arange(24) * 15.0
    out = ["SWAN   1                                Swan standard spectral file, version",
           "$   Data produced by SWAN version 41.45",
           "$   Project: fixture ;  run number: 01",
           "TIME                                    time-dependent data",
           "     1                                  time coding option",
           "LONLAT                                  locations in spherical coordinates",
           "     2                                  number of locations",
           "   -53.200000    47.100000  P1", "   -53.000000    47.300000  P2",
           "AFREQ                                   absolute frequencies in Hz",
           f"    {len(freq)}                                  number of frequencies"]
    out += [f"    {x:.4f}" for x in freq]
    out += ["NDIR                                    spectral nautical directions in degr",
            "    24                                  number of directions"]
    out += [f"  {x:10.4f}" for x in dirs]
    out += ["QUANT", "     1                                  number of quantities in table",
            "VaDens                                  variance densities in m2/Hz/degr",
            "m2/Hz/degr                              unit",
            "   -0.9900E+02                          exception value"]
    for it in range(5):
        out.append(f"2018010{1 + it // 4}.{(it % 4) * 6:02d}0000                         date and time")
        for loc in range(2):
            if it == 2 and loc == 1:
                out.append("NODATA"); continue
            if it == 3 and loc == 0:
                out.append("ZERO"); continue
            s1 = rows[it * 2 + loc][sel]
            e2 = s1[:, None] * spread(dirs, 240 + 30 * loc, 5)[None, :] * np.pi / 180  # per degree
            fac = e2.max() / 9999.0
            ints = np.round(e2 / fac).astype(int)
            out += ["FACTOR", f"    {fac:.8E}"]
            out += ["".join(f"{v:6d}" for v in r) for r in ints]
    open("swan_2loc.spec", "w").write("\n".join(out) + "\n")

def cdip():
    d = json.load(open(CDIP))
    freq = np.array(list(map(float, d["CDiP1"]["S"].keys())))
    s1 = np.array(list(d["CDiP1"]["S"].values())); s6 = np.array(list(d["CDiP6"]["S"].values()))
    bw = np.array(list(d["CDiP1"]["freqBinWidth"].values()))
    spectra = [s1, s6, 0.5 * (s1 + s6), 1.3 * s1, 0.7 * s6]
    nc = netCDF4.Dataset("cdip_166p1.nc", "w", format="NETCDF4")
    nc.createDimension("waveTime", 5); nc.createDimension("waveFrequency", len(freq))
    t = nc.createVariable("waveTime", "i4", ("waveTime",)); t.units = "seconds since 1970-01-01 00:00:00 UTC"; t.calendar = "standard"
    t[:] = [1514764800 + 1800 * i for i in range(5)]
    nc.createVariable("waveFrequency", "f4", ("waveFrequency",))[:] = freq
    nc.createVariable("waveBandwidth", "f4", ("waveFrequency",))[:] = bw
    fl = nc.createVariable("waveFlagPrimary", "i1", ("waveTime",)); fl[:] = [1, 1, 1, 4, 1]
    v = nc.createVariable("waveEnergyDensity", "f4", ("waveTime", "waveFrequency"), fill_value=np.float32(-999.99))
    v.units = "meter^2 second"
    data = np.ma.masked_array(np.array(spectra, dtype="float32")); data.mask = np.zeros(data.shape, dtype=bool)
    data.mask[4, 20] = True
    v[:] = data
    nc.close()

def metrics(freq, S, bins=None):
    """MHKiT's Hm0, Te, Tp of a 1-D spectrum (float64)."""
    import mhkit.wave.resource as r
    df = pd.DataFrame({"S": np.asarray(S, dtype="float64")}, index=np.asarray(freq, dtype="float64"))
    kw = {} if bins is None else {"frequency_bins": np.asarray(bins, dtype="float64")}
    hm0 = float(np.asarray(r.significant_wave_height(df, **kw)).ravel()[0])
    if hm0 == 0.0:  # a calm: no period (Te is 0/0)
        return dict(hm0_m=0.0, te_s=None, tp_s=None)
    return dict(hm0_m=hm0,
                te_s=float(np.asarray(r.energy_period(df, **kw)).ravel()[0]),
                tp_s=float(np.asarray(r.peak_period(df)).ravel()[0]))

def iso(t):
    return pd.Timestamp(t).tz_localize("UTC").strftime("%Y-%m-%dT%H:%M:%SZ") if pd.Timestamp(t).tzinfo is None else pd.Timestamp(t).strftime("%Y-%m-%dT%H:%M:%SZ")

def golden_2d(ds, select):
    two = (ds.isel(**select) if select else ds).efth
    one = two.spec.oned().astype("float64")
    out = []
    for i in range(one.sizes["time"]):
        S = one.isel(time=i).values
        if np.isnan(two.isel(time=i).values).any():  # oned() would skip the NaN
            continue
        out.append(dict(time_utc=iso(one.time.values[i]), **metrics(one.freq.values, S)))
    return out

def golden():
    import wavespectra, xarray as xr
    g = {}
    ww = wavespectra.read_ww3("ww3_2stations.nc")
    g["ww3_station_0"] = golden_2d(ww, dict(site=0))
    g["ww3_station_1"] = golden_2d(ww, dict(site=1))
    era = wavespectra.read_era5("era5_d2fd.nc")
    g["era5_47.0_307.0"] = golden_2d(era.sel(lat=47.0, lon=307.0), None)
    sw = wavespectra.read_swan("swan_2loc.spec")
    for k in range(2):
        g[f"swan_location_{k}"] = golden_2d(sw.isel(site=k), None)
    nd = xr.open_dataset("ndbc_46022w9999.nc")
    g["ndbc_nc"] = [dict(time_utc=iso(nd.time.values[i]), **metrics(nd.frequency.values, nd.spectral_wave_density.isel(time=i).values.ravel()))
                    for i in range(nd.sizes["time"]) if not np.isnan(nd.spectral_wave_density.isel(time=i).values).any()]
    cd = xr.open_dataset("cdip_166p1.nc")
    g["cdip"] = [dict(time_utc=iso(cd.waveTime.values[i]), **metrics(cd.waveFrequency.values, cd.waveEnergyDensity.isel(waveTime=i).values, cd.waveBandwidth.values))
                 for i in range(cd.sizes["waveTime"]) if not np.isnan(cd.waveEnergyDensity.isel(waveTime=i).values).any() and int(cd.waveFlagPrimary.values[i]) == 1]
    g["_provenance"] = "tests/data/records/make_fixtures.py: wavespectra 4.9.0 readers + SpecArray.oned(), MHKiT 1.1.2 metrics"
    json.dump(g, open("golden.json", "w"), indent=1)

if __name__ == "__main__":
    ww3(); era5(); ndbc_nc(); swan(); cdip(); golden()
