//! Record-by-record evaluation: every record of a `[[records]]` sea-state file gets its own
//! realisations (streams keyed by the record's time stamp, so a record's result does not
//! depend on the thread count, the shard or the window), run through the pump and reduced
//! to one row. Records are synthesised, simulated and dropped one at a time per thread:
//! memory holds the rows, never the time series.

use crate::drive::bem::RANGE_TOLERANCE;
use crate::drive::{Body, Drive};
use crate::error::{Error, Result};
use crate::pump::Pump;
use crate::report::rows::Float;
use crate::sea::metrics::{wave_power_w_m, SpectralMetrics};
use crate::sea::records::{RecordSea, RecordSet, SeaRecord};
use crate::sea::utc::{check_record_time, format_iso8601, RECORD_TIMES};
use crate::sea::{ramp, stream_index, Amplitudes, Realisation, Spectrum};
use crate::solve::check::{RunCheck, Violation};
use crate::study::config::Study;
use crate::study::evaluate::{ramp_samples, run_realisation, RealisationStats, TransferTable};
use indicatif::ProgressBar;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// One record's result (a row of `records.csv`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RecordRow {
    /// Seconds since 1970 UTC.
    pub time_s: i64,
    pub hm0_m: f64,
    pub te_s: f64,
    pub tp_s: f64,
    /// IEC TS 62600-101 energy flux at the study's depth [W/m].
    pub energy_flux_w_m: f64,
    pub duration_weight_s: f64,
    /// Mean over the record's realisations.
    pub mean_flow_m3_s: f64,
    pub mean_power_w: f64,
    /// mean_power_w / energy_flux_w_m [m].
    pub capture_width_m: f64,
    /// Mean over realisations of the largest |rod force| [N].
    pub peak_rod_force_n: f64,
    /// Mean share of time with a chamber at the release pressure.
    pub cavitation_share: f64,
    /// mean flow < the required minimum.
    pub shortfall: bool,
}

/// The figures of a [`RecordRow`] between its time and its shortfall flag: the columns of
/// `records.csv` and of the shard files (one row type for both, `docs/study.md`).
#[derive(Debug, Default, Serialize)]
pub(crate) struct RecordFigures {
    hm0_m: Float,
    te_s: Float,
    tp_s: Float,
    energy_flux_w_m: Float,
    duration_weight_s: Float,
    mean_flow_m3_s: Float,
    mean_power_w: Float,
    capture_width_m: Float,
    peak_rod_force_n: Float,
    cavitation_share: Float,
}

/// How many [`RecordFigures`] a row has.
pub(crate) const RECORD_FIGURES: usize = 10;

impl From<&RecordRow> for RecordFigures {
    fn from(r: &RecordRow) -> Self {
        RecordFigures {
            hm0_m: Float(r.hm0_m),
            te_s: Float(r.te_s),
            tp_s: Float(r.tp_s),
            energy_flux_w_m: Float(r.energy_flux_w_m),
            duration_weight_s: Float(r.duration_weight_s),
            mean_flow_m3_s: Float(r.mean_flow_m3_s),
            mean_power_w: Float(r.mean_power_w),
            capture_width_m: Float(r.capture_width_m),
            peak_rod_force_n: Float(r.peak_rod_force_n),
            cavitation_share: Float(r.cavitation_share),
        }
    }
}

impl RecordRow {
    /// `YYYY-MM-DDThh:mm:ssZ`.
    pub fn time_utc(&self) -> String {
        format_iso8601(self.time_s)
    }

    /// The row of `time_s`, the `figures` in the column order of [`RecordFigures`] and
    /// `shortfall` (a shard file's row read back).
    pub(crate) fn from_figures(
        time_s: i64,
        figures: [f64; RECORD_FIGURES],
        shortfall: bool,
    ) -> RecordRow {
        let [hm0_m, te_s, tp_s, energy_flux_w_m, duration_weight_s, mean_flow_m3_s, mean_power_w, capture_width_m, peak_rod_force_n, cavitation_share] =
            figures;
        RecordRow {
            time_s,
            hm0_m,
            te_s,
            tp_s,
            energy_flux_w_m,
            duration_weight_s,
            mean_flow_m3_s,
            mean_power_w,
            capture_width_m,
            peak_rod_force_n,
            cavitation_share,
            shortfall,
        }
    }
}

