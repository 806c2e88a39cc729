//! A NetCDF record file (docs/sea-states.md) read as each NetCDF kind: `ww3` (station 0 and
//! by name), `era5` (nearest 47.1 N, 53.2 W), `ndbc_nc` and `cdip`.
#![no_main]
use libfuzzer_sys::fuzz_target;
use wavepump::sea::records::{RecordKind, RecordsToml, StationRef};

fn table(kind: RecordKind, station: Option<StationRef>, at: Option<(f64, f64)>) -> RecordsToml {
    RecordsToml {
        kind,
        files: Vec::new(),
        start: None,
        end: None,
        months: None,
        max_weight_s: None,
        columns: None,
        station,
        latitude: at.map(|a| a.0),
        longitude: at.map(|a| a.1),
    }
}

fuzz_target!(|data: &[u8]| {
    let path = std::path::Path::new("fuzz.nc");
    for t in [
        table(RecordKind::Ww3, Some(StationRef::Index(0)), None),
        table(RecordKind::Ww3, Some(StationRef::Name("NOMAD-B".into())), None),
        table(RecordKind::Era5, None, Some((47.1, -53.2))),
        table(RecordKind::NdbcNc, None, None),
        table(RecordKind::Cdip, None, None),
    ] {
        let _ = wavepump::sea::nc_records::parse_netcdf_records(data, path, &t);
    }
});
