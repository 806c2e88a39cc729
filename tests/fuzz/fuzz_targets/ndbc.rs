//! An NDBC swden spectral-density file (docs/sea-states.md).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = wavepump::sea::ndbc::parse_swden(text, std::path::Path::new("fuzz.txt"));
    }
});
