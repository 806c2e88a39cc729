//! A CSV spectrum (docs/sea-states.md).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ =
            wavepump::sea::csv_spectrum::parse_csv_spectrum(text, std::path::Path::new("fuzz.csv"));
    }
});
