//! A case file (docs/case-file.md): any bytes give a case or an error, never a panic. The text
//! goes to `parse_case` (what `load_case` runs on a file's text) as `studies/fuzz-case.toml` of
//! the work folder, so relative series paths resolve there; no file is written per input.
#![no_main]
use libfuzzer_sys::fuzz_target;
include!("common.rs");

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let path = workdir().join("studies/fuzz-case.toml");
    let _ = wavepump::config::case::parse_case(text, &path);
});