/// Stream of realisation `r` of the record starting at `time_s`: keyed by the minutes since
/// 1900-01-01 (records are at least a minute apart). Record times are checked against
/// [`RECORD_TIMES`] when they are read, so the minute fits 32 bits and no two record minutes
/// share a stream.
pub(crate) fn record_stream(time_s: i64, r: u32) -> Result<u64> {
    let t = check_record_time(time_s)?;
    let minutes = u32::try_from((t - RECORD_TIMES.start()).div_euclid(60))
        .map_err(|_| Error::value("time", "minute since 1900 beyond 32 bits"))?;
    Ok(stream_index(minutes, r))
}

/// Sea-water density of the energy flux: the float's, else 1025 kg/m^3.
pub(crate) fn water_density(study: &Study) -> f64 {
    match &study.drive {
        crate::drive::Drive::Float(f) => f.density_kg_m3,
        _ => 1025.0,
    }
}

fn spectrum_of(rec: &SeaRecord, grid: &[f64]) -> Result<Spectrum> {
    match &rec.sea {
        RecordSea::Measured(s) => Ok(s.as_ref().clone()),
        RecordSea::Jonswap { hs_m, tp_s, gamma } => {
            Ok(Spectrum::jonswap(*hs_m, *tp_s, *gamma, false, grid, None)?.spectrum)
        }
    }
}

/// A BEM drive is never extrapolated: a record whose variance lies outside the file's
/// frequency range by more than [`RANGE_TOLERANCE`] is refused, as a scatter sea state is.
fn check_bem_range(study: &Study, spec: &Spectrum) -> Result<()> {
    let crate::drive::Drive::Bem(bem) = &study.drive else {
        return Ok(());
    };
    if let Some((from, share)) = bem.clipped_in_band(spec) {
        return Err(Error::value(
            "drive.file",
            format!(
                "{:.2} % of the record's variance lies at or above {from:.4} rad/s, where the BEM file's radiation damping is negative (clipped to 0): negative damping inside the wave band is refused",
                100.0 * share
            ),
        ));
    }
    let out = bem.energy_outside(spec);
    if out > RANGE_TOLERANCE {
        let (lo, hi) = bem.data.range_rad_s();
        return Err(Error::value(
            "drive.file",
            format!(
                "{:.2} % of the record's variance lies outside the frequency range {lo:.4} to {hi:.4} rad/s of the BEM file (at most {} % allowed; extend the BEM run)",
                100.0 * out,
                100.0 * RANGE_TOLERANCE
            ),
        ));
    }
    Ok(())
}

/// A record ready to simulate: its spectrum, its spectral metrics and the drive's body at
/// its peak period (nothing of it is kept once the record is done).
pub(crate) struct PreparedRecord {
    pub spectrum: Spectrum,
    pub metrics: SpectralMetrics,
    pub body: Body,
}

/// The common step of every record: the transfer tabulated on the FFT bins, the seed and the
/// realisations per record (the study's, or another seed and count for the optimiser's
/// out-of-sample check).
pub(crate) struct Plan {
    table: TransferTable,
    amplitudes: Amplitudes,
    ramp_samples: usize,
    rho: f64,
    grid: Vec<f64>,
    /// Study seed of the random streams.
    pub seed: u64,
    /// Realisations per record.
    pub realisations: u32,
}

impl Plan {
    /// The plan of `study` on the record set starting with `first`.
    pub(crate) fn new(
        study: &Study,
        first: &SeaRecord,
        seed: u64,
        realisations: u32,
    ) -> Result<Plan> {
        let s = &study.settings;
        let grid = crate::sea::sea_state::default_grid_hz();
        let probe = Realisation::new(
            &spectrum_of(first, &grid)?,
            s.duration_s,
            s.dt_s,
            s.seed,
            0,
            Amplitudes::Deterministic,
        )?;
        Ok(Plan {
            table: TransferTable::new(&probe, &|f| study.drive.transfer(f)),
            amplitudes: Amplitudes::random(s.random_amplitude),
            ramp_samples: ramp_samples(s.ramp_s, s.dt_s),
            rho: water_density(study),
            grid,
            seed,
            realisations,
        })
    }

