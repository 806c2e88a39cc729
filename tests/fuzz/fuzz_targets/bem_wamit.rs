//! WAMIT text (`.1`, `.3`, `.hst` and an optional `.out`; docs/study.md "BEM drive"). The
//! input is the four files joined by lines `%%`; its first byte picks the options (body,
//! period or frequency output, a frequency cap), so those paths are fuzzed too.
#![no_main]
use libfuzzer_sys::fuzz_target;
use wavepump::drive::bem::{BemData, BemOptions};

include!("common.rs");

fuzz_target!(|data: &[u8]| {
    let Some((&pick, rest)) = data.split_first() else {
        return;
    };
    let dir = workdir().join("bem");
    std::fs::create_dir_all(&dir).unwrap();
    let text = String::from_utf8_lossy(rest);
    let parts: Vec<&str> = text.split("\n%%\n").collect();
    for (i, ext) in ["1", "3", "hst", "out"].iter().enumerate() {
        let p = dir.join(format!("w.{ext}"));
        match parts.get(i) {
            Some(t) => std::fs::write(&p, t).unwrap(),
            None => {
                let _ = std::fs::remove_file(&p);
            }
        }
    }
    let mut opts = BemOptions::new("Heave", 1025.0, 9.81);
    opts.body = [None, Some(1), Some(2), Some(0)][usize::from(pick & 3)];
    opts.period_output = [None, Some(true), Some(false), None][usize::from((pick >> 2) & 3)];
    if pick & 16 != 0 {
        opts.caps.max_rad_s = Some(10.0);
    }
    let _ = BemData::read_with(&dir.join("w.1"), &opts);
});
