//! BEM drive: Capytaine NetCDF and WAMIT import, radiation memory (Cummins) against the
//! frequency domain, free decay against the convolution, refusals by name.

mod common;

use common::repo;
use realfft::num_complex::Complex;
use std::f64::consts::PI;
use std::path::PathBuf;
use wavepump::drive::bem::radiation::{impulse_response, FIT_TOLERANCE};
use wavepump::drive::bem::BemData;
use wavepump::drive::{BemDrive, Radiation};
use wavepump::pump::{Effects, FluidParams, Heads, Pump, PumpParams};
use wavepump::simulate::run_force_driven;
use wavepump::solve::DriveOptions;

const RHO: f64 = 1025.0;
const G: f64 = 9.81;

fn fixture(name: &str) -> PathBuf {
    repo(&format!("studies/data/bem/{name}"))
}

fn read(name: &str) -> BemData {
    BemData::read(&fixture(name), "Heave", RHO, G).unwrap()
}

/// A "pump" that is only a linear damper c (plus the piston's mass): no heads, negligible
/// orifice loss (0.5 m ports), end stops 20 m away.
fn damper(c_n_s_m: f64) -> Pump {
    let mut p = PumpParams::nrc_prototype();
    p.cylinder_length_m = 40.0;
    p.orifice_diameter_m = 0.5;
    p.orifice_coefficient = 1.0;
    p.viscous_damping_n_s_m = c_n_s_m;
    let mut fluid = FluidParams::fresh_water(10.0);
    fluid.gravity_m_s2 = G;
    Pump::new(
        p,
        fluid,
        Heads {
            inlet_head_m: 0.0,
            outlet_head_m: 0.0,
        },
        Effects::default(),
    )
}

#[test]
fn netcdf_and_wamit_give_the_same_coefficients() {
    for stem in ["lords-cove-float", "large-float"] {
        let nc = read(&format!("{stem}.nc"));
        let wa = read(&format!("{stem}.1"));
        assert_eq!(nc.omega_rad_s.len(), wa.omega_rad_s.len(), "{stem}");
        let b_max = nc.damping_n_s_m.iter().cloned().fold(0.0, f64::max);
        let x_max = nc.excitation.iter().map(|x| x.norm()).fold(0.0, f64::max);
        for (i, &w) in nc.omega_rad_s.iter().enumerate() {
            // WAMIT text: 7 significant digits (12.6e).
            assert!(
                (wa.omega_rad_s[i] / w - 1.0).abs() < 1e-6,
                "{stem} omega {w}"
            );
            assert!(
                (wa.added_mass_kg[i] / nc.added_mass_kg[i] - 1.0).abs() < 1e-6,
                "{stem} A at {w}"
            );
            assert!(
                (wa.damping_n_s_m[i] - nc.damping_n_s_m[i]).abs() < 1e-6 * b_max,
                "{stem} B at {w}"
            );
            assert!(
                (wa.excitation[i] - nc.excitation[i]).norm() < 1e-6 * x_max,
                "{stem} X at {w}: {} vs {}",
                wa.excitation[i],
                nc.excitation[i]
            );
        }
        assert!(
            (wa.stiffness_n_m / nc.stiffness_n_m - 1.0).abs() < 1e-6,
            "{stem} k"
        );
        let (a, b) = (wa.added_mass_inf_kg.unwrap(), nc.added_mass_inf_kg.unwrap());
        assert!((a / b - 1.0).abs() < 1e-6, "{stem} A_inf");
    }
}

/// Amplitude and phase of the steady response x = Re(X e^{i w t}) to a regular wave of unit
/// amplitude, simulated in the time domain (the stepper with the drive's body).
fn time_domain_response(drive: &BemDrive, pump: &Pump, omega: f64, dt: f64) -> Complex<f64> {
    let period = 2.0 * PI / omega;
    let body = drive.body(period);
    let fe = drive.transfer(omega / (2.0 * PI));
    let ramp = (8.0 * period).max(40.0);
    let measure = 8.0 * period;
    let settle = (8.0 * period).max(60.0);
    let n = ((ramp + settle + measure) / dt).round() as usize + 1;
    let ballast = pump.params.piston_mass_kg * pump.fluid.gravity_m_s2;
    let force: Vec<f64> = (0..n)
        .map(|j| {
            let t = j as f64 * dt;
            let r = if t < ramp {
                0.5 * (1.0 - (PI * t / ramp).cos())
            } else {
                1.0
            };
            r * (fe * Complex::from_polar(1.0, omega * t)).re + ballast
        })
        .collect();
    let run = run_force_driven(
        pump,
        &force,
        dt,
        &DriveOptions {
            terms: body.terms,
            memory: body.memory.as_ref(),
            ..DriveOptions::default()
        },
    );
    // Least squares x = a cos(w t) - b sin(w t) over whole periods at the end: X = a + i b.
    let start = n - (measure / dt).round() as usize;
    let (mut a, mut b, mut cc, mut ss, mut cs) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for s in &run.samples[start..] {
        let (c, si) = ((omega * s.time_s).cos(), -(omega * s.time_s).sin());
        a += s.position_m * c;
        b += s.position_m * si;
        cc += c * c;
        ss += si * si;
        cs += c * si;
    }
    let det = cc * ss - cs * cs;
    Complex::new((a * ss - b * cs) / det, (b * cc - a * cs) / det)
}

/// X = Fe / (k - w^2 (m + A(w)) + i w (B(w) + c)) at a BEM frequency.
fn frequency_domain_response(data: &BemData, i: usize, mass: f64, c: f64) -> Complex<f64> {
    let w = data.omega_rad_s[i];
    let z = Complex::new(
        data.stiffness_n_m - w * w * (mass + data.added_mass_kg[i]),
        w * (data.damping_n_s_m[i] + c),
    );
    data.excitation[i] / z
}

