//! A study file (docs/study.md), with the repository's sea-state files beside it.
#![no_main]
use libfuzzer_sys::fuzz_target;
include!("common.rs");

fuzz_target!(|data: &[u8]| {
    let path = put("studies/fuzz-study.toml", data);
    let _ = wavepump::study::load_study(&path);
});
