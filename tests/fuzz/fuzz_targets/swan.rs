//! A SWAN 2-D `.spec` file (docs/sea-states.md, `kind = "swan"`), read for its first
//! location, for the location named `P2` and without a station.
#![no_main]
use libfuzzer_sys::fuzz_target;
use wavepump::sea::records::StationRef;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let path = std::path::Path::new("fuzz.spec");
    for station in [
        None,
        Some(StationRef::Index(0)),
        Some(StationRef::Name("P2".into())),
    ] {
        let _ = wavepump::sea::swan::parse_swan(text, path, station.as_ref());
    }
});
