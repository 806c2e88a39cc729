//! A run CSV of a campaign (docs/calibration.md), read through a one-run campaign. The loader
//! streams the CSV from its path, so the input is written as `campaign/runs/r.csv` of the work
//! folder (on tmpfs where there is one: `common.rs`).
#![no_main]
use libfuzzer_sys::fuzz_target;
include!("common.rs");

fuzz_target!(|data: &[u8]| {
    put("campaign/runs/r.csv", data);
    let _ = wavepump::calibrate::load_campaign(&workdir().join("campaign/campaign.toml"), false);
});
