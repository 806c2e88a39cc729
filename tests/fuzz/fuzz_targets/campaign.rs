//! A campaign file (docs/calibration.md) whose runs may name `runs/r.csv` (a real run). The
//! text goes to `parse_campaign` (what `load_campaign` runs on a file's text) as
//! `campaign/fuzz-campaign.toml` of the work folder; no file is written per input.
#![no_main]
use libfuzzer_sys::fuzz_target;
include!("common.rs");

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let path = workdir().join("campaign/fuzz-campaign.toml");
    let _ = wavepump::calibrate::campaign::parse_campaign(text, &path, false);
    let _ = wavepump::calibrate::campaign::parse_campaign(text, &path, true);
});