fn check_regular(stem: &str, c: f64, radiation: Radiation, dt: f64) {
    let data = read(&format!("{stem}.nc"));
    let pump = damper(c);
    let mass = data.mass_kg.unwrap();
    let drive = BemDrive::new(data.clone(), mass - pump.params.piston_mass_kg, radiation).unwrap();
    if let Some(f) = &drive.fit {
        eprintln!("{stem}: {:?}", f.report);
    }
    let n = data.omega_rad_s.len();
    let mut worst = (0.0f64, 0.0f64);
    for i in (0..n).step_by(3).chain([n - 1]) {
        let x_fd = frequency_domain_response(&data, i, mass, c);
        let x_td = time_domain_response(&drive, &pump, data.omega_rad_s[i], dt);
        let amp = x_td.norm() / x_fd.norm() - 1.0;
        let ph = (x_td / x_fd).arg();
        eprintln!(
            "{stem} {radiation:?} w {:.3}: |X| {:.5e} vs {:.5e} ({:+.4} %), phase {:+.4} rad",
            data.omega_rad_s[i],
            x_td.norm(),
            x_fd.norm(),
            100.0 * amp,
            ph
        );
        worst = (worst.0.max(amp.abs()), worst.1.max(ph.abs()));
    }
    assert!(
        worst.0 < 0.01 && worst.1 < 0.02,
        "{stem} {radiation:?}: worst amplitude {:.4}, phase {:.4} rad",
        worst.0,
        worst.1
    );
}

#[test]
fn memory_matches_the_frequency_domain_small_float() {
    check_regular("lords-cove-float", 1600.0, Radiation::Memory, 0.02);
}

#[test]
fn constant_coefficients_match_the_frequency_domain_small_float() {
    check_regular("lords-cove-float", 1600.0, Radiation::Constant, 0.02);
}

#[test]
fn memory_matches_the_frequency_domain_large_float() {
    check_regular("large-float", 20_000.0, Radiation::Memory, 0.02);
}

#[test]
fn constant_coefficients_match_the_frequency_domain_large_float() {
    check_regular("large-float", 20_000.0, Radiation::Constant, 0.02);
}

/// Free decay from x0 by the Cummins equation with the convolution of K(t) (from B(w), not
/// the state space) done directly: leapfrog at `h` with the trapezoid rule for the memory.
fn convolution_decay(
    data: &BemData,
    a_inf: f64,
    mass: f64,
    c: f64,
    x0: f64,
    h: f64,
    t_end: f64,
) -> Vec<f64> {
    let n = (t_end / h).round() as usize;
    let kern: Vec<f64> = (0..=n)
        .map(|i| impulse_response(&data.omega_rad_s, &data.damping_n_s_m, i as f64 * h))
        .collect();
    let m = mass + a_inf;
    let k = data.stiffness_n_m;
    let mut x = vec![0.0; n + 1];
    let mut v = vec![0.0; n + 1];
    x[0] = x0;
    let conv = |v: &[f64], i: usize| -> f64 {
        if i == 0 {
            return 0.0;
        }
        let mut s = 0.5 * (kern[i] * v[0] + kern[0] * v[i]);
        for j in 1..i {
            s += kern[i - j] * v[j];
        }
        s * h
    };
    // Velocity Verlet with the memory force lagged half a step (second order in h).
    let mut a = -(k * x[0]) / m;
    for i in 0..n {
        let v_half = v[i] + 0.5 * h * a;
        x[i + 1] = x[i] + h * v_half;
        // Implicit in v[i+1] only through c and K(0) h / 2: solve the linear equation.
        let mut vv = v.clone();
        vv[i + 1] = 0.0;
        let known = conv(&vv, i + 1);
        let lin = 0.5 * h * kern[0] * h;
        // v1 = v_half + h/2 * (-(k x1 + c v1 + known + lin/h * v1 ... ) / m)
        let num = v_half - 0.5 * h * (k * x[i + 1] + known) / m;
        let den = 1.0 + 0.5 * h * (c + lin / h) / m;
        v[i + 1] = num / den;
        a = -(k * x[i + 1] + c * v[i + 1] + known + lin / h * v[i + 1]) / m;
    }
    x
}

#[test]
fn free_decay_matches_the_impulse_response_convolution() {
    for (stem, c, x0) in [
        ("lords-cove-float", 50.0, 0.2),
        ("large-float", 2000.0, 0.5),
    ] {
        let data = read(&format!("{stem}.nc"));
        let mass = data.mass_kg.unwrap();
        let pump = damper(c);
        let drive = BemDrive::new(
            data.clone(),
            mass - pump.params.piston_mass_kg,
            Radiation::Memory,
        )
        .unwrap();
        let body = drive.body(8.0);
        let dt: f64 = 0.01;
        let t_end: f64 = 30.0;
        let n = (t_end / dt).round() as usize + 1;
        let ballast = pump.params.piston_mass_kg * pump.fluid.gravity_m_s2;
        let force = vec![ballast; n];
        let run = run_force_driven(
            &pump,
            &force,
            dt,
            &DriveOptions {
                terms: body.terms,
                memory: body.memory.as_ref(),
                x0_m: x0,
                ..DriveOptions::default()
            },
        );
        let h = 0.002;
        let a_inf = drive.fit.as_ref().unwrap().report.a_inf_kg;
        let reference = convolution_decay(&data, a_inf, mass, c, x0, h, t_end);
        let step = (dt / h).round() as usize;
        let mut worst = 0.0f64;
        for (j, s) in run.samples.iter().enumerate() {
            worst = worst.max((s.position_m - reference[j * step]).abs());
        }
        eprintln!(
            "{stem}: free decay max |x - x_conv| = {:.3e} m of x0 = {x0} m",
            worst
        );
        assert!(worst < 0.01 * x0, "{stem}: {worst} m");
    }
}

