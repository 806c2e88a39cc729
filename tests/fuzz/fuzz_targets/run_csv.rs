//! A run CSV of a campaign (docs/calibration.md), read through a one-run campaign.
#![no_main]
use libfuzzer_sys::fuzz_target;
include!("common.rs");

fuzz_target!(|data: &[u8]| {
    workdir();
    put("campaign/runs/r.csv", data);
    let _ = wavepump::calibrate::load_campaign(&workdir().join("campaign/campaign.toml"), false);
});
