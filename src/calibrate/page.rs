//! `report.html` of `wavepump calibrate`: the error before and after and the effects found
//! first, then the fitted values, the plots, the runs and the campaign file.

use super::campaign::Channel;
use super::document::{Calibration, ChannelKey, ParameterValue};
use super::stats::with_se;
use crate::report::output::OutputError;
use crate::report::page::{write_page, Cell, FigureRef, Input, Page, Table, Unit, COUNT};
use serde_json::Value;
use std::path::Path;

/// How a channel's errors are shown.
fn channel_unit(ch: Channel) -> Unit {
    match ch {
        Channel::Force => Unit::new(1.0, 2, "N"),
        Channel::Flow => Unit::new(1e3, 4, "L/s"),
        _ => Unit::new(1e-3, 3, "kPa"),
    }
}

/// One row per channel: the noise floor and the held-out error of the baseline and the final
/// model (every number from `calibration.json`).
fn error_table(doc: &Value, cal: &Calibration) -> Result<Table, OutputError> {
    let mut t = Table::new(
        "Held-out error before and after",
        &["channel", "noise floor", "baseline (NRC model, refitted)", "final model"],
    )
    .note("Root-mean-square error on the held-out samples; the final model should reach the noise floor.");
    for &ch in &cal.channels {
        let u = channel_unit(ch);
        let plain = ChannelKey::Plain.of(ch);
        let held = ChannelKey::HeldoutRmse.of(ch);
        t.rows.push(vec![
            Cell::text(ch.short()),
            Cell::at(doc, &format!("/noise_floor/{plain}"), u)?,
            Cell::at(doc, &format!("/baseline/{held}"), u)?,
            Cell::at(doc, &format!("/final/{held}"), u)?,
        ]);
    }
    Ok(t)
}

/// Each candidate effect tried, in the order of the selection.
fn effect_table(doc: &Value, cal: &Calibration) -> Result<Table, OutputError> {
    let mut t = Table::new(
        "Effects tried (forward selection)",
        &[
            "step",
            "effect",
            "accepted",
            "parameters",
            "held-out force error",
            "why not",
        ],
    );
    let force = ChannelKey::HeldoutRmse.of(Channel::Force);
    for (i, e) in cal.effects.iter().enumerate() {
        let params: Vec<String> = e
            .parameters
            .iter()
            .map(|(k, v)| format!("{k} = {}", parameter_text(v, e.std_errors.get(k))))
            .collect();
        let rmse = format!("/effects/{i}/{force}");
        t.rows.push(vec![
            Cell::at(doc, &format!("/effects/{i}/step"), COUNT)?,
            Cell::text(e.name.name()),
            Cell::text(if e.accepted { "yes" } else { "no" }),
            Cell::text(params.join("; ")),
            match doc.pointer(&rmse) {
                Some(_) => Cell::at(doc, &rmse, channel_unit(Channel::Force))?,
                None => Cell::text(""),
            },
            Cell::text(e.rejected_because.clone().unwrap_or_default()),
        ]);
    }
    Ok(t)
}

/// A fitted value with its standard error.
fn parameter_text(v: &ParameterValue, se: Option<&Option<f64>>) -> String {
    match serde_json::to_value(v)
        .ok()
        .as_ref()
        .and_then(Value::as_f64)
    {
        Some(x) => with_se(x, se.copied().flatten().unwrap_or(f64::NAN)),
        None => serde_json::to_string(v).unwrap_or_default(),
    }
}

fn fitted_table(cal: &Calibration) -> Table {
    let mut t = Table::new(
        "The final model's fitted values",
        &["parameter", "value ± standard error"],
    );
    for (k, v) in &cal.fitted {
        t.rows.push(vec![
            Cell::text(k),
            Cell::text(parameter_text(v, cal.std_errors.get(k))),
        ]);
    }
    for (k, v) in &cal.held_fixed {
        t.rows.push(vec![
            Cell::text(k),
            Cell::text(format!("{v} (held fixed by the campaign)")),
        ]);
    }
    t
}

/// The rings of a ring-sealed campaign, or the gap of a clearance-sealed one, with the
/// assumption as the caption.
fn seal_table(cal: &Calibration) -> Option<Table> {
    let (title, lines) = match (&cal.seal, &cal.clearance) {
        (Some(r), _) => (format!("Seal kind rings: {}", r.assumption), r.lines()),
        (_, Some(c)) => (format!("Seal kind clearance: {}", c.assumption), c.lines()),
        _ => return None,
    };
    let mut t = Table::new(&title, &["coefficient", "value ± standard error"]);
    for (k, v) in lines {
        t.rows.push(vec![Cell::text(k), Cell::text(v)]);
    }
    Some(t)
}