#[test]
fn state_space_fit_reproduces_the_impulse_response() {
    for stem in ["lords-cove-float", "large-float"] {
        let data = read(&format!("{stem}.nc"));
        let drive = BemDrive::new(data.clone(), 100.0, Radiation::Memory).unwrap();
        let fit = drive.fit.as_ref().unwrap();
        assert!(fit.report.impulse_rel_l2_error <= FIT_TOLERANCE);
        // Between the fit's samples, against the closed form; and the closed form against a
        // fine trapezoid of (2/pi) B cos.
        let dt = fit.report.sample_dt_s;
        let (mut num, mut den) = (0.0, 0.0);
        let mut t = 0.37 * dt;
        while t < fit.report.t_end_s {
            let k = impulse_response(&data.omega_rad_s, &data.damping_n_s_m, t);
            let d = fit.state_space.impulse(t) - k;
            num += d * d;
            den += k * k;
            t += dt;
        }
        let err = (num / den).sqrt();
        eprintln!(
            "{stem}: order {}, K(t) error at the samples {:.4}, between them {:.4}",
            fit.report.order, fit.report.impulse_rel_l2_error, err
        );
        assert!(err <= 1.5 * FIT_TOLERANCE, "{stem}: {err}");
        for t in [0.0, 0.5, 2.0, 7.0] {
            let k = impulse_response(&data.omega_rad_s, &data.damping_n_s_m, t);
            let w = &data.omega_rad_s;
            let b = &data.damping_n_s_m;
            let mut trap = 0.0;
            let fine = 200;
            let mut prev = (0.0, 0.0);
            for (&wi, &bi) in w.iter().zip(b) {
                let (w0, b0) = prev;
                for s in 1..=fine {
                    let u0 = (s - 1) as f64 / fine as f64;
                    let u1 = s as f64 / fine as f64;
                    let (wa, wb) = (w0 + u0 * (wi - w0), w0 + u1 * (wi - w0));
                    let (ba, bb) = (b0 + u0 * (bi - b0), b0 + u1 * (bi - b0));
                    trap += 0.5 * (ba * (wa * t).cos() + bb * (wb * t).cos()) * (wb - wa);
                }
                prev = (wi, bi);
            }
            let trap = 2.0 / PI * trap;
            let scale = impulse_response(w, b, 0.0);
            assert!(
                (k - trap).abs() < 1e-4 * scale,
                "{stem} K({t}) {k} vs {trap}"
            );
        }
    }
}

/// The Lord's Cove study with its `[float]` replaced by `[drive] kind = "bem"` + `drive`, the
/// water depth set to `depth` and `regular` in place of its `[regular]` table.
fn bem_study(dir: &tempfile::TempDir, drive: &str, depth: f64, regular: &str) -> PathBuf {
    let base = std::fs::read_to_string(repo("studies/lords-cove.toml")).unwrap();
    let (head, rest) = base.split_once("[float]").unwrap();
    let (_, study) = rest.split_once("[study]").unwrap();
    let (study, _) = study.split_once("[regular]").unwrap();
    let study = study
        .replace("water_depth_m = 20.0", &format!("water_depth_m = {depth}"))
        .replace(
            "\"../sea-states/lords-cove.toml\"",
            &format!("\"{}\"", repo("sea-states/lords-cove.toml").display()),
        );
    let text = format!("{head}[drive]\nkind = \"bem\"\n{drive}\n[study]{study}\n{regular}\n");
    common::temp_file(dir, "study.toml", &text)
}

fn load_err(path: &std::path::Path) -> String {
    format!(
        "{:#}",
        wavepump::study::load_study(path).map(|_| ()).unwrap_err()
    )
}

#[test]
fn a_bem_study_loads_and_bad_files_are_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let nc = fixture("lords-cove-float.nc");
    let good = format!(
        "file = \"{}\"\ndof = \"Heave\"\nradiation = \"memory\"",
        nc.display()
    );
    let s = wavepump::study::load_study(&bem_study(&dir, &good, 20.0, "")).unwrap();
    assert_eq!(s.drive.kind(), "bem");
    // End to end: memory and constant coefficients give the same year for this small float
    // (its radiation damping is 1-20 N s/m against the pump's 1600).
    let q_mem = wavepump::study::run::run_study(&s, false)
        .unwrap()
        .year
        .mean_flow_m3_s;
    let constant = good.replace("\"memory\"", "\"constant\"");
    let s = wavepump::study::load_study(&bem_study(&dir, &constant, 20.0, "")).unwrap();
    let q_const = wavepump::study::run::run_study(&s, false)
        .unwrap()
        .year
        .mean_flow_m3_s;
    eprintln!("year's mean flow: memory {q_mem:.6e}, constant {q_const:.6e} m^3/s");
    assert!(
        q_mem > 1e-4 && (q_mem / q_const - 1.0).abs() < 0.01,
        "{q_mem} vs {q_const}"
    );
    // Wrong depth.
    let e = load_err(&bem_study(&dir, &good, 30.0, ""));
    assert!(
        e.contains("study.water_depth_m") && e.contains("20") && e.contains("lords-cove-float.nc"),
        "{e}"
    );
    // Wrong density.
    let dens = format!("{good}\nwater_density_kg_m3 = 1000.0");
    let e = load_err(&bem_study(&dir, &dens, 20.0, ""));
    assert!(
        e.contains("drive.water_density_kg_m3") && e.contains("1025"),
        "{e}"
    );
    // No heave dof.
    let surge = format!(
        "file = \"{}\"\ndof = \"Heave\"\nradiation = \"constant\"",
        repo("tests/data/bem/surge-only.nc").display()
    );
    let e = load_err(&bem_study(&dir, &surge, 20.0, ""));
    assert!(
        e.contains("surge-only.nc") && e.contains("Heave") && e.contains("radiating_dof"),
        "{e}"
    );
    // A regular wave outside the BEM range.
    let e = load_err(&bem_study(
        &dir,
        &good,
        20.0,
        "[regular]\nheights_m = [1.0]\nperiods_s = [40.0]",
    ));
    assert!(
        e.contains("regular.periods_s[0]") && e.contains("outside the BEM range"),
        "{e}"
    );
    // WAMIT without a mass.
    let wamit = format!(
        "file = \"{}\"\ndof = \"Heave\"\nradiation = \"constant\"",
        fixture("lords-cove-float.1").display()
    );
    let e = load_err(&bem_study(&dir, &wamit, 20.0, ""));
    assert!(e.contains("drive.mass_kg") && e.contains("required"), "{e}");
}

