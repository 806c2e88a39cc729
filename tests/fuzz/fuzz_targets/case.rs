//! A case file (docs/case-file.md): any bytes give a case or an error, never a panic.
#![no_main]
use libfuzzer_sys::fuzz_target;
include!("common.rs");

fuzz_target!(|data: &[u8]| {
    let path = put("studies/fuzz-case.toml", data);
    let _ = wavepump::config::load_case(&path);
});