/// The nonlinear parameters' profile standard errors of the accepted effects (none: no table).
fn nonlinear_table(cal: &Calibration) -> Option<Table> {
    let mut t = Table::new(
        "Nonlinear parameters: standard errors from the profile chi² curvature",
        &["parameter", "value ± standard error", "over the local-evidence bin alone"],
    )
    .note("The linear coefficients are refitted at each trial value; the step is one standard error, checked at twice the step. Unresolved: no number (docs/calibration.md).");
    let text = |x: f64, se: Option<f64>, why: Option<super::document::Unresolved>| match (se, why) {
        (Some(se), _) => with_se(x, se),
        (None, Some(why)) => format!("{x:.4e} ({why})"),
        (None, None) => format!("{x:.4e} (unresolved)"),
    };
    for e in cal.effects.iter().filter(|e| e.accepted) {
        for (k, n) in &e.nonlinear_std_errors {
            let Some(x) = e.parameters.get(k).and_then(|v| v.as_f64()) else {
                continue;
            };
            let local = n
                .local
                .as_ref()
                .map_or("no strong local evidence".to_string(), |l| {
                    text(x, l.local_std_error, l.local_unresolved)
                });
            t.rows.push(vec![
                Cell::text(format!("{}.{k}", e.name.name())),
                Cell::text(text(x, n.std_error, n.unresolved)),
                Cell::text(local),
            ]);
        }
    }
    (!t.rows.is_empty()).then_some(t)
}

fn run_table(doc: &Value, cal: &Calibration) -> Result<Table, OutputError> {
    let mut t = Table::new(
        "The runs",
        &[
            "run",
            "period",
            "stroke",
            "inlet head",
            "outlet head",
            "samples",
            "held out",
        ],
    );
    for (i, r) in cal.runs.iter().enumerate() {
        let p = |k: &str| format!("/runs/{i}/{k}");
        t.rows.push(vec![
            Cell::text(&r.name),
            Cell::at(doc, &p("period_s"), Unit::new(1.0, 2, "s"))?,
            Cell::at(doc, &p("stroke_m"), Unit::new(1e3, 1, "mm"))?,
            Cell::at(doc, &p("inlet_head_m"), Unit::new(1.0, 2, "m"))?,
            Cell::at(doc, &p("outlet_head_m"), Unit::new(1.0, 2, "m"))?,
            Cell::at(doc, &p("samples"), COUNT)?,
            Cell::at(doc, &p("heldout_samples"), COUNT)?,
        ]);
    }
    Ok(t)
}

/// Writes `dir/report.html` of a calibration (after `calibration.json` and the plots);
/// `force_plots` are (run name, plot stem) of the force plots written.
pub(crate) fn write_calibration_page(
    cal: &Calibration,
    force_plots: &[(String, String)],
    (campaign_file, pump_file): (&Path, Option<&Path>),
    dir: &Path,
) -> Result<(), OutputError> {
    let doc = serde_json::to_value(cal).map_err(|source| OutputError::Json {
        path: dir.join("calibration.json"),
        source,
    })?;
    let mut page = Page::new(
        "calibrate",
        format!("Calibration: {}", cal.campaign),
        "calibration.json",
    );
    page.lede = Some(format!(
        "{} Selection: {}",
        cal.holdout_scheme, cal.selection_rule
    ));
    page.warnings = cal
        .implausible
        .iter()
        .map(|i| format!("Implausible coefficient: {i}"))
        .collect();
    for s in &cal.skipped_runs {
        page.warnings
            .push(format!("Run {} left out: {}", s.name, s.reason));
    }
    page.tables = vec![
        error_table(&doc, cal)?,
        effect_table(&doc, cal)?,
        fitted_table(cal),
    ];
    page.tables.extend(seal_table(cal));
    page.tables.extend(nonlinear_table(cal));
    page.figures = force_plots
        .iter()
        .map(|(run, stem)| {
            FigureRef::new(
                stem,
                format!(
                    "Run {run}: measured rod force, with the baseline and the final model dashed."
                ),
            )
        })
        .collect();
    page.figures.push(FigureRef::new(
        "residual_phase",
        "Held-out force residual against the phase of the stroke, baseline and final model.",
    ));
    page.details.push(run_table(&doc, cal)?);
    page.inputs
        .push(Input::file("Campaign file", campaign_file));
    page.inputs
        .extend(pump_file.map(|p| Input::file("Pump file", p)));
    write_page(&page, dir)?;
    Ok(())
}