#[test]
fn truncated_files_are_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    // A NetCDF file cut in half.
    let bytes = std::fs::read(fixture("lords-cove-float.nc")).unwrap();
    let cut = dir.path().join("cut.nc");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let e = BemData::read(&cut, "Heave", RHO, G)
        .unwrap_err()
        .to_string();
    assert!(e.contains("cut.nc"), "{e}");
    // A WAMIT .3 missing its last periods, and a .1 line cut short.
    for ext in ["1", "3", "hst"] {
        std::fs::copy(
            fixture(&format!("lords-cove-float.{ext}")),
            dir.path().join(format!("w.{ext}")),
        )
        .unwrap();
    }
    let three = std::fs::read_to_string(dir.path().join("w.3")).unwrap();
    let lines: Vec<&str> = three.lines().collect();
    std::fs::write(dir.path().join("w.3"), lines[..lines.len() - 3].join("\n")).unwrap();
    let e = BemData::read(&dir.path().join("w.1"), "Heave", RHO, G)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("w.3") && e.contains("PER") && e.contains("truncated"),
        "{e}"
    );
    let one = std::fs::read_to_string(dir.path().join("w.1")).unwrap();
    let mut lines: Vec<String> = one.lines().map(String::from).collect();
    let last = lines.len() - 1;
    lines[last] = lines[last]
        .split_whitespace()
        .take(3)
        .collect::<Vec<_>>()
        .join(" ");
    std::fs::write(dir.path().join("w.1"), lines.join("\n")).unwrap();
    let e = BemData::read(&dir.path().join("w.1"), "Heave", RHO, G)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("w.1") && e.contains(&format!(":{}:", last + 1)),
        "{e}"
    );
}

#[test]
fn plain_float_defaults_are_close_to_bem() {
    // The Lord's Cove float (r 0.3 m, T 0.5 m) in 20 m at the default reference period 8 s:
    // the table defaults (deep water) against the committed Capytaine run (20 m).
    let data = read("lords-cove-float.nc");
    let fl =
        wavepump::drive::Float::new(0.3, 0.5, None, None, None, 8.0, 20.0, RHO, G, 1.83).unwrap();
    let w = 2.0 * PI / 8.0;
    let (a, b) = (data.added_mass_at(w), data.damping_at(w));
    let (ea, eb) = (
        fl.added_mass_kg / a - 1.0,
        fl.radiation_damping_n_s_m / b - 1.0,
    );
    eprintln!(
        "defaults at 8 s: A {:.2} kg vs BEM {a:.2} ({:+.1} %), B {:.3} vs {b:.3} N s/m ({:+.1} %)",
        fl.added_mass_kg,
        100.0 * ea,
        fl.radiation_damping_n_s_m,
        100.0 * eb
    );
    assert!(ea.abs() < 0.02, "added mass {ea}");
    assert!(eb.abs() < 0.03, "damping {eb}");
    // Across the BEM range (each period as the reference): stated accuracy in docs/study.md.
    let mut worst = (0.0f64, 0.0f64);
    for (i, &w) in data.omega_rad_s.iter().enumerate() {
        let t = 2.0 * PI / w;
        if !(3.0..=20.0).contains(&t) {
            continue;
        }
        let fl =
            wavepump::drive::Float::new(0.3, 0.5, None, None, None, t, 20.0, RHO, G, 1.83).unwrap();
        worst.0 = worst
            .0
            .max((fl.added_mass_kg / data.added_mass_kg[i] - 1.0).abs());
        worst.1 = worst.1.max(
            (fl.radiation_damping_n_s_m - data.damping_n_s_m[i]).abs()
                / data.damping_n_s_m[i].max(1e-9),
        );
    }
    eprintln!(
        "worst over Tp 3-20 s: A {:.1} %, B {:.1} %",
        100.0 * worst.0,
        100.0 * worst.1
    );
    assert!(worst.0 < 0.02 && worst.1 < 0.02, "{worst:?}");
}

// ---------------------------------------------------------------------------------------
// Files from the wild (issue 22): tests/data/bem/make_wild.py wrote each layout from the same
// Capytaine body; each must give that body's coefficients.

fn wild(name: &str) -> PathBuf {
    repo(&format!("tests/data/bem/{name}"))
}

