//! `wavepump study STUDY.toml [--out DIR]`.

use clap::Args;
use std::path::PathBuf;
use wavepump::study::record_study::{self, RecordStudyResult};
use wavepump::study::shard::{self, ShardOutcome, ShardSpec};
use wavepump::study::{self, output, run, Study};

/// Run a sea-state study: Monte Carlo over realisations of each sea state, regular-wave
/// curves, the Hs x Tp matrix and the year.
#[derive(Debug, Args)]
#[command(after_help = "Examples:
  wavepump study studies/lords-cove.toml
  wavepump study studies/lords-cove.toml --out results/lc
  wavepump study studies/lords-cove-bem.toml                 the float from a Capytaine file, radiation memory
  wavepump study studies/ndbc-jan-2018-records.toml          a record study (records.csv, tank, IEC)
  wavepump study studies/lords-cove.toml --shard 0/3 --out shards/   one third of the items
  wavepump study studies/lords-cove.toml --shard auto --out shards/  Slurm/AWS Batch array task
  wavepump merge out/lords-cove shards/                      the one-machine outputs from the shards

A scatter study writes DIR/sea_states.csv, matrix_flow.csv, matrix_power.csv, regular.csv,
sample_timeseries.csv, the IEC TS 62600-100 matrices iec_*.csv, summary.json and the plots
matrix_flow, regular_flow, regular_power, sample_timeseries (PNG + SVG).
A record study ([[records]] in its sea-state file) writes DIR/records.csv (one row per record),
flow_duration.csv, shortfall_episodes.csv, monthly.csv, iec_*.csv, summary.json (availability,
shortfall episodes, shore tank, months) and the plots record_flow, flow_duration, tank_level,
shortfall_durations, monthly_availability.
Both write DIR/report.html (the figures, plots and inputs on one page) and the manifest
.wavepump-manifest.json. DIR defaults to out/<study name>.")]
pub struct StudyArgs {
    /// The study file (TOML; see docs/study.md).
    pub study: PathBuf,
    /// Output directory (default: out/<study name>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Evaluate only shard I of N (0-based, e.g. 0/4) and write DIR/shard-I-of-N.json for
    /// `wavepump merge`; `auto` reads Slurm or AWS Batch array variables.
    #[arg(long, value_name = "I/N|auto")]
    pub shard: Option<String>,
    /// N for `--shard auto` on AWS Batch (Slurm gives SLURM_ARRAY_TASK_COUNT; a different
    /// value, or an I/N that disagrees with the array variables, is refused naming both).
    #[arg(long, value_name = "N", requires = "shard")]
    pub shard_count: Option<usize>,
}

pub fn run(args: StudyArgs) -> anyhow::Result<()> {
    let st = study::load_study(&args.study)?;
    let out =
        wavepump::report::output::out_or_default(args.out, &args.study, &st.name, st.name.clone())?;
    if let Some(text) = &args.shard {
        let spec = ShardSpec::resolve(text, args.shard_count, &|k| std::env::var(k).ok())?;
        let n = shard::item_count(&st);
        let r = spec.range(n);
        match shard::run_shard(&st, spec, &out, true)? {
            ShardOutcome::Written(p) => println!(
                "{}: shard {}/{}: items {}..{} of {n}; wrote {}",
                st.name,
                spec.index,
                spec.count,
                r.start,
                r.end,
                p.display()
            ),
            ShardOutcome::AlreadyFinished(p) => println!(
                "{}: shard {}/{} already finished ({}): not redone",
                st.name,
                spec.index,
                spec.count,
                p.display()
            ),
        }
        return Ok(());
    }
    // Shards share their folder between processes (above); a whole study writes its folder
    // as a transaction (checked before the run, swapped in at the end), never holding an
    // input.
    let folder = wavepump::report::OutputFolder::begin_for(&out, &st.input_files())?;
    if st.sea_states.records.is_some() {
        let r = record_study::run_record_study(&st, true)?;
        record_study::write_record_study(&st, &r, folder.path())?;
        folder.commit()?;
        print_record_summary(&st, &r);
        println!("wrote {}", out.display());
        return match &r.summary.table_check {
            Some(c) if !c.passed => Err(anyhow::anyhow!(
                "the table check did not pass (outputs written, flagged in summary.json and report.html): {}",
                c.flags.join("; ")
            )),
            _ => Ok(()),
        };
    }
    let result = run::run_study(&st, true)?;
    output::write_study(&st, &result, folder.path())?;
    folder.commit()?;
    print_scatter_summary(&st, &result);
    println!("wrote {}", out.display());
    Ok(())
}

