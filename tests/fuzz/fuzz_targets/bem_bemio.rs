//! A BEM file as bytes: WEC-Sim BEMIO HDF5 (docs/study.md "BEM drive"),
//! read as `[drive] kind = "bem"` reads it, body 2 when the first byte is odd.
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
    let p = dir.join("f.h5");
    std::fs::write(&p, rest).unwrap();
    let mut opts = BemOptions::new("Heave", 1025.0, 9.81);
    opts.body = (pick & 1 == 1).then_some(2);
    let _ = BemData::read_with(&p, &opts);
});