fn opts(dof: &str) -> wavepump::drive::bem::BemOptions {
    wavepump::drive::bem::BemOptions::new(dof, RHO, G)
}

fn read_wild(name: &str, o: &wavepump::drive::bem::BemOptions) -> BemData {
    BemData::read_with(&wild(name), o).unwrap_or_else(|e| panic!("{name}: {e:#}"))
}

fn wild_err(path: &std::path::Path, o: &wavepump::drive::bem::BemOptions) -> String {
    match BemData::read_with(path, o) {
        Ok(_) => panic!("{} loaded", path.display()),
        Err(e) => format!("{e:#}"),
    }
}

/// `got` has the coefficients of `want` to `tol` relative (A, k, A_inf each; B, X against
/// their peaks; omega 1e-6 relative: WAMIT's 7 digits).
fn same_coefficients(what: &str, got: &BemData, want: &BemData, tol: f64) {
    assert_eq!(got.omega_rad_s.len(), want.omega_rad_s.len(), "{what}");
    let b_max = want.damping_n_s_m.iter().cloned().fold(0.0, f64::max);
    let x_max = want.excitation.iter().map(|x| x.norm()).fold(0.0, f64::max);
    for (i, &w) in want.omega_rad_s.iter().enumerate() {
        assert!(
            (got.omega_rad_s[i] / w - 1.0).abs() < 1e-6,
            "{what} omega {w}"
        );
        assert!(
            (got.added_mass_kg[i] / want.added_mass_kg[i] - 1.0).abs() < tol,
            "{what} A at {w}: {} vs {}",
            got.added_mass_kg[i],
            want.added_mass_kg[i]
        );
        assert!(
            (got.damping_n_s_m[i] - want.damping_n_s_m[i]).abs() < tol * b_max,
            "{what} B at {w}: {} vs {}",
            got.damping_n_s_m[i],
            want.damping_n_s_m[i]
        );
        assert!(
            (got.excitation[i] - want.excitation[i]).norm() < tol * x_max,
            "{what} X at {w}: {} vs {}",
            got.excitation[i],
            want.excitation[i]
        );
    }
    assert!(
        (got.stiffness_n_m / want.stiffness_n_m - 1.0).abs() < tol,
        "{what} k"
    );
    if let (Some(a), Some(b)) = (got.added_mass_inf_kg, want.added_mass_inf_kg) {
        assert!((a / b - 1.0).abs() < tol, "{what} A_inf {a} vs {b}");
    }
}

#[test]
fn every_wild_layout_gives_the_coefficients_of_the_capytaine_file() {
    let nc = read("lords-cove-float.nc");
    let o = opts("Heave");
    // WAMIT with header lines and ULEN 2 m from its .out; frequencies (IPEROUT 2) from its .out.
    let hdr = read_wild("wamit-header.1", &o);
    same_coefficients("wamit-header", &hdr, &nc, 1e-6);
    let notes = hdr.notices.join("; ");
    assert!(
        notes.contains("header lines skipped: wamit-header.1 2 (`WAMIT Numeric Output")
            && notes.contains("wamit-header.3 1")
            && notes.contains("ULEN 2 m (from ")
            && notes.contains("periods in the first column (from "),
        "{notes}"
    );
    // The .out's gravity and depth are the file's, checked by a study like a NetCDF's.
    assert_eq!(hdr.gravity_m_s2, Some(9.81));
    assert_eq!(hdr.water_depth_m, Some(20.0));
    let freq = read_wild("wamit-freq.1", &o);
    same_coefficients("wamit-freq", &freq, &nc, 1e-6);
    assert!(freq
        .notices
        .join(" ")
        .contains("frequencies in the first column"));
    // BEMIO .h5 (normalised by rho, g, omega; e^{+iwt}): exact but for the float arithmetic.
    let h5 = read_wild("bemio.h5", &o);
    same_coefficients("bemio.h5", &h5, &nc, 1e-12);
    assert_eq!(
        (h5.density_kg_m3, h5.gravity_m_s2, h5.water_depth_m),
        (Some(RHO), Some(G), Some(20.0))
    );
    // Capytaine files over `period` (omega kept beside it) and `freq` (no omega variable).
    for name in ["period-coord.nc", "freq-coord.nc"] {
        same_coefficients(name, &read_wild(name, &o), &nc, 1e-12);
    }
    // Without its .out, the ULEN-2 file needs the key; ULEN 1 would be wrong by 2^3.
    let dir = tempfile::tempdir().unwrap();
    for ext in ["1", "3", "hst"] {
        std::fs::copy(
            wild(&format!("wamit-header.{ext}")),
            dir.path().join(format!("h.{ext}")),
        )
        .unwrap();
    }
    let h = dir.path().join("h.1");
    let plain = BemData::read_with(&h, &o).unwrap();
    assert!((plain.added_mass_kg[0] / nc.added_mass_kg[0] - 0.125).abs() < 1e-6);
    assert!(plain.notices.join(" ").contains("ULEN 1 m (default"));
    let mut keyed = o.clone();
    keyed.length_scale_m = Some(2.0);
    same_coefficients(
        "length_scale_m",
        &BemData::read_with(&h, &keyed).unwrap(),
        &nc,
        1e-6,
    );
    // A key that contradicts the .out file is refused, naming both.
    std::fs::copy(wild("wamit-header.out"), dir.path().join("h.out")).unwrap();
    keyed.length_scale_m = Some(1.0);
    let e = wild_err(&h, &keyed);
    assert!(
        e.contains("drive.length_scale_m") && e.contains("h.out"),
        "{e}"
    );
    let mut periods = o.clone();
    periods.period_output = Some(false);
    let e = wild_err(&h, &periods);
    assert!(e.contains("drive.wamit_period_output"), "{e}");
    // WAMIT-only keys on a NetCDF file are refused.
    let e = wild_err(&fixture("lords-cove-float.nc"), &periods);
    assert!(
        e.contains("drive.wamit_period_output") && e.contains("WAMIT"),
        "{e}"
    );
}

