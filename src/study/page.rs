//! `report.html` of a study (scatter and record): the year's or the record's figures first,
//! then the plots, the pump and settings, and the input files with their own notes.

use crate::drive::Drive;
use crate::report::output::OutputError;
use crate::report::page::{
    pump_table, Cell, FigureRef, Input, Page, Table, Unit, COUNT, HOURS, KPA, L_S, M3, METRE,
    NEWTON, PERCENT, SECOND, WATT,
};
use crate::study::config::Study;
use serde_json::Value;

/// kWh.
const KWH: Unit = Unit::new(1.0, 1, "kWh");

/// The month names of `monthly` rows.
pub(crate) const MONTHS: [&str; 12] = [
    "Jan", "Feb", "Mar", "Apr", "May", "Jun", "Jul", "Aug", "Sep", "Oct", "Nov", "Dec",
];

/// The inputs of a study: its file, the sea-state file (description, source, own notes) and
/// a BEM or RAO file of the drive.
pub(crate) fn inputs(study: &Study) -> Vec<Input> {
    let ss = &study.sea_states;
    let mut v =
        vec![Input::file("Study file", &study.path).described(study.description.as_deref(), None)];
    v.extend(
        study
            .pump_file
            .as_deref()
            .map(|p| Input::file("Pump file", p)),
    );
    v.push(
        Input::file("Sea states", &ss.file)
            .described(ss.description.as_deref(), ss.source.as_deref()),
    );
    match &study.drive {
        Drive::Bem(b) => v.push(Input {
            description: Some(b.summary_line()),
            ..Input::file("BEM body", &b.data.file)
        }),
        Drive::Rao(r) => v.push(Input::file("Excitation RAO", &r.file)),
        Drive::Float(_) | Drive::Direct(_) => {}
    }
    v
}

/// The run settings of `doc`'s `/settings`.
fn settings_table(doc: &Value, study: &Study) -> Result<Table, OutputError> {
    Ok(Table::of_pointers(
        "Simulation settings",
        doc,
        &[
            (
                "Realisations per sea state",
                "/settings/realisations",
                COUNT,
            ),
            ("Record length", "/settings/duration_s", SECOND),
            ("Time step", "/settings/dt_s", Unit::new(1e3, 1, "ms")),
            ("Ramp", "/settings/ramp_s", SECOND),
            ("Seed", "/settings/seed", COUNT),
        ],
    )?
    .note(format!("Drive: {}.", study.drive.kind())))
}

/// The page of a scatter study from its `summary.json` value `doc`.
pub(crate) fn scatter_page(study: &Study, doc: &Value) -> Result<Page, OutputError> {
    let mut page = Page::new("study", format!("Study: {}", study.name), "summary.json");
    page.lede = study.description.clone();
    page.tables.push(Table::of_pointers(
        "The year (occurrence-weighted over the sea states)",
        doc,
        &[
            ("Mean flow", "/year/mean_flow_m3_s", L_S),
            (
                "Volume per year",
                "/year/volume_per_year_m3",
                Unit::new(1.0, 0, "m³"),
            ),
            ("Mean hydraulic power", "/year/mean_hydraulic_power_w", WATT),
            ("Required minimum flow", "/year/required_min_flow_m3_s", L_S),
            (
                "Share of the year meeting it",
                "/year/fraction_meeting_required",
                PERCENT,
            ),
            (
                "Hours per year meeting it",
                "/year/hours_meeting_required",
                Unit::new(1.0, 0, "h"),
            ),
        ],
    )?);
    page.tables
        .push(sea_state_table(doc, study.sea_states.sea_states.len())?);
    if study.outputs.plots {
        page.figures = scatter_figures(study);
    }
    let effects = study.pump.effects.enabled_names();
    page.details.push(pump_table(&study.pump.params, &effects));
    page.details.push(settings_table(doc, study)?);
    page.inputs = inputs(study);
    Ok(page)
}

fn scatter_figures(study: &Study) -> Vec<FigureRef> {
    let mut v = vec![FigureRef::new(
        "matrix_flow",
        "Mean flow of each Hs x Tp cell of the sea-state file (mean over the realisations).",
    )];
    if study.regular.is_some() {
        v.push(FigureRef::new(
            "regular_flow",
            "Mean flow in regular waves over the period, one curve per wave height.",
        ));
        v.push(FigureRef::new(
            "regular_power",
            "Mean hydraulic power in regular waves over the period, one curve per wave height.",
        ));
    }
    v.push(FigureRef::new(
        "sample_timeseries",
        "Realisation 0 of one sea state: elevation, forces, piston position, flow and chamber pressures.",
    ));
    v
}