/// The terminal summary of a scatter study.
pub fn print_scatter_summary(st: &Study, result: &run::StudyResult) {
    println!(
        "{}: {} sea states x {} realisations of {} s at dt {} s ({})",
        st.name,
        st.sea_states.sea_states.len(),
        st.settings.realisations,
        st.settings.duration_s,
        st.settings.dt_s,
        st.drive.kind()
    );
    if let wavepump::drive::Drive::Bem(b) = &st.drive {
        println!("{}", b.summary_line());
    }
    let w = result
        .sea_states
        .iter()
        .map(|s| s.name.chars().count())
        .max()
        .unwrap_or(9)
        .clamp(9, 60);
    println!(
        "{:<w$} {:>6} {:>5} {:>7} {:>16} {:>8} {:>8} {:>9} {:>7}",
        "sea state",
        "Hs m",
        "Tp s",
        "h/yr",
        "flow L/s (95%)",
        "power W",
        "Fpk90 N",
        "pmin kPa",
        "imp/h"
    );
    for s in &result.sea_states {
        println!(
            "{:<w$} {:>6.2} {:>5.1} {:>7.0} {:>8.3} +-{:<6.3} {:>8.1} {:>8.0} {:>9.1} {:>7.0}",
            s.name.chars().take(w).collect::<String>(),
            s.hs_m,
            s.tp_s,
            s.hours_per_year,
            s.mean_flow_m3_s * 1e3,
            s.flow_ci95_m3_s * 1e3,
            s.mean_hydraulic_power_w,
            s.peak_rod_force_p90_n,
            s.min_abs_chamber_pressure_pa / 1e3,
            s.impacts_per_hour
        );
    }
    let y = &result.year;
    println!(
        "year: mean flow {:.3} L/s, {:.0} m3/yr, hydraulic power {:.1} W; flow >= {:.3} L/s in {:.1} % of the year ({:.0} h)",
        y.mean_flow_m3_s * 1e3,
        y.volume_per_year_m3,
        y.mean_hydraulic_power_w,
        y.required_min_flow_m3_s * 1e3,
        100.0 * y.fraction_meeting_required,
        y.hours_meeting_required
    );
    let t = &result.timing;
    println!(
        "throughput: {:.1} simulated h in {:.2} s (excitation {:.2} s, Monte Carlo {:.2} s, regular {:.2} s; {} threads) = {:.0} simulated h per wall s",
        t.simulated_hours, t.total_s, t.excitation_s, t.monte_carlo_s, t.regular_s, t.threads, t.simulated_hours_per_wall_s
    );
}

/// The terminal summary of a record study.
pub fn print_record_summary(st: &Study, r: &RecordStudyResult) {
    let s = &r.summary;
    println!(
        "{}: {} records used ({} skipped for missing values, {} gaps), {} to {}, {:.0} h; {} x {} s at dt {} s ({})",
        st.name, s.records_used, s.records_skipped, s.gaps.len(), s.first_record_utc, s.last_record_utc,
        s.record_hours, st.settings.realisations, st.settings.duration_s, st.settings.dt_s, st.drive.kind()
    );
    println!(
        "flow: mean {:.3} L/s, {:.0} m3 delivered; availability (flow >= {:.3} L/s) {:.1} %",
        s.mean_flow_m3_s * 1e3,
        s.delivered_volume_m3,
        s.required_min_flow_m3_s * 1e3,
        100.0 * s.availability
    );
    let e = &s.shortfall_episodes;
    println!(
        "shortfalls: {} episodes, longest {:.0} h, mean {:.1} h",
        e.count, e.longest_h, e.mean_h
    );
    let t = &s.tank;
    println!(
        "tank {:.1} m3 at demand {:.3} L/s: demand met {:.1} % of the time; volume needed for 95 / 99 / 100 %: {:.1} / {:.1} / {:.1} m3",
        t.volume_m3, t.demand_m3_s * 1e3, 100.0 * t.demand_met_share, t.volume_needed_m3.p95, t.volume_needed_m3.p99, t.volume_needed_m3.p100
    );
    println!(
        "IEC TS 62600-100 mean annual energy production: {:.1} kWh",
        s.mean_annual_energy_production_kwh
    );
    for m in &s.monthly {
        print!("{:>2}: {:5.1} %  ", m.month, 100.0 * m.availability);
    }
    println!();
    let tm = &s.timing;
    println!(
        "throughput: {:.0} simulated h in {:.1} s ({} threads) = {:.0} simulated h per wall s",
        tm.simulated_hours, tm.evaluation_s, tm.threads, tm.simulated_hours_per_wall_s
    );
    if let Some(c) = &s.table_check {
        print_table_check(c);
    }
}

/// The terminal lines of table mode's check (a warning per flag when it did not pass).
fn print_table_check(c: &wavepump::study::table::TableCheck) {
    let sims = &c.simulations;
    println!(
        "table: {} cells, {} nodes ({} knots Hm0 x Te x shape, {} refinements), {} realisations per node, standard error {:.4} (target {}); {} records interpolated, {} simulated exactly",
        c.cells_built, c.nodes, c.knots.map(|k| k.to_string()).join(" x "), c.refinements,
        c.realisations_per_node, c.flow_standard_error.reached, c.flow_standard_error.target,
        c.records_interpolated, c.records_simulated_exactly
    );
    println!(
        "table simulations: {} (nodes {}, check {}, outside the table {}) against {} in exact mode",
        sims.total, sims.nodes, sims.check, sims.records_outside_table, sims.exact_mode
    );
    let e = &c.flow_error;
    println!(
        "table check on {} records: flow error p50 {:.4}, p95 {:.4} (target {}), max {:.4}; availability table {:.2} % / exact {:.2} %; tank for 100 %: table {:.1} / exact {:.1} m3",
        c.records_checked, e.p50, e.p95, c.flow_error_p95_target, e.max,
        100.0 * c.availability.table, 100.0 * c.availability.exact,
        c.tank_volume_m3.table.p100, c.tank_volume_m3.exact.p100
    );
    for f in &c.flags {
        eprintln!("warning: table check NOT passed: {f}");
    }
}
