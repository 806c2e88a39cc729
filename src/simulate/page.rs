//! The page and plot of `wavepump simulate`: `report.html` from `summary.json`, and the
//! time-series plot.

use crate::config::Case;
use crate::report::page::{
    pump_table, write_page, FigureRef, Input, Page, Table, Unit, COUNT, KPA, NEWTON, PERCENT, WATT,
};
use crate::report::plot::{stacked_time_series, Panel, PlotError};
use crate::series::Sample;
use std::path::Path;

use super::Simulation;

/// Position, rod force, chamber pressures and flow, stacked on one time axis
/// (`out/timeseries.png` and `.svg`).
pub(crate) fn plot_series(case: &Case, sim: &Simulation, out: &Path) -> Result<(), PlotError> {
    let col = |f: &dyn Fn(&Sample) -> f64| sim.samples.iter().map(f).collect::<Vec<f64>>();
    let t = col(&|s| s.time_s);
    let p_atm = case.pump.fluid.atmospheric_pressure_pa;
    let panel = |y_label: &str, series: Vec<(&str, Vec<f64>)>| Panel {
        y_label: y_label.into(),
        series: series.into_iter().map(|(n, v)| (n.into(), v)).collect(),
    };
    let panels = vec![
        panel(
            "Position [m]",
            vec![("piston position", col(&|s| s.position_m))],
        ),
        panel("Rod force [N]", vec![("rod force", col(&|s| s.force_n))]),
        panel(
            "Pressure abs [kPa]",
            vec![
                ("p1 (upper chamber)", col(&|s| (s.p1_pa + p_atm) / 1e3)),
                ("p2 (lower chamber)", col(&|s| (s.p2_pa + p_atm) / 1e3)),
            ],
        ),
        panel(
            "Flow [L/s]",
            vec![("delivered flow", col(&|s| s.flow_m3_s * 1e3))],
        ),
    ];
    stacked_time_series(
        &out.join("timeseries"),
        &format!("{} ({} drive)", case.name, sim.drive),
        &t,
        &panels,
    )?;
    Ok(())
}

const LITRE: Unit = Unit::new(1e3, 3, "L");

/// The rows of the page's table "The run" for every run: (label, pointer into
/// `summary.json`, unit).
#[rustfmt::skip]
const RUN_ROWS: &[(&str, &str, Unit)] = &[
    ("Duration", "/duration_s", Unit::new(1.0, 3, "s")),
    ("Mean flow", "/mean_flow_m3_s", Unit::new(1e3, 4, "L/s")),
    ("Delivered volume", "/delivered_volume_m3", LITRE),
    ("Mean hydraulic power", "/mean_hydraulic_power_w", WATT),
    ("Peak rod force", "/peak_rod_force_n", NEWTON),
    ("Lowest chamber pressure (abs)", "/min_abs_chamber_pressure_pa", KPA),
    ("Margin to vapour or gas release", "/min_cavitation_margin_pa", KPA),
    ("Time cavitating", "/cavitation_time_fraction", PERCENT),
    ("End-stop impacts", "/end_stop_impacts", COUNT),
];

/// The rows a force-driven run adds to "The run".
#[rustfmt::skip]
const FORCE_DRIVEN_ROWS: &[(&str, &str, Unit)] = &[
    ("Time step", "/force_driven/dt_s", Unit::new(1e3, 2, "ms")),
    ("Steps", "/force_driven/steps", COUNT),
    ("Time at rest", "/force_driven/time_at_rest_fraction", PERCENT),
    ("Swept volume", "/force_driven/swept_volume_m3", LITRE),
];

/// Writes `dir/report.html` of a case from its `summary.json` value `doc` (after the other
/// files; with the time-series plot when `plots`).
pub(crate) fn write_simulate_page(
    case: &Case,
    doc: &serde_json::Value,
    dir: &Path,
    plots: bool,
) -> std::result::Result<(), crate::report::OutputError> {
    let drive = doc.get("drive").and_then(|d| d.as_str()).unwrap_or("?");
    let mut page = Page::new(
        "simulate",
        format!("Case: {} ({drive} drive)", case.name),
        "summary.json",
    );
    let mut rows = RUN_ROWS.to_vec();
    if doc.get("force_driven").is_some_and(|f| !f.is_null()) {
        rows.extend_from_slice(FORCE_DRIVEN_ROWS);
    }
    page.tables
        .push(Table::of_pointers("The run", doc, &rows)?.note(format!(
            "Energy balance closes to {:.1e} (relative).",
            doc.get("energy_balance_relative_error")
                .and_then(|v| v.as_f64())
                .unwrap_or(f64::NAN)
        )));
    if plots {
        page.figures.push(FigureRef::new(
            "timeseries",
            "Piston position, rod force, chamber pressures and flow over the run.",
        ));
    }
    let effects = case.pump.effects.enabled_names();
    page.details.push(pump_table(&case.pump.params, &effects));
    page.inputs.push(Input::file("Case file", &case.path));
    page.inputs.extend(
        case.pump_file
            .as_deref()
            .map(|p| Input::file("Pump file", p)),
    );
    write_page(&page, dir)?;
    Ok(())
}