/// One row per sea state, every number from `/sea_states/i`.
fn sea_state_table(doc: &Value, n: usize) -> Result<Table, OutputError> {
    let mut t = Table::new(
        "Per sea state (mean over the realisations; 95 % confidence half-width of the mean flow)",
        &[
            "sea state",
            "Hs",
            "Tp",
            "hours/yr",
            "mean flow",
            "± 95 %",
            "power",
            "peak rod force (p90)",
            "min chamber pressure (abs)",
            "cavitating",
            "end-stop impacts/h",
        ],
    );
    for i in 0..n {
        let p = |k: &str| format!("/sea_states/{i}/{k}");
        let name = doc
            .pointer(&p("name"))
            .and_then(Value::as_str)
            .unwrap_or("");
        t.rows.push(vec![
            Cell::text(name),
            Cell::at(doc, &p("hs_m"), METRE)?,
            Cell::at(doc, &p("tp_s"), SECOND)?,
            Cell::at(doc, &p("hours_per_year"), COUNT)?,
            Cell::at(doc, &p("mean_flow_m3_s"), L_S)?,
            Cell::at(doc, &p("flow_ci95_m3_s"), L_S)?,
            Cell::at(doc, &p("mean_hydraulic_power_w"), WATT)?,
            Cell::at(doc, &p("peak_rod_force_p90_n"), NEWTON)?,
            Cell::at(doc, &p("min_abs_chamber_pressure_pa"), KPA)?,
            Cell::at(doc, &p("cavitation_time_fraction"), PERCENT)?,
            Cell::at(doc, &p("impacts_per_hour"), COUNT)?,
        ]);
    }
    Ok(t)
}

/// The page of a record study from its `summary.json` value `doc`.
pub(crate) fn record_page(study: &Study, doc: &Value) -> Result<Page, OutputError> {
    let mut page = Page::new(
        "study",
        format!("Record study: {}", study.name),
        "summary.json",
    );
    page.lede = study.description.clone();
    page.tables.push(
        Table::of_pointers(
            "The record",
            doc,
            &[
                ("Records used", "/records_used", COUNT),
                (
                    "Records skipped (missing values)",
                    "/records_skipped",
                    COUNT,
                ),
                ("Hours covered", "/record_hours", Unit::new(1.0, 0, "h")),
                ("Mean flow", "/mean_flow_m3_s", L_S),
                (
                    "Delivered volume",
                    "/delivered_volume_m3",
                    Unit::new(1.0, 0, "m³"),
                ),
                ("Required minimum flow", "/required_min_flow_m3_s", L_S),
                ("Availability (flow ≥ required)", "/availability", PERCENT),
                ("Shortfall episodes", "/shortfall_episodes/count", COUNT),
                ("Longest shortfall", "/shortfall_episodes/longest_h", HOURS),
                ("Mean shortfall", "/shortfall_episodes/mean_h", HOURS),
                (
                    "IEC TS 62600-100 mean annual energy production",
                    "/mean_annual_energy_production_kwh",
                    KWH,
                ),
            ],
        )?
        .note(format!(
            "From {} to {} (UTC).",
            str_at(doc, "/first_record_utc"),
            str_at(doc, "/last_record_utc")
        )),
    );
    page.tables.push(Table::of_pointers(
        "The shore tank",
        doc,
        &[
            ("Tank volume", "/tank/volume_m3", M3),
            ("Demand", "/tank/demand_m3_s", L_S),
            ("Demand met", "/tank/demand_met_share", PERCENT),
            (
                "Volume needed for 95 % of the time",
                "/tank/volume_needed_m3/p95",
                M3,
            ),
            ("Volume needed for 99 %", "/tank/volume_needed_m3/p99", M3),
            ("Volume needed for 100 %", "/tank/volume_needed_m3/p100", M3),
        ],
    )?);
    page.tables.push(month_table(doc)?);
    if doc.pointer("/table_check").is_some_and(|v| !v.is_null()) {
        page.tables.push(table_check_table(doc)?);
        page.warnings.extend(table_flags(doc));
    }
    if study.outputs.plots {
        page.figures = record_figures();
    }
    let effects = study.pump.effects.enabled_names();
    page.details.push(pump_table(&study.pump.params, &effects));
    page.inputs = inputs(study);
    Ok(page)
}

