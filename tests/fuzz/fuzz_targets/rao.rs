//! An excitation RAO table (docs/study.md).
#![no_main]
use libfuzzer_sys::fuzz_target;
use wavepump::solve::stepper::DriveTerms;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let terms = DriveTerms {
            extra_mass_kg: 10.0,
            extra_damping_n_s_m: 5.0,
            stiffness_n_m: 100.0,
        };
        let _ = wavepump::drive::RaoDrive::parse(text, std::path::Path::new("fuzz.csv"), terms);
    }
});