    /// The record's spectrum (refused outside a BEM drive's range), metrics and body.
    pub(crate) fn prepare(&self, study: &Study, rec: &SeaRecord) -> Result<PreparedRecord> {
        self.prepare_on(study, &study.drive, rec)
    }

    /// [`Plan::prepare`] with another drive's body (the optimiser's resized float).
    pub(crate) fn prepare_on(
        &self,
        study: &Study,
        drive: &Drive,
        rec: &SeaRecord,
    ) -> Result<PreparedRecord> {
        let spectrum = spectrum_of(rec, &self.grid)?;
        check_bem_range(study, &spectrum)?;
        let metrics = SpectralMetrics::of(&spectrum);
        let body = drive.body(metrics.tp_s);
        Ok(PreparedRecord {
            spectrum,
            metrics,
            body,
        })
    }

    /// The same plan with `drive`'s transfer tabulated on the same bins (same seed, same
    /// streams: common random numbers).
    pub(crate) fn with_drive(&self, drive: &Drive) -> Plan {
        Plan {
            table: self.table.retabulated(&|f| drive.transfer(f)),
            amplitudes: self.amplitudes,
            ramp_samples: self.ramp_samples,
            rho: self.rho,
            grid: self.grid.clone(),
            seed: self.seed,
            realisations: self.realisations,
        }
    }

    /// The wave realisation `r` of a prepared record (its stream keyed by the time stamp).
    fn realisation(
        &self,
        study: &Study,
        rec: &SeaRecord,
        prep: &PreparedRecord,
        r: u32,
    ) -> Result<Realisation> {
        self.realisation_of(study, &prep.spectrum, record_stream(rec.time_s, r)?)
    }

    /// The wave realisation of `spectrum` on random stream `stream`.
    fn realisation_of(
        &self,
        study: &Study,
        spectrum: &Spectrum,
        stream: u64,
    ) -> Result<Realisation> {
        let s = &study.settings;
        Realisation::new(
            spectrum,
            s.duration_s,
            s.dt_s,
            self.seed,
            stream,
            self.amplitudes,
        )
    }

    /// Check that every realisation of the record can be drawn (so that [`Plan::simulate`]
    /// cannot fail for it afterwards, whatever the pump).
    pub(crate) fn check(&self, study: &Study, rec: &SeaRecord) -> Result<()> {
        let prep = self.prepare(study, rec)?;
        for r in 0..self.realisations {
            self.realisation(study, rec, &prep, r)?;
        }
        Ok(())
    }

    /// Realisation `r` of the record through `pump`: the ramped wave force, simulated.
    pub(crate) fn simulate(
        &self,
        study: &Study,
        pump: &Pump,
        rec: &SeaRecord,
        prep: &PreparedRecord,
        r: u32,
    ) -> Result<(RealisationStats, RunCheck)> {
        self.simulate_on(
            study,
            pump,
            &prep.spectrum,
            &prep.body,
            record_stream(rec.time_s, r)?,
        )
    }

    /// `spectrum` on random stream `stream` through `pump` on `body`: the ramped wave force,
    /// simulated (a record's realisation, or a table node's).
    pub(crate) fn simulate_on(
        &self,
        study: &Study,
        pump: &Pump,
        spectrum: &Spectrum,
        body: &Body,
        stream: u64,
    ) -> Result<(RealisationStats, RunCheck)> {
        let s = &study.settings;
        let real = self.realisation_of(study, spectrum, stream)?;
        let mut force = real.synthesise(|fr| self.table.at(fr));
        ramp(&mut force, s.ramp_s, s.dt_s);
        let run = run_realisation(pump, body, &force, s.dt_s, self.ramp_samples);
        Ok((run.stats, run.check))
    }