fn str_at<'a>(doc: &'a Value, pointer: &str) -> &'a str {
    doc.pointer(pointer).and_then(Value::as_str).unwrap_or("?")
}

fn month_table(doc: &Value) -> Result<Table, OutputError> {
    let n = doc
        .pointer("/monthly")
        .and_then(Value::as_array)
        .map_or(0, Vec::len);
    let mut t = Table::new(
        "By calendar month (over all years of the record)",
        &[
            "month",
            "hours",
            "availability",
            "mean flow",
            "shortfall episodes starting",
        ],
    );
    for i in 0..n {
        let p = |k: &str| format!("/monthly/{i}/{k}");
        let m = doc
            .pointer(&p("month"))
            .and_then(Value::as_u64)
            .unwrap_or(0) as usize;
        let name = MONTHS.get(m.wrapping_sub(1)).copied().unwrap_or("?");
        t.rows.push(vec![
            Cell::text(name),
            Cell::at(doc, &p("hours"), COUNT)?,
            Cell::at(doc, &p("availability"), PERCENT)?,
            Cell::at(doc, &p("mean_flow_m3_s"), L_S)?,
            Cell::at(doc, &p("shortfall_episodes"), COUNT)?,
        ]);
    }
    Ok(t)
}

fn record_figures() -> Vec<FigureRef> {
    [
        (
            "record_flow",
            "Mean flow over the record (bucket means), with the required flow.",
        ),
        (
            "flow_duration",
            "Share of the time each flow is exceeded, with the required flow.",
        ),
        (
            "tank_level",
            "Shore-tank level over the record, from empty to the tank volume.",
        ),
        (
            "shortfall_durations",
            "Shortfall episodes counted by duration bin.",
        ),
        (
            "monthly_availability",
            "Share of each calendar month's hours meeting the required flow.",
        ),
    ]
    .into_iter()
    .map(|(s, c)| FigureRef::new(s, c))
    .collect()
}

/// Table mode's check (`/table_check` of the summary): the table against the exact
/// simulation on the checked records.
fn table_check_table(doc: &Value) -> Result<Table, OutputError> {
    let share = Unit::new(100.0, 2, "%");
    let t = Table::of_pointers(
        "Table mode: the certifying check (table against exact, the same random streams)",
        doc,
        &[
            ("Records checked", "/table_check/records_checked", COUNT),
            ("Flow error p50", "/table_check/flow_error/p50", share),
            ("Flow error p95", "/table_check/flow_error/p95", share),
            (
                "Flow error p95 target",
                "/table_check/flow_error_p95_target",
                share,
            ),
            ("Flow error max", "/table_check/flow_error/max", share),
            (
                "Availability, table",
                "/table_check/availability/table",
                PERCENT,
            ),
            (
                "Availability, exact",
                "/table_check/availability/exact",
                PERCENT,
            ),
            (
                "Tank for 100 %, table",
                "/table_check/tank_volume_m3/table/p100",
                M3,
            ),
            (
                "Tank for 100 %, exact",
                "/table_check/tank_volume_m3/exact/p100",
                M3,
            ),
            ("Cells built", "/table_check/cells_built", COUNT),
            ("Nodes", "/table_check/nodes", COUNT),
            (
                "Realisations per node",
                "/table_check/realisations_per_node",
                COUNT,
            ),
            ("Simulations run", "/table_check/simulations/total", COUNT),
            (
                "Simulations of exact mode",
                "/table_check/simulations/exact_mode",
                COUNT,
            ),
        ],
    )?;
    let passed = doc.pointer("/table_check/passed").and_then(Value::as_bool) == Some(true);
    Ok(t.note(if passed {
        "Passed: the p95 flow error and the nodes' standard error meet their targets."
    } else {
        "NOT PASSED: see the warnings above; these figures are not certified."
    }))
}

/// The warnings of a table check that did not pass.
fn table_flags(doc: &Value) -> Vec<String> {
    doc.pointer("/table_check/flags")
        .and_then(Value::as_array)
        .map(|a| {
            a.iter()
                .filter_map(Value::as_str)
                .map(|f| format!("Table check not passed: {f}"))
                .collect()
        })
        .unwrap_or_default()
}
