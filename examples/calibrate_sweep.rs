//! Sweep of outside-style virtual campaigns through `calibrate` (a development tool):
//! `cargo run --release --example calibrate_sweep -- [SCENARIO...]` prints, per scenario and
//! seed, the accepted effects with their parameters, C_orifice, c_visc, held-out force RMSE
//! against the noise floor, the unexplained-residual flag and the implausible list.

use std::time::Instant;
use wavepump::calibrate::synth::OPTIONAL_COLUMNS;
use wavepump::calibrate::{calibrate_file, write_campaign, HiddenEffects, RunPlan, SynthOptions};
use wavepump::pump::PumpParams;

fn runs(v: &[(f64, f64)]) -> Vec<RunPlan> {
    v.iter()
        .map(|&(h, t)| RunPlan {
            outlet_head_m: h,
            period_s: t,
        })
        .collect()
}

fn base(effects: &[&str], seed: u64) -> SynthOptions {
    let mut hidden = HiddenEffects::default();
    for e in effects {
        hidden.add(e).unwrap();
    }
    SynthOptions {
        seed,
        hidden,
        runs: runs(&[
            (0.64, 3.0),
            (0.64, 6.0),
            (4.04, 4.0),
            (4.04, 8.0),
            (9.13, 5.0),
        ]),
        cycles: 5.0,
        sample_rate_hz: 100.0,
        ..SynthOptions::default()
    }
}