#[test]
fn two_body_files_need_a_body_and_give_its_coefficients() {
    let mut o = opts("Heave");
    for name in ["two-body.nc", "two-body.1", "two-body.h5"] {
        let e = wild_err(&wild(name), &o);
        assert!(
            e.contains(name) && e.contains("drive.body") && e.contains("2 bodies"),
            "{e}"
        );
    }
    o.body = Some(3);
    let e = wild_err(&wild("two-body.nc"), &o);
    assert!(
        e.contains("body 3") && e.contains("`big`") && e.contains("`small`"),
        "{e}"
    );
    for body in [1, 2] {
        o.body = Some(body);
        let nc = read_wild("two-body.nc", &o);
        let notes = nc.notices.join("; ");
        assert!(
            notes.contains(&format!("body {body} of 2"))
                && notes.contains("held fixed")
                && notes.contains("coupling terms with the dof dropped"),
            "{notes}"
        );
        // The other body's heave is named as the dropped coupling.
        let other = if body == 1 {
            "small__Heave"
        } else {
            "big__Heave"
        };
        assert!(notes.contains(other), "{notes}");
        same_coefficients(
            &format!("two-body.1 body {body}"),
            &read_wild("two-body.1", &o),
            &nc,
            1e-6,
        );
        same_coefficients(
            &format!("two-body.h5 body {body}"),
            &read_wild("two-body.h5", &o),
            &nc,
            1e-12,
        );
    }
    // The file's inertia of body 2 is its own (the coarse-meshed Lord's Cove float, within
    // 3 % of the fine mesh's displaced mass).
    o.body = Some(2);
    let small = read_wild("two-body.nc", &o).mass_kg.unwrap();
    let fine = read("lords-cove-float.nc").mass_kg.unwrap();
    assert!((small / fine - 1.0).abs() < 0.03, "{small} vs {fine}");
}

/// The float on a linear damper, memory and constant radiation, against the frequency domain
/// within 0.5 % and 0.01 rad (the wild layouts).
fn check_regular_data(what: &str, data: &BemData, mass: f64, c: f64) {
    let pump = damper(c);
    for radiation in [Radiation::Memory, Radiation::Constant] {
        let drive =
            BemDrive::new(data.clone(), mass - pump.params.piston_mass_kg, radiation).unwrap();
        let n = data.omega_rad_s.len();
        let mut worst = (0.0f64, 0.0f64);
        for i in (0..n).step_by(3).chain([n - 1]) {
            let x_fd = frequency_domain_response(data, i, mass, c);
            let x_td = time_domain_response(&drive, &pump, data.omega_rad_s[i], 0.02);
            let amp = x_td.norm() / x_fd.norm() - 1.0;
            worst = (
                worst.0.max(amp.abs()),
                worst.1.max((x_td / x_fd).arg().abs()),
            );
        }
        eprintln!(
            "{what} {radiation:?}: worst amplitude {:.4} %, phase {:.4} rad",
            100.0 * worst.0,
            worst.1
        );
        assert!(
            worst.0 < 0.005 && worst.1 < 0.01,
            "{what} {radiation:?}: worst amplitude {:.4}, phase {:.4} rad",
            worst.0,
            worst.1
        );
    }
}

#[test]
fn wild_layouts_match_the_frequency_domain_on_a_damper() {
    let mass = read("lords-cove-float.nc").mass_kg.unwrap();
    let o = opts("Heave");
    check_regular_data(
        "wamit-header.1",
        &read_wild("wamit-header.1", &o),
        mass,
        1600.0,
    );
    check_regular_data("bemio.h5", &read_wild("bemio.h5", &o), mass, 1600.0);
    let mut o2 = o.clone();
    o2.body = Some(2);
    let small = read_wild("two-body.1", &o2);
    let small_mass = read_wild("two-body.nc", &o2).mass_kg.unwrap();
    check_regular_data("two-body.1 body 2", &small, small_mass, 1600.0);
}

#[test]
fn non_finite_rows_at_the_ends_are_dropped_and_inside_refused_by_name() {
    let nc = read("lords-cove-float.nc");
    let o = opts("Heave");
    let nan = read_wild("nan-rows.nc", &o);
    let notes = nan.notices.join("; ");
    assert!(
        notes.contains("2 rows with non-finite values at the ends")
            && notes.contains("0.2000")
            && notes.contains("0.4000"),
        "{notes}"
    );
    assert_eq!(nan.omega_rad_s, nc.omega_rad_s[2..].to_vec());
    assert_eq!(nan.added_mass_kg, nc.added_mass_kg[2..].to_vec());
    // A NaN inside the range (WAMIT text, damping of the 10th period) is refused by name.
    let dir = tempfile::tempdir().unwrap();
    for ext in ["1", "3", "hst"] {
        std::fs::copy(
            fixture(&format!("lords-cove-float.{ext}")),
            dir.path().join(format!("n.{ext}")),
        )
        .unwrap();
    }
    let one = dir.path().join("n.1");
    let text = std::fs::read_to_string(&one).unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let mut cells: Vec<String> = lines[10].split_whitespace().map(String::from).collect();
    cells[4] = "NaN".into();
    lines[10] = cells.join(" ");
    std::fs::write(&one, lines.join("\n")).unwrap();
    let e = wild_err(&one, &o);
    assert!(
        e.contains("n.1") && e.contains("radiation_damping") && e.contains("not finite at omega"),
        "{e}"
    );
}

