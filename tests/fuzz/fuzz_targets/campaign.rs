//! A campaign file (docs/calibration.md) whose runs may name `runs/r.csv` (a real run).
#![no_main]
use libfuzzer_sys::fuzz_target;
include!("common.rs");

fuzz_target!(|data: &[u8]| {
    let path = put("campaign/fuzz-campaign.toml", data);
    let _ = wavepump::calibrate::load_campaign(&path, false);
    let _ = wavepump::calibrate::load_campaign(&path, true);
});