fn scenario(name: &str, seed: u64) -> Option<SynthOptions> {
    let e = |v: &[&str]| base(v, seed);
    let mut o = match name {
        "clean" => e(&[]),
        "hose2" => e(&["fluid_inertia:inlet_hose_length_m=1,outlet_hose_length_m=1"]),
        "hose8" => e(&["fluid_inertia:inlet_hose_length_m=8,outlet_hose_length_m=8"]),
        "hose_in" => e(&["fluid_inertia:inlet_hose_length_m=4,outlet_hose_length_m=0"]),
        "hose_out" => e(&["fluid_inertia:inlet_hose_length_m=0,outlet_hose_length_m=4"]),
        "fric20" => e(&["coulomb_friction:force_n=20"]),
        "fric50" => e(&["coulomb_friction:force_n=50"]),
        "crack5" => e(&["valve_cracking:cracking_pressure_pa=5000"]),
        "crack10" => e(&["valve_cracking:cracking_pressure_pa=10000"]),
        "fm03" => e(&["flowmeter:gain=0.9,time_constant_s=0.3"]),
        "fm05" => e(&["flowmeter:gain=1.15,time_constant_s=0.5"]),
        "cav2k" => {
            let mut o = e(&["cavitation:release_pressure_pa=2300"]);
            o.runs = runs(&[
                (0.64, 2.0),
                (0.64, 3.0),
                (4.04, 2.5),
                (4.04, 4.0),
                (9.13, 3.0),
            ]);
            o
        }
        "cav20k" => {
            let mut o = e(&["cavitation:release_pressure_pa=20000"]);
            o.runs = runs(&[
                (0.64, 2.0),
                (0.64, 3.0),
                (4.04, 2.5),
                (4.04, 4.0),
                (9.13, 3.0),
            ]);
            o
        }
        "cav50k" => {
            let mut o = e(&["cavitation:release_pressure_pa=50000"]);
            o.runs = runs(&[
                (0.64, 2.0),
                (0.64, 3.0),
                (4.04, 2.5),
                (4.04, 4.0),
                (9.13, 3.0),
            ]);
            o
        }
        "fric_crack_hose" => e(&[
            "coulomb_friction:force_n=25",
            "valve_cracking:cracking_pressure_pa=6000",
            "fluid_inertia:inlet_hose_length_m=3,outlet_hose_length_m=5",
        ]),
        "fm_offset" => e(&[
            "flowmeter:gain=1.1,time_constant_s=0.4",
            "force_offset:offset_n=10",
        ]),
        "fewruns" => {
            let mut o = e(&["coulomb_friction:force_n=30"]);
            o.runs = runs(&[(0.64, 4.0), (4.04, 6.0), (4.04, 10.0), (0.64, 8.0)]);
            o
        }
        "onehead" => {
            let mut o = e(&["coulomb_friction:force_n=30"]);
            o.runs = runs(&[(4.04, 4.0), (4.04, 6.0), (4.04, 8.0), (4.04, 10.0)]);
            o
        }
        "onehead_clean" => {
            let mut o = e(&[]);
            o.runs = runs(&[(4.04, 4.0), (4.04, 6.0), (4.04, 8.0), (4.04, 10.0)]);
            o
        }
        "stroke01" => {
            let mut o = e(&["coulomb_friction:force_n=30"]);
            o.stroke_m = 0.1;
            o
        }
        "stroke03" => {
            let mut o = e(&["fluid_inertia:inlet_hose_length_m=3,outlet_hose_length_m=5"]);
            o.stroke_m = 0.3;
            o
        }
        "midoff" => {
            let mut o = e(&["coulomb_friction:force_n=30"]);
            o.mid_offset_m = 0.03;
            o
        }
        "phase" => {
            let mut o = e(&["coulomb_friction:force_n=30"]);
            o.start_phase_rad = 2.0;
            o
        }
        "phase_clean" => {
            let mut o = e(&[]);
            o.start_phase_rad = 4.0;
            o.cycles = 4.6;
            o
        }
        "cycles46" => {
            let mut o = e(&["valve_cracking:cracking_pressure_pa=6000"]);
            o.cycles = 4.6;
            o
        }
        "rate50" => {
            let mut o = e(&["coulomb_friction:force_n=30"]);
            o.sample_rate_hz = 50.0;
            o
        }
        "rate500" => {
            let mut o = e(&["coulomb_friction:force_n=30"]);
            o.sample_rate_hz = 500.0;
            o.cycles = 3.0;
            o
        }
        "jitter" => {
            let mut o = e(&["coulomb_friction:force_n=30"]);
            o.time_jitter_s = 0.002;
            o
        }
        "jitter_clean" => {
            let mut o = e(&[]);
            o.time_jitter_s = 0.003;
            o
        }
        "noise2" => {
            let mut o = e(&["coulomb_friction:force_n=30"]);
            o.noise_scale = 2.0;
            o
        }
        "noise2_clean" => {
            let mut o = e(&[]);
            o.noise_scale = 2.0;
            o
        }
        "force_only" => {
            let mut o = e(&["fluid_inertia:inlet_hose_length_m=3,outlet_hose_length_m=5"]);
            o.columns = vec![];
            o
        }
        "force_only_clean" => {
            let mut o = e(&[]);
            o.columns = vec![];
            o
        }
        "force_flow" => {
            let mut o = e(&["flowmeter:gain=1.1,time_constant_s=0.4"]);
            o.columns = vec!["flow_m3_s".into()];
            o
        }
        "force_chambers" => {
            let mut o = e(&["valve_cracking:cracking_pressure_pa=6000"]);
            o.columns = vec!["p_lower_out_pa".into(), "p_upper_out_pa".into()];
            o
        }
        "geom" | "geom_c" | "geom_clean" => {
            let mut o = e(if name == "geom_clean" {
                &[]
            } else {
                &["coulomb_friction:force_n=30"]
            });
            o.params = PumpParams {
                piston_diameter_m: 0.100,
                rod_diameter_m: 0.040,
                orifice_diameter_m: 0.025,
                piston_mass_kg: 4.0,
                orifice_coefficient: 0.6,
                viscous_damping_n_s_m: 2500.0,
                hose_inner_diameter_m: 0.025,
                ..PumpParams::nrc_prototype()
            };
            o.give_orifice_coefficient = name == "geom_c";
            o
        }
        "hose2_in" => e(&["fluid_inertia:inlet_hose_length_m=2,outlet_hose_length_m=0"]),
        "fric20_noise2" => {
            let mut o = e(&["coulomb_friction:force_n=20"]);
            o.noise_scale = 2.0;
            o
        }
        "cav_fm" => {
            let mut o = e(&[
                "cavitation:release_pressure_pa=30000",
                "flowmeter:gain=0.95,time_constant_s=0.3",
            ]);
            o.runs = runs(&[(0.64, 2.0), (4.04, 2.5), (9.13, 3.0), (4.04, 4.0)]);
            o
        }
        "cav_rate50" => {
            let mut o = e(&["cavitation:release_pressure_pa=40000"]);
            o.runs = runs(&[(0.64, 2.0), (4.04, 2.5), (9.13, 3.0), (4.04, 4.0)]);
            o.sample_rate_hz = 50.0;
            o
        }
        "crack_fric_forceonly" => {
            let mut o = e(&[
                "coulomb_friction:force_n=20",
                "valve_cracking:cracking_pressure_pa=5000",
            ]);
            o.columns = vec![];
            o
        }
        "fm_few" => {
            let mut o = e(&["flowmeter:gain=1.15,time_constant_s=0.5"]);
            o.runs = runs(&[(0.64, 3.0), (4.04, 6.0), (4.04, 10.0), (9.13, 5.0)]);
            o.columns = vec!["flow_m3_s".into()];
            o
        }
        "offsets_geom" => {
            let mut o = e(&[
                "force_offset:offset_n=15",
                "pressure_offset:p1_pa=1000,p2_pa=-800",
            ]);
            o.params = PumpParams {
                piston_diameter_m: 0.100,
                rod_diameter_m: 0.040,
                orifice_diameter_m: 0.025,
                ..PumpParams::nrc_prototype()
            };
            o
        }
        "binding" => e(&["binding:force_n=60,position_m=0.05,width_m=0.02"]),
        "cubic" => e(&["cubic_friction:coefficient_n_s3_m3=20000"]),
        "spring" => e(&["spring:stiffness_n_m=400"]),
        "quad" => e(&["quadratic_friction:coefficient_n_s2_m2=400"]),
        "cushion" => e(&["cushioning:damping_n_s_m=3000,width_m=0.02"]),
        _ => return None,
    };
    o.name = name.into();
    if let Ok(v) = std::env::var("SWEEP_CYCLES") {
        o.cycles = v.parse().unwrap();
    }
    if std::env::var("SWEEP_NOISE_NONE").is_ok() {
        o.noise = wavepump::calibrate::NoiseLevel::None;
    }
    if let Ok(v) = std::env::var("SWEEP_OVERSAMPLE") {
        o.oversample = v.parse().unwrap();
    }
    let _ = OPTIONAL_COLUMNS;
    Some(o)
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (seeds, names): (Vec<&String>, Vec<&String>) =
        args.iter().partition(|a| a.starts_with("seed="));
    let seeds: Vec<u64> = if seeds.is_empty() {
        vec![1]
    } else {
        seeds[0][5..]
            .split(',')
            .map(|s| s.parse().unwrap())
            .collect()
    };
    for name in names {
        for &seed in &seeds {
            let Some(o) = scenario(name, seed) else {
                eprintln!("unknown scenario {name}");
                continue;
            };
            let dir = tempfile::tempdir().unwrap();
            let path = write_campaign(dir.path(), &o).unwrap();
            let t = Instant::now();
            let cal = match calibrate_file(&path, false) {
                Ok(c) => c,
                Err(e) => {
                    println!("{name} s{seed}: ERROR {e}");
                    continue;
                }
            };
            let el = t.elapsed().as_secs_f64();
            if let Ok(d) = std::env::var("SWEEP_OUT") {
                let d = std::path::Path::new(&d).join(format!("{name}_s{seed}"));
                let _ = std::fs::remove_dir_all(&d);
                std::fs::create_dir_all(&d).unwrap();
                cal.write_outputs(&d).unwrap();
                for e in std::fs::read_dir(dir.path().join("runs")).unwrap() {
                    let e = e.unwrap();
                    std::fs::copy(e.path(), d.join(e.file_name())).unwrap();
                }
            }
            let j = cal.to_json();
            let acc: Vec<String> = j["effects"]
                .as_array()
                .unwrap()
                .iter()
                .filter(|e| e["accepted"].as_bool().unwrap())
                .map(|e| format!("{}{}", e["name"].as_str().unwrap(), e["parameters"]))
                .collect();
            println!(
                "{name} s{seed} [{el:.1}s]: acc={acc:?} C={:.4} c={:.0} hold base/final={:.2}/{:.2} noise={:.2} unexpl={} impl={}",
                j["fitted"]["orifice_coefficient"].as_f64().unwrap_or(f64::NAN),
                j["fitted"]["viscous_damping_n_s_m"].as_f64().unwrap_or(f64::NAN),
                j["baseline"]["heldout_force_rmse_n"].as_f64().unwrap_or(f64::NAN),
                j["final"]["heldout_force_rmse_n"].as_f64().unwrap_or(f64::NAN),
                j["noise_floor_force_n"].as_f64().unwrap_or(f64::NAN),
                j["unexplained_residual"]["value"],
                j["implausible"]
            );
            if let Ok(ch) = std::env::var("SWEEP_DEBUG") {
                let ch = wavepump::calibrate::Channel::ALL
                    .into_iter()
                    .find(|c| c.short() == ch)
                    .unwrap();
                let f = &cal.selection.final_fit;
                let sig = cal.ctx.sigma[ch.index()];
                for (r, run) in cal.ctx.runs.iter().enumerate() {
                    let Some(res) = f.residual(&cal.ctx, r, ch) else {
                        continue;
                    };
                    for i in 0..res.len() {
                        if res[i].abs() > 5.0 * sig && !run.near_reversal[i] {
                            println!(
                                "  run {r} i {i} t {:.3} ph {:.3} v {:.4} a {:.3} roles {:?} res {:.1} y {:.1}",
                                run.data.time_s[i], run.phase_rad[i], run.velocity_m_s[i],
                                run.acceleration_m_s2[i], f.states[r].roles[i], res[i],
                                run.data.channels[ch.index()].as_ref().unwrap()[i]
                            );
                        }
                    }
                }
            }
            if std::env::var("SWEEP_EVIDENCE").is_ok() {
                println!("   evidence {}", j["unexplained_residual"]["evidence"]);
            }
        }
    }
}
