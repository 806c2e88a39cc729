//! `report.html` of `wavepump optimise`: the optimum with its active constraints and
//! multipliers first, then the solver comparison, the out-of-sample check, the plots and the
//! study file.

use super::run::Optimum;
use crate::report::output::OutputError;
use crate::report::page::{write_page, Cell, FigureRef, Page, Table, Unit, KPA, L_S, MM, PERCENT};
use crate::study::config::Study;
use serde_json::Value;
use std::path::Path;

/// How a statistic in the SI unit `unit` (as the reports name it) is shown.
fn display_unit(unit: &str) -> Unit {
    match unit {
        "m^3/s" => L_S,
        "Pa" => KPA,
        "N" => Unit::new(1.0, 1, "N"),
        "m" => MM,
        "m^3" => Unit::new(1.0, 3, "m³"),
        "1/h" => Unit::new(1.0, 1, "per h"),
        _ => Unit::new(1.0, 4, ""),
    }
}

/// How the objective (named `label`, its SI unit in brackets) is shown.
fn objective_unit(label: &str) -> Unit {
    if label.ends_with("[m^3]") && label.starts_with("swept") {
        Unit::new(1e3, 4, "L")
    } else if let Some(u) = label.rsplit_once('[').map(|(_, u)| u.trim_end_matches(']')) {
        display_unit(u)
    } else {
        Unit::new(1.0, 6, "")
    }
}

/// The optimum: design variables, objective, then one row per constraint.
fn optimum_tables(doc: &Value, report: &Optimum) -> Result<Vec<Table>, OutputError> {
    let o = &report.optimum;
    let mut rows: Vec<(&str, Cell)> = Vec::new();
    let names: Vec<String> = o.variables.iter().map(|v| v.to_string()).collect();
    for (i, n) in names.iter().enumerate() {
        rows.push((n.as_str(), Cell::at(doc, &format!("/optimum/x/{i}"), MM)?));
    }
    rows.push((
        &report.objective,
        Cell::at(doc, "/optimum/objective", objective_unit(&report.objective))?,
    ));
    let mut design =
        Table::figures(format!("The optimum ({} solver)", o.solver), rows).note(format!(
            "{} iterations, {} design evaluations; stopped: {:?}{}.",
            o.iterations,
            o.evaluations,
            o.stop_reason,
            if o.converged { "" } else { " (NOT converged)" }
        ));
    if !o.active_bounds.is_empty() {
        design = design.note(format!("At a bound: {}.", o.active_bounds.join(", ")));
    }
    let mut cons = Table::new(
        "Constraints at the optimum",
        &[
            "constraint",
            "value",
            "sense",
            "limit",
            "margin",
            "active",
            "multiplier",
            "d(objective)/d(limit)",
        ],
    )
    .note("An active constraint holds the design; its multiplier says how much the objective would gain per unit of its limit.");
    for (i, c) in o.constraints.iter().enumerate() {
        let p = |k: &str| format!("/optimum/constraints/{i}/{k}");
        let u = display_unit(&c.unit);
        let opt = |k: &str, unit: Unit| -> Result<Cell, OutputError> {
            match doc.pointer(&p(k)) {
                Some(Value::Null) | None => Ok(Cell::text("")),
                Some(_) => Cell::at(doc, &p(k), unit),
            }
        };
        cons.rows.push(vec![
            Cell::text(c.kind.name()),
            Cell::at(doc, &p("value"), u)?,
            Cell::text(c.sense.symbol()),
            Cell::at(doc, &p("limit"), u)?,
            Cell::at(doc, &p("margin"), u)?,
            Cell::text(if c.active { "ACTIVE" } else { "" }),
            opt("multiplier", Unit::new(1.0, 4, ""))?,
            opt("objective_per_unit_limit", Unit::new(1.0, 6, ""))?,
        ]);
    }
    let mut tables = vec![design, cons];
    if !report.cost.is_empty() {
        let mut t = Table::new(
            "Cost at the optimum",
            &["term", "quantity", "multiplier per m³", "cost", "share"],
        )
        .note("Each [optimise.cost] weight times its volume: the swept volume of the cylinder, the displaced volume of the float, the shore tank the record needs.");
        for i in 0..report.cost.len() {
            let p = |k: &str| format!("/cost/{i}/{k}");
            t.rows.push(vec![
                Cell::text(&report.cost[i].name),
                Cell::at(doc, &p("quantity_m3"), Unit::new(1.0, 4, "m³"))?,
                Cell::at(doc, &p("multiplier_per_m3"), Unit::new(1.0, 4, ""))?,
                Cell::at(doc, &p("cost"), Unit::new(1.0, 4, ""))?,
                Cell::at(doc, &p("share"), PERCENT)?,
            ]);
        }
        tables.push(t);
    }
    Ok(tables)
}

