//! A study file (docs/study.md), with the repository's sea-state files beside it. The text goes
//! to `parse_study` (what `load_study` runs on a file's text) as `studies/fuzz-study.toml` of the
//! work folder; no file is written per input.
#![no_main]
use libfuzzer_sys::fuzz_target;
include!("common.rs");

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let path = workdir().join("studies/fuzz-study.toml");
    let _ = wavepump::study::config::parse_study(text, &path);
});
