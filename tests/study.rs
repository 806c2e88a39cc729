//! Study: determinism across thread counts and runs, Froude-Krylov transfer against the
//! closed form, the quasi-static limit of regular waves, the year weighting, error cases.

mod common;

use common::{pool, study_table, STUDY_PUMP};
use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use wavepump::drive::{Body, Drive, Float};
use wavepump::study::{
    self, build_excitation, evaluate_design, output, transfer, ExcitationSettings,
};

const SEA: &str = r#"
name = "two states"
[[sea_state]]
name = "small"
hours_per_year = 3000
spectrum = "jonswap"
hs_m = 0.6
tp_s = 6.0
renormalise = true

[[sea_state]]
name = "large"
hours_per_year = 1000
spectrum = "jonswap"
hs_m = 1.5
tp_s = 8.0
renormalise = true
"#;

struct Files {
    _dir: tempfile::TempDir,
    study: PathBuf,
}

/// A study file in a temp dir: the example pump, `float_and_rest` and the `[study]` table
/// `study_body`.
fn files(sea: &str, float_and_rest: &str, study_body: &str) -> Files {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("sea.toml"), sea).unwrap();
    let text = format!("name = \"t\"\n{STUDY_PUMP}\n{float_and_rest}\n{study_body}\n");
    let study = dir.path().join("study.toml");
    std::fs::write(&study, text).unwrap();
    Files { _dir: dir, study }
}

const FLOAT: &str =
    "[effects.cavitation]\nenabled = true\n\n[float]\nradius_m = 0.3\ndraft_m = 0.5\n";
/// The `[study]` table of these tests: 3 realisations of 240 s.
fn study_body() -> String {
    study_table(3, 240.0, 7, 0.0002)
}

fn settings(s: &study::Study) -> ExcitationSettings {
    ExcitationSettings::of(&s.settings)
}

#[test]
fn bit_identical_across_thread_counts_and_runs() {
    let f = files(SEA, FLOAT, &study_body());
    let s = study::load_study(&f.study).unwrap();
    let run = |threads: usize| {
        pool(threads).install(|| {
            let set =
                build_excitation(&s.sea_states, &|fr| s.drive.transfer(fr), &settings(&s)).unwrap();
            let bodies = vec![Body::rigid(s.drive.terms()); set.states.len()];
            let stats = evaluate_design(&s.pump, &bodies, &set, None).unwrap();
            let bits: Vec<u64> = set
                .states
                .iter()
                .flat_map(|st| st.forces_n.iter().flatten().map(|v| v.to_bits()))
                .collect();
            (bits, format!("{stats:?}"))
        })
    };
    let one = run(1);
    let two = run(2);
    let again = run(2);
    assert_eq!(one.0, two.0, "excitation differs between 1 and 2 threads");
    assert_eq!(one.1, two.1, "statistics differ between 1 and 2 threads");
    assert_eq!(two, again, "statistics differ between runs");
    // And the written CSVs.
    let outs: Vec<String> = [1, 2]
        .iter()
        .map(|&n| {
            pool(n).install(|| {
                let r = wavepump::study::run::run_study(&s, false).unwrap();
                let mut t = output::sea_states_csv(&r.sea_states).unwrap();
                let (mf, mp) = output::matrix_csvs(&r.matrix).unwrap();
                t += &mf;
                t += &mp;
                t
            })
        })
        .collect();
    assert_eq!(outs[0], outs[1]);
}