/// The damping of the (3, 3) rows of a WAMIT `.1` text (the 5th column), with their lines.
fn wamit_damping(text: &str) -> Vec<(usize, f64)> {
    text.lines()
        .enumerate()
        .filter_map(|(i, l)| {
            let c: Vec<f64> = l
                .split_whitespace()
                .map(|t| t.parse().ok())
                .collect::<Option<Vec<f64>>>()?;
            (c.len() == 5 && c[0] > 0.0).then(|| (i, c[4]))
        })
        .collect()
}

#[test]
fn negative_damping_past_the_peak_is_clipped_or_capped_and_refused_below_it() {
    let nc = read("lords-cove-float.nc");
    let o = opts("Heave");
    // No cap: the three negative values (-0.2 %, -1 %, -2 % of the peak) past the peak are
    // clipped to 0, with a notice giving the share of the band.
    let neg = read_wild("negative-damping.1", &o);
    let n = neg.omega_rad_s.len();
    assert_eq!(&neg.damping_n_s_m[n - 3..], &[0.0, 0.0, 0.0]);
    assert_eq!(neg.clipped_damping_rad_s.len(), 3);
    let notes = neg.notices.join("; ");
    assert!(
        notes.contains("negative past its peak at 3 of 41 frequencies")
            && notes.contains("% of the band")
            && notes.contains("clipped to 0"),
        "{notes}"
    );
    // A cap below them drops them instead: the rest is the Capytaine file's.
    let mut capped = o.clone();
    capped.caps.max_rad_s = Some(10.6);
    let cut = read_wild("negative-damping.1", &capped);
    assert!(cut.clipped_damping_rad_s.is_empty());
    assert_eq!(cut.omega_rad_s.len(), n - 3);
    assert!(cut
        .notices
        .join(" ")
        .contains("3 frequencies outside 0 to 10.6 rad/s"));
    assert!((cut.damping_n_s_m[n - 4] / nc.damping_n_s_m[n - 4] - 1.0).abs() < 1e-5);
    // A cap that keeps a negative value is refused: the user asked for that range.
    capped.caps.max_rad_s = Some(11.8);
    let e = wild_err(&wild("negative-damping.1"), &capped);
    assert!(
        e.contains("radiation_damping") && e.contains("negative at omega"),
        "{e}"
    );
    // A lower cap drops the low frequencies.
    let mut low = o.clone();
    low.caps.min_rad_s = Some(1.0);
    let lo = read_wild("negative-damping.1", &low);
    assert!(lo.omega_rad_s[0] >= 1.0 && lo.omega_rad_s.len() == n - 4);
    // Negative damping below the peak is refused even without a cap.
    let dir = tempfile::tempdir().unwrap();
    for ext in ["1", "3", "hst"] {
        std::fs::copy(
            wild(&format!("negative-damping.{ext}")),
            dir.path().join(format!("d.{ext}")),
        )
        .unwrap();
    }
    let one = dir.path().join("d.1");
    let text = std::fs::read_to_string(&one).unwrap();
    let rows = wamit_damping(&text);
    // The .1 rows run by increasing period: the 6th from the end is omega 1.25 rad/s.
    let (line, _) = rows[rows.len() - 6];
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let mut cells: Vec<String> = lines[line].split_whitespace().map(String::from).collect();
    cells[4] = "-1.0e-2".into();
    lines[line] = cells.join(" ");
    std::fs::write(&one, lines.join("\n")).unwrap();
    let e = wild_err(&one, &o);
    assert!(
        e.contains("d.1") && e.contains("radiation_damping") && e.contains("below the peak"),
        "{e}"
    );
}

#[test]
fn a_study_reads_the_new_keys_and_refuses_clipped_damping_in_the_wave_band() {
    let dir = tempfile::tempdir().unwrap();
    let two = format!(
        "file = \"{}\"\ndof = \"Heave\"\nradiation = \"constant\"",
        wild("two-body.nc").display()
    );
    let e = load_err(&bem_study(&dir, &two, 20.0, ""));
    assert!(e.contains("drive.body") && e.contains("two-body.nc"), "{e}");
    let s = wavepump::study::load_study(&bem_study(&dir, &format!("{two}\nbody = 2"), 20.0, ""))
        .unwrap();
    let wavepump::drive::Drive::Bem(b) = &s.drive else {
        panic!("not a BEM drive")
    };
    let line = b.summary_line();
    assert!(
        line.contains("body 2 of 2 (`small`)") && line.contains("held fixed"),
        "{line}"
    );
    // The clipped tail of negative-damping.1 (from 11 rad/s) holds no sea state's energy.
    let neg = format!(
        "file = \"{}\"\ndof = \"Heave\"\nradiation = \"memory\"\nmass_kg = 140.0",
        wild("negative-damping.1").display()
    );
    let s = wavepump::study::load_study(&bem_study(&dir, &neg, 20.0, "")).unwrap();
    let wavepump::drive::Drive::Bem(b) = &s.drive else {
        panic!("not a BEM drive")
    };
    assert!(b.summary_line().contains("clipped to 0"));
    // Negative damping from just past the peak on is in the wave band: refused by name.
    for ext in ["1", "3", "hst"] {
        std::fs::copy(
            wild(&format!("negative-damping.{ext}")),
            dir.path().join(format!("band.{ext}")),
        )
        .unwrap();
    }
    let one = dir.path().join("band.1");
    let text = std::fs::read_to_string(&one).unwrap();
    let rows = wamit_damping(&text);
    let peak = rows
        .iter()
        .enumerate()
        .max_by(|a, b| a.1 .1.total_cmp(&b.1 .1))
        .unwrap()
        .0;
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    // Rows by increasing period: those before the peak's are past it in frequency.
    for &(line, _) in &rows[..peak] {
        let mut cells: Vec<String> = lines[line].split_whitespace().map(String::from).collect();
        cells[4] = format!("{:e}", -0.05 * rows[peak].1);
        lines[line] = cells.join(" ");
    }
    std::fs::write(&one, lines.join("\n")).unwrap();
    let band = format!(
        "file = \"{}\"\ndof = \"Heave\"\nradiation = \"constant\"\nmass_kg = 140.0",
        one.display()
    );
    let e = load_err(&bem_study(&dir, &band, 20.0, ""));
    assert!(
        e.contains("drive.file") && e.contains("negative damping inside the wave band"),
        "{e}"
    );
    // The frequency caps and WAMIT keys are range-checked by name.
    let e = load_err(&bem_study(
        &dir,
        &format!("{neg}\nmax_frequency_rad_s = 0.0"),
        20.0,
        "",
    ));
    assert!(e.contains("drive.max_frequency_rad_s"), "{e}");
    let e = load_err(&bem_study(
        &dir,
        &format!("{neg}\nlength_scale_m = -1.0"),
        20.0,
        "",
    ));
    assert!(e.contains("drive.length_scale_m"), "{e}");
}