    /// The parts of a record's row that come from its sea state alone.
    pub(crate) fn head(
        &self,
        study: &Study,
        rec: &SeaRecord,
        prep: &PreparedRecord,
    ) -> Result<RowHead> {
        let s = &study.settings;
        let m = &prep.metrics;
        let j = wave_power_w_m(
            &prep.spectrum,
            s.water_depth_m,
            self.rho,
            study.pump.fluid.gravity_m_s2,
        )?;
        // A calm (every density 0) has no period: Te = m-1/m0 is 0/0. Its row says 0 s, and
        // the pump, driven by a zero force, delivers what it delivers at rest.
        let calm = m.m0 == 0.0;
        let (te_s, tp_s) = if calm {
            (0.0, 0.0)
        } else {
            (rec.te_given_s.unwrap_or(m.te_s), m.tp_s)
        };
        Ok(RowHead {
            time_s: rec.time_s,
            hm0_m: m.hm0_m,
            te_s,
            tp_s,
            energy_flux_w_m: j,
            duration_weight_s: rec.weight_s,
        })
    }

    fn row(&self, study: &Study, rec: &SeaRecord) -> Result<RecordRow> {
        let prep = self.prepare(study, rec)?;
        let head = self.head(study, rec, &prep)?;
        let mut sums = FigureSums::default();
        for r in 0..self.realisations {
            let (st, check) = self.simulate(study, &study.pump, rec, &prep, r)?;
            if let Some(v) = check.violation() {
                return Err(Error::model(
                    format!("realisation {r}"),
                    format!("the run fails its physical check: {v}"),
                ));
            }
            sums.add(&st);
        }
        Ok(head.row(&sums.means(), study.settings.required_min_flow_m3_s))
    }
}

/// The parts of a [`RecordRow`] that come from the record's sea state alone.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct RowHead {
    pub time_s: i64,
    pub hm0_m: f64,
    pub te_s: f64,
    pub tp_s: f64,
    pub energy_flux_w_m: f64,
    pub duration_weight_s: f64,
}

/// The pump's figures of a record: means over realisations (simulated, or interpolated
/// from a table's nodes).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct RecordMeans {
    pub mean_flow_m3_s: f64,
    pub mean_power_w: f64,
    pub peak_rod_force_n: f64,
    pub cavitation_share: f64,
}

/// Sums over realisations of the figures of [`RecordMeans`] (and of the squared flow).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct FigureSums {
    pub n: u32,
    pub flow: f64,
    pub flow_sq: f64,
    pub power: f64,
    pub force: f64,
    pub cavitation: f64,
}

impl FigureSums {
    /// Add one realisation.
    pub(crate) fn add(&mut self, st: &RealisationStats) {
        self.n += 1;
        self.flow += st.mean_flow_m3_s;
        self.flow_sq += st.mean_flow_m3_s * st.mean_flow_m3_s;
        self.power += st.mean_hydraulic_power_w;
        self.force += st.peak_rod_force_n;
        self.cavitation += st.cavitation_time_fraction;
    }

    /// Add the realisations of `other`.
    pub(crate) fn merge(&mut self, other: &FigureSums) {
        self.n += other.n;
        self.flow += other.flow;
        self.flow_sq += other.flow_sq;
        self.power += other.power;
        self.force += other.force;
        self.cavitation += other.cavitation;
    }

    /// The means.
    pub(crate) fn means(&self) -> RecordMeans {
        let k = self.n as f64;
        RecordMeans {
            mean_flow_m3_s: self.flow / k,
            mean_power_w: self.power / k,
            peak_rod_force_n: self.force / k,
            cavitation_share: self.cavitation / k,
        }
    }

    /// Sample standard deviation of the realisations' mean flows [m^3/s] (0 for one).
    pub(crate) fn flow_sd(&self) -> f64 {
        if self.n < 2 {
            return 0.0;
        }
        let k = self.n as f64;
        let var = (self.flow_sq - self.flow * self.flow / k) / (k - 1.0);
        var.max(0.0).sqrt()
    }
}

