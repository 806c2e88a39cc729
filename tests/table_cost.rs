//! The cost of table mode (`docs/study.md`, "Cost of table mode"): each node's realisations
//! are set by what the study's year figures need, and the table meets its stated standard
//! errors. On a small parametric record (150 hourly JONSWAP records, 60 s realisations):
//! the reported standard errors are at or below their targets; two tables on independent
//! streams (two seeds) agree on the year's mean flow within 3 of their combined standard
//! errors (so the reported errors are not too small); a tighter target costs more
//! realisations and still meets its target; the simulation counts add up.

mod common;

use common::{study_table, STUDY_FLOAT, STUDY_PUMP};
use std::path::PathBuf;
use wavepump::study::record_study::run_record_study;
use wavepump::study::table::TableCheck;

/// 150 hourly records from 2030-01-01: Hs from 0.4 to 2.6 m and Tp from 4.5 to 10 s along two
/// incommensurate slow cycles, JONSWAP with the DNV gamma.
fn records_csv() -> String {
    let mut s = String::from("time,hs_m,tp_s\n");
    for i in 0..150 {
        let (d, h) = (1 + i / 24, i % 24);
        let a = (i as f64 / 19.0).sin();
        let b = (i as f64 / 11.0 + 1.0).cos();
        let hs = 1.5 + 1.1 * a;
        let tp = 7.25 + 1.75 * b + 0.5 * a;
        s.push_str(&format!("2030-01-{d:02}T{h:02}:00:00Z,{hs:.3},{tp:.3}\n"));
    }
    s
}

/// A table-mode study over [`records_csv`] with `seed` and the `[table]` lines `table`.
fn study(seed: u64, table: &str) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("h.csv"), records_csv()).unwrap();
    std::fs::write(
        dir.path().join("sea.toml"),
        "name = \"h\"\n[[records]]\nkind = \"csv\"\nfiles = [\"h.csv\"]\n",
    )
    .unwrap();
    let text = format!(
        "name = \"cost\"\n{STUDY_PUMP}{STUDY_FLOAT}{}evaluation = \"table\"\n[tank]\nvolume_m3 = 1.0\n[outputs]\nplots = false\n[table]\n{table}",
        study_table(1, 60.0, seed, 0.0002)
    );
    let p = dir.path().join("study.toml");
    std::fs::write(&p, text).unwrap();
    (dir, p)
}

/// The year's mean flow [m^3/s] and the check of a table-mode run.
fn run(seed: u64, table: &str) -> (f64, TableCheck) {
    let (_d, p) = study(seed, table);
    let st = wavepump::study::load_study(&p).unwrap();
    let r = run_record_study(&st, false).unwrap();
    let w: f64 = r.rows.iter().map(|x| x.duration_weight_s).sum();
    let q: f64 = r
        .rows
        .iter()
        .map(|x| x.duration_weight_s * x.mean_flow_m3_s)
        .sum::<f64>()
        / w;
    (q, r.summary.table_check.expect("table mode has a check"))
}

#[test]
fn the_node_allocation_meets_its_stated_error() {
    let keys =
        "flow_standard_error = 0.01\navailability_standard_error = 0.01\nmax_realisations = 64\n";
    let (q1, c1) = run(5, keys);
    let (q2, c2) = run(6, keys);
    for c in [&c1, &c2] {
        assert!(
            c.flow_standard_error.reached <= c.flow_standard_error.target,
            "{c:#?}"
        );
        let a = &c.availability_standard_error;
        assert!(a.reached <= a.target, "{a:?}");
        assert!(c.flow_standard_error.reached > 0.0, "{c:#?}");
        let n = &c.node_realisations;
        assert!(
            4 <= n.min && n.max <= 64 && f64::from(n.min) <= n.mean,
            "{n:?}"
        );
        // The counts add up: nodes at their realisations, the check at its streams.
        let s = &c.simulations;
        assert!(
            (s.nodes as f64 - n.mean * c.nodes as f64).abs() < 0.5,
            "{s:?} {n:?}"
        );
        assert_eq!(
            s.check,
            c.records_checked as u64 * u64::from(c.check_realisations)
        );
        assert_eq!(s.total, s.nodes + s.check + s.records_outside_table);
        assert!((2..=4).contains(&c.check_realisations));
    }
    // Independent streams: the difference of the two year means is noise of both tables
    // (their interpolation error is nearly the same on near-identical grids).
    let se = |c: &TableCheck, q: f64| c.flow_standard_error.reached * q;
    let combined = (se(&c1, q1).powi(2) + se(&c2, q2).powi(2)).sqrt();
    assert!(q1 != q2, "different seeds give different streams");
    assert!((q1 - q2).abs() <= 3.0 * combined, "{q1} {q2} {combined}");
    // A tighter target costs more realisations and still meets it.
    let (_, tight) = run(
        5,
        "flow_standard_error = 0.006\navailability_standard_error = 0.01\nmax_realisations = 256\n",
    );
    assert!(tight.passed, "{tight:#?}");
    assert!(tight.flow_standard_error.reached <= 0.006, "{tight:#?}");
    assert!(
        tight.simulations.nodes > c1.simulations.nodes,
        "{} vs {}",
        tight.simulations.nodes,
        c1.simulations.nodes
    );
}