// Issue 18: every value read from a BEM file inside the documented ranges, and declared sizes
// bounded before anything is allocated. These pass through `BemData::read` as on main.

/// A copy of the Lord's Cove WAMIT files in `dir` as `v.*`, with `edit(ext, text)` applied.
fn wamit_copy(dir: &std::path::Path, edit: impl Fn(&str, &str) -> String) -> PathBuf {
    for ext in ["1", "3", "hst"] {
        let text = std::fs::read_to_string(fixture(&format!("lords-cove-float.{ext}"))).unwrap();
        std::fs::write(dir.join(format!("v.{ext}")), edit(ext, &text)).unwrap();
    }
    dir.join("v.1")
}

/// `text` with the numbers of column `col` (0-based) of every line multiplied by `factor`.
fn scale_column(text: &str, col: usize, factor: f64) -> String {
    text.lines()
        .map(|l| {
            let mut c: Vec<String> = l.split_whitespace().map(String::from).collect();
            if let Some(v) = c.get(col).and_then(|t| t.parse::<f64>().ok()) {
                c[col] = format!("{:e}", v * factor);
            }
            c.join(" ")
        })
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn bem_values_outside_the_documented_ranges_are_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let cases: [(&str, usize, f64, &str); 4] = [
        ("3", 5, 1e12, "excitation_force"),
        ("1", 3, 1e12, "added_mass"),
        ("1", 4, 1e300, "radiation_damping"),
        ("hst", 2, 1e12, "hydrostatic_stiffness"),
    ];
    for (ext, col, factor, name) in cases {
        let one = wamit_copy(dir.path(), |e, t| {
            if e == ext {
                let t = scale_column(t, col, factor);
                // The .3's imaginary part too, so |X| is scaled.
                if ext == "3" {
                    scale_column(&t, 6, factor)
                } else {
                    t
                }
            } else {
                t.to_string()
            }
        });
        let e = match BemData::read(&one, "Heave", RHO, G) {
            Ok(_) => panic!("{name} x {factor:e} was accepted"),
            Err(e) => format!("{e:#}"),
        };
        assert!(e.contains(name) && e.contains("above"), "{name}: {e}");
    }
    // An inertia of 1e12 kg in a Capytaine file.
    let e = match BemData::read(&wild("inertia-1e12.nc"), "Heave", RHO, G) {
        Ok(_) => panic!("an inertia of 1e12 kg was accepted"),
        Err(e) => format!("{e:#}"),
    };
    assert!(e.contains("inertia_matrix") && e.contains("1e7"), "{e}");
}

#[test]
fn declared_sizes_are_bounded_before_anything_is_read() {
    // 9 kB declaring 1e8 frequencies (chunked, nothing written): refused from its header.
    let e = match BemData::read(&wild("declared-1e8.nc"), "Heave", RHO, G) {
        Ok(_) => panic!("declared-1e8.nc loaded"),
        Err(e) => format!("{e:#}"),
    };
    assert!(
        e.contains("declared-1e8.nc") && e.contains("100000000") && e.contains("at most 10000"),
        "{e}"
    );
}

#[test]
fn rao_frequencies_and_phases_outside_their_ranges_are_refused_by_name() {
    use wavepump::drive::RaoDrive;
    use wavepump::solve::stepper::DriveTerms;
    let terms = DriveTerms {
        extra_mass_kg: 143.0,
        extra_damping_n_s_m: 0.0,
        stiffness_n_m: 2840.0,
    };
    let file = std::path::Path::new("rao.csv");
    let table = |last: &str| format!("freq_hz,magnitude_n_m,phase_rad\n0.05,2000.0,0.0\n{last}\n");
    assert!(RaoDrive::parse(&table("1.0,2000.0,-0.5"), file, terms).is_ok());
    for (last, col) in [
        ("1e12,2000.0,0.0", "freq_hz"),
        ("1.0,2000.0,1e300", "phase_rad"),
    ] {
        let e = match RaoDrive::parse(&table(last), file, terms) {
            Ok(_) => panic!("`{last}` was accepted"),
            Err(e) => e.to_string(),
        };
        assert!(
            e.contains("rao.csv") && e.contains(col) && e.contains("above"),
            "{e}"
        );
    }
}