impl RowHead {
    /// The row of this record with the pump's figures `m` (shortfall below `q_min`).
    pub(crate) fn row(&self, m: &RecordMeans, q_min: f64) -> RecordRow {
        let j = self.energy_flux_w_m;
        let (q, p) = (m.mean_flow_m3_s, m.mean_power_w);
        RecordRow {
            time_s: self.time_s,
            hm0_m: self.hm0_m,
            te_s: self.te_s,
            tp_s: self.tp_s,
            energy_flux_w_m: j,
            duration_weight_s: self.duration_weight_s,
            mean_flow_m3_s: q,
            mean_power_w: p,
            capture_width_m: if j > 0.0 { p / j } else { 0.0 },
            peak_rod_force_n: m.peak_rod_force_n,
            cavitation_share: m.cavitation_share,
            shortfall: q < q_min,
        }
    }
}

/// The error of realisation `r` of record `rec` that fails its physical checks.
pub(crate) fn record_violation(set: &RecordSet, rec: &SeaRecord, r: u32, v: Violation) -> Error {
    Error::model(
        format!("{}, realisation {r}", record_context(set, rec)),
        format!("the run fails its physical check: {v}"),
    )
}

/// A record's place in the error messages: its time and its file and line.
pub(crate) fn record_context(set: &RecordSet, rec: &SeaRecord) -> String {
    format!(
        "record {} ({}:{})",
        format_iso8601(rec.time_s),
        set.files[rec.file].display(),
        rec.line
    )
}

/// Evaluate records `range` of `set` (rayon; rows in record order, bit-identical for any
/// thread count). `progress` ticks once per record.
pub(crate) fn evaluate_records(
    study: &Study,
    set: &RecordSet,
    range: std::ops::Range<usize>,
    progress: Option<&ProgressBar>,
) -> Result<Vec<RecordRow>> {
    let Some(first) = set.records.first() else {
        return Ok(Vec::new());
    };
    let s = &study.settings;
    let plan = Plan::new(study, first, s.seed, s.realisations)?;
    let mut rows = Vec::with_capacity(range.len());
    // In chunks: rayon collects a `Result<Vec>` through a linked list of pieces, which would
    // hold every row twice at the end.
    for chunk in set.records[range].chunks(EVALUATION_CHUNK) {
        rows.extend(evaluate_chunk(study, set, &plan, chunk, progress)?);
    }
    Ok(rows)
}

/// Records evaluated per parallel batch (rows in order; the batch size does not change them).
const EVALUATION_CHUNK: usize = 4096;

fn evaluate_chunk(
    study: &Study,
    set: &RecordSet,
    plan: &Plan,
    chunk: &[SeaRecord],
    progress: Option<&ProgressBar>,
) -> Result<Vec<RecordRow>> {
    // Collected in record order, then the first error in that order (a parallel collect into
    // a `Result` would hand back whichever failing record finished first).
    let rows: Vec<Result<RecordRow>> = chunk
        .par_iter()
        .map(|rec| {
            let row = plan
                .row(study, rec)
                .map_err(|e| Error::value(record_context(set, rec), e.to_string()).because(e));
            if let Some(p) = progress {
                p.inc(1);
            }
            row
        })
        .collect();
    rows.into_iter().collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::rows::{columns_of, fields_of};

    /// A row written as [`RecordFigures`] and read back with [`RecordRow::from_figures`] is
    /// the same row: the two share one column order (the shard files depend on it).
    #[test]
    fn record_figures_read_back_in_their_column_order() {
        let figures: [f64; RECORD_FIGURES] = std::array::from_fn(|i| 0.5 + i as f64);
        let row = RecordRow::from_figures(1_000_000_020, figures, true);
        let text = fields_of(&RecordFigures::from(&row)).unwrap();
        let back: Vec<f64> = text.iter().map(|t| t.parse().unwrap()).collect();
        assert_eq!(back, figures);
        assert_eq!(columns_of::<RecordFigures>().len(), RECORD_FIGURES);
        assert_eq!(columns_of::<RecordFigures>()[0], "hm0_m");
        assert_eq!(row.hm0_m, 0.5);
        assert_eq!(row.cavitation_share, 9.5);
    }
}
