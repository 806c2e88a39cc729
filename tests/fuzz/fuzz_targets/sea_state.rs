//! A sea-state file (docs/sea-states.md); NDBC records resolve against the repository's data.
#![no_main]
use libfuzzer_sys::fuzz_target;
include!("common.rs");

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let file = workdir().join("sea-states/fuzz.toml");
    if let Ok(set) = wavepump::sea::SeaStateSet::from_toml_str(text, &file) {
        let grid = wavepump::sea::sea_state::default_grid_hz();
        for s in &set.sea_states {
            let _ = s.spectrum(&grid);
        }
    }
});
