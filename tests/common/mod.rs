//! Shared fixtures of the integration tests.
#![allow(dead_code)]

use std::path::PathBuf;
use wavepump::pump::{Effects, FluidParams, Heads, Pump, PumpParams};

/// Path of a file in the repository.
pub fn repo(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// The NRC prototype (Table 1, C 0.4136, c 1600) with the given heads and effects, g = 9.81,
/// rho = 1000.
pub fn nrc_pump(inlet_head_m: f64, outlet_head_m: f64, effects: Effects) -> Pump {
    Pump::new(
        PumpParams::nrc_prototype(),
        FluidParams::fresh_water(17.0),
        Heads {
            inlet_head_m,
            outlet_head_m,
        },
        effects,
    )
}

/// Relative difference with an absolute floor `scale`.
pub fn rel(a: f64, b: f64, scale: f64) -> f64 {
    (a - b).abs() / b.abs().max(scale)
}

/// Write `text` to a fresh temporary directory as `name`, returning its path.
pub fn temp_file(dir: &tempfile::TempDir, name: &str, text: &str) -> PathBuf {
    let p = dir.path().join(name);
    std::fs::write(&p, text).unwrap();
    p
}