/// Wave number by bisection on omega^2 = g k tanh(k h) (independent of the library).
fn k_bisect(f: f64, h: f64, g: f64) -> f64 {
    let w2 = (2.0 * PI * f).powi(2);
    let (mut lo, mut hi) = (1e-9, 100.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if g * mid * (mid * h).tanh() < w2 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[test]
fn froude_krylov_closed_form_deep_and_finite_depth() {
    let (rho, g, r, t) = (1025.0, 9.81, 0.4, 0.7);
    let a = rho * g * PI * r * r;
    let deep = Float::new(r, t, None, None, None, 8.0, f64::INFINITY, rho, g, 1.83).unwrap();
    for f in [0.05, 0.1, 0.2, 0.5] {
        let k = (2.0 * PI * f).powi(2) / g;
        let want = a * (-k * t).exp();
        let got = deep.transfer(f);
        assert!(
            (got.re - want).abs() <= 1e-12 * want,
            "deep f={f}: {} vs {want}",
            got.re
        );
        assert_eq!(got.im, 0.0);
    }
    for h in [5.0, 20.0] {
        let fl = Float::new(r, t, None, None, None, 8.0, h, rho, g, 1.83).unwrap();
        for f in [0.05, 0.1, 0.2, 0.5] {
            let k = k_bisect(f, h, g);
            let want = a * (k * (h - t)).cosh() / (k * h).cosh();
            let got = fl.transfer(f).re;
            assert!(
                (got - want).abs() <= 1e-9 * want,
                "h={h} f={f}: {got} vs {want}"
            );
        }
    }
    // Long waves: the full hydrostatic force.
    assert!((deep.transfer(1e-4).re / a - 1.0).abs() < 1e-6);
    // Ballasted mass; the default added mass is the built-in table's (checked against a full
    // BEM run in tests/bem.rs).
    assert!((deep.mass_kg - (rho * PI * r * r * t - 1.83)).abs() < 1e-9);
    let (a_nd, _) = Float::table_coefficients(r, t, 8.0, g).unwrap();
    assert!((deep.added_mass_kg - a_nd * rho * r.powi(3)).abs() < 1e-9);
}

#[test]
fn regular_waves_reach_the_quasi_static_limit() {
    // A large float (k = 31.6 kN/m) in long 2 m waves: the pump's resistance is small against
    // the float's force, so the piston rides both stops each cycle and delivers
    // (A1 + A2) x full stroke per period.
    let f = files(
        SEA,
        "[float]\nradius_m = 1.0\ndraft_m = 0.5\n",
        &study_body(),
    );
    let s = study::load_study(&f.study).unwrap();
    let [a1, a2] = s.pump.areas_m2();
    let stroke = 2.0 * s.pump.params.half_travel_m();
    for period in [12.0, 20.0] {
        let pts = transfer::regular_waves(&s.pump, &s.drive, &[2.0], &[period], 10.0, 0.02, 20.0)
            .unwrap();
        let q = pts[0].stats.mean_flow_m3_s;
        let want = (a1 + a2) * stroke / period;
        assert!((q / want - 1.0).abs() < 0.01, "T={period}: {q} vs {want}");
        assert!((pts[0].stats.stroke_used_m - stroke).abs() < 1e-9);
    }
}

#[test]
fn year_weighting_matches_hand_computation() {
    let f = files(SEA, FLOAT, &study_body());
    let mut s = study::load_study(&f.study).unwrap();
    let r = wavepump::study::run::run_study(&s, false).unwrap();
    let (q0, q1) = (
        r.sea_states[0].mean_flow_m3_s,
        r.sea_states[1].mean_flow_m3_s,
    );
    assert!(q1 > q0, "larger sea pumps more: {q0} {q1}");
    let by_hand = 3000.0 / 4000.0 * q0 + 1000.0 / 4000.0 * q1;
    assert!((r.year.mean_flow_m3_s - by_hand).abs() <= 1e-15);
    let vol = 0.75 * 8766.0 * 3600.0 * q0 + 0.25 * 8766.0 * 3600.0 * q1;
    assert!((r.year.volume_per_year_m3 / vol - 1.0).abs() < 1e-12);
    // Threshold between the two: only the large state (25 % of the year) meets it.
    let y = transfer::year(&r.sea_states, 0.5 * (q0 + q1));
    assert!((y.fraction_meeting_required - 0.25).abs() < 1e-15);
    assert!((y.hours_meeting_required - 0.25 * 8766.0).abs() < 1e-9);
    let y = transfer::year(&r.sea_states, 0.0);
    assert!((y.fraction_meeting_required - 1.0).abs() < 1e-15);
    s.settings.required_min_flow_m3_s = 1.0;
    let y = transfer::year(&r.sea_states, 1.0);
    assert_eq!(y.fraction_meeting_required, 0.0);
    // The matrix holds both cells with their counts.
    assert_eq!(r.matrix.len(), 2);
    assert!(r.matrix.iter().all(|c| c.count == 3 && c.states == 1));
}

#[test]
fn writes_all_outputs() {
    let f = files(
        SEA,
        FLOAT,
        &format!("{}\n[regular]\nheights_m = [1.0]\nperiods_s = [6.0, 10.0]\ncycles = 5\n\n[outputs]\nsample_time_series_s = 60.0\n", study_body()),
    );
    let s = study::load_study(&f.study).unwrap();
    let out = f.study.parent().unwrap().join("out");
    let r = wavepump::study::run::run_study(&s, false).unwrap();
    output::write_study(&s, &r, &out).unwrap();
    for name in [
        "sea_states.csv",
        "matrix_flow.csv",
        "matrix_power.csv",
        "regular.csv",
        "sample_timeseries.csv",
        "summary.json",
        "matrix_flow.png",
        "matrix_flow.svg",
        "regular_flow.png",
        "regular_power.svg",
        "sample_timeseries.png",
    ] {
        assert!(out.join(name).is_file(), "{name} missing");
    }
    let ts = std::fs::read_to_string(out.join("sample_timeseries.csv")).unwrap();
    assert_eq!(ts.lines().count(), 1 + 1201);
    // summary.json reads back as its type, equal to what the run produced.
    let summary: wavepump::study::summary::StudySummary =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert!(summary.year.mean_flow_m3_s > 0.0);
    assert!(summary.timing.simulated_hours_per_wall_s > 0.0);
    assert_eq!(summary.sea_states, r.sea_states);
    assert_eq!(summary.settings.water_depth_m, s.settings.water_depth_m);
    assert_eq!(summary.drive, s.drive);
}

fn err_of(sea: &str, rest: &str, body: &str) -> String {
    let f = files(sea, rest, body);
    let e = study::load_study(&f.study)
        .expect_err("should fail")
        .to_string();
    assert!(
        e.contains("study.toml") || e.contains("sea.toml"),
        "no file named: {e}"
    );
    e
}

#[test]
fn error_cases_name_file_and_key() {
    let e = err_of(
        SEA,
        FLOAT,
        &study_body().replace("sea.toml", "missing.toml"),
    );
    assert!(
        e.contains("study.sea_states") && e.contains("missing.toml"),
        "{e}"
    );
    let e = err_of(
        SEA,
        FLOAT,
        &study_body().replace("realisations = 3", "realisations = 0"),
    );
    assert!(e.contains("study.realisations"), "{e}");
    let e = err_of(
        SEA,
        FLOAT,
        &study_body().replace("dt_s = 0.05", "dt_s = 0.5"),
    );
    assert!(e.contains("study.dt_s") && e.contains("Nyquist"), "{e}");
    let e = err_of(
        SEA,
        FLOAT,
        &study_body().replace("dt_s = 0.05", "dt_s = -1.0"),
    );
    assert!(e.contains("study.dt_s"), "{e}");
    let e = err_of(SEA, FLOAT, &format!("{}\nbogus_key = 1\n", study_body()));
    assert!(e.contains("bogus_key"), "{e}");
    let e = err_of(&SEA.replace("3000", "-5"), FLOAT, &study_body());
    assert!(
        e.contains("sea.toml") && e.contains("hours_per_year"),
        "{e}"
    );
    let e = err_of(
        &SEA.replace("3000", "0").replace("1000", "0"),
        FLOAT,
        &study_body(),
    );
    assert!(e.contains("sum to zero"), "{e}");
    let e = err_of(SEA, "", &study_body());
    assert!(e.contains("float"), "{e}");
    let e = err_of(
        SEA,
        "[float]\nradius_m = -0.3\ndraft_m = 0.5\n",
        &study_body(),
    );
    assert!(e.contains("float.radius_m"), "{e}");
    let e = err_of(
        SEA,
        FLOAT,
        &study_body().replace("ramp_s = 20.0", "ramp_s = 500.0"),
    );
    assert!(e.contains("study.ramp_s"), "{e}");
    let e = err_of(
        SEA,
        "[drive]\nkind = \"rao\"\nfile = \"nope.csv\"\n",
        &study_body(),
    );
    assert!(e.contains("drive.file"), "{e}");
}

#[test]
fn rao_table_interpolates_and_reports_line_and_column() {
    use wavepump::drive::RaoDrive;
    use wavepump::solve::stepper::DriveTerms;
    let p = Path::new("rao.csv");
    let ok = "freq_hz,magnitude_n_m,phase_rad\n0.1,1000,0\n0.2,500,1.0\n";
    let d = RaoDrive::parse(ok, p, DriveTerms::default()).unwrap();
    let h = Drive::Rao(d).transfer(0.15);
    assert!((h.norm() - 750.0).abs() < 1e-9 && (h.arg() - 0.5).abs() < 1e-12);
    let bad = "freq_hz,magnitude_n_m,phase_rad\n0.1,1000,0\n0.2,abc,1.0\n";
    let e = RaoDrive::parse(bad, p, DriveTerms::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("rao.csv:3") && e.contains("magnitude_n_m"),
        "{e}"
    );
    let bad = "freq_hz,magnitude_n_m,phase_rad\n0.2,1000,0\n0.1,5,1.0\n";
    let e = RaoDrive::parse(bad, p, DriveTerms::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("rao.csv:3") && e.contains("freq_hz"), "{e}");
}