/// The solver comparison and the out-of-sample check, when the run has them.
fn check_tables(doc: &Value, report: &Optimum) -> Result<Vec<Table>, OutputError> {
    let mut v = Vec::new();
    if report.comparison.is_some() {
        let u = objective_unit(&report.objective);
        v.push(Table::of_pointers(
            "SQP against the particle swarm",
            doc,
            &[
                ("SQP objective", "/comparison/sqp_objective", u),
                ("Swarm objective", "/comparison/swarm_objective", u),
                (
                    "Objective difference",
                    "/comparison/objective_relative_difference",
                    PERCENT,
                ),
                (
                    "Largest design difference",
                    "/comparison/design_max_relative_difference",
                    PERCENT,
                ),
            ],
        )?);
    }
    if let Some(oos) = &report.out_of_sample {
        let mut t = Table::new(
            format!(
                "Out of sample: fresh seeds (offset {}), {} x the realisations",
                oos.seed_offset, oos.realisation_factor
            ),
            &["constraint", "margin", "violated"],
        );
        for (i, c) in oos.constraints.iter().enumerate() {
            let u = display_unit(&c.unit);
            t.rows.push(vec![
                Cell::text(c.kind.name()),
                Cell::at(doc, &format!("/out_of_sample/constraints/{i}/margin"), u)?,
                Cell::text(if oos.violated.contains(&c.kind) {
                    "VIOLATED"
                } else {
                    ""
                }),
            ]);
        }
        v.push(t);
    }
    if report.records.is_some() {
        v.push(Table::of_pointers(
            "Record figures at the optimum",
            doc,
            &[
                (
                    "Required minimum flow",
                    "/records/required_min_flow_m3_s",
                    L_S,
                ),
                ("Availability", "/records/availability", PERCENT),
                (
                    "Tank volume",
                    "/records/tank/volume_m3",
                    Unit::new(1.0, 1, "m³"),
                ),
                ("Demand met", "/records/tank/demand_met_share", PERCENT),
                (
                    "Volume needed for 95 %",
                    "/records/tank/volume_needed_m3/p95",
                    Unit::new(1.0, 2, "m³"),
                ),
                (
                    "Volume needed for 100 %",
                    "/records/tank/volume_needed_m3/p100",
                    Unit::new(1.0, 2, "m³"),
                ),
            ],
        )?);
    }
    Ok(v)
}

/// Writes `out/report.html` of an optimisation (after `optimum.json` and the plots).
pub fn write_report_page(
    report: &Optimum,
    study: &Study,
    out: &Path,
    plots: bool,
    region: bool,
) -> Result<(), OutputError> {
    let doc = serde_json::to_value(report).map_err(|source| OutputError::Json {
        path: out.join("optimum.json"),
        source,
    })?;
    let mut page = Page::new(
        "optimise",
        format!("Optimisation: {}", study.name),
        "optimum.json",
    );
    page.lede = study.description.clone();
    if report
        .out_of_sample
        .as_ref()
        .is_some_and(|o| !o.violated.is_empty())
    {
        page.warnings
            .push("The optimum violates a constraint on fresh seeds (see the out-of-sample table): add realisations or a margin before building it.".into());
    }
    if !report.optimum.converged {
        page.warnings.push("The solver did not converge.".into());
    }
    page.tables = optimum_tables(&doc, report)?;
    page.tables.extend(check_tables(&doc, report)?);
    if plots {
        page.figures.push(FigureRef::new(
            "history_objective",
            "Objective per iteration of each solver.",
        ));
        page.figures.push(FigureRef::new(
            "history_constraint",
            "Worst scaled constraint per iteration (at or below 0 is feasible).",
        ));
        if region {
            page.figures.push(FigureRef::new("region", "A slice of the design space through the optimum: the feasible region shaded, each constraint's boundary ticked on its feasible side, the optimum marked."));
        }
    }
    let effects = study.pump.effects.enabled_names();
    page.details.push(
        crate::report::page::pump_table(&study.pump.params, &effects)
            .note("The study's pump, before the design variables are set to the optimum."),
    );
    page.inputs = crate::study::page::inputs(study);
    write_page(&page, out)?;
    Ok(())
}
