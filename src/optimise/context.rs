//! What the checks of `[optimise]` read from the study around it, and the bound on the
//! out-of-sample check's excitation. Filled by [`crate::study::Study::optimise_context`], so
//! the checks do not depend on the study module that calls them.

use crate::config::limits;
use crate::drive::Drive;
use crate::error::{Error, Result};
use crate::pump::Pump;
use std::path::Path;

/// The parts of a checked study that `[optimise]` is checked against.
#[derive(Debug, Clone, Copy)]
pub struct StudyContext<'a> {
    /// The study file (errors name it).
    pub path: &'a Path,
    pub drive: &'a Drive,
    pub pump: &'a Pump,
    /// `[study] dt_s` [s].
    pub dt_s: f64,
    /// `[study] duration_s` [s].
    pub duration_s: f64,
    /// `[study] realisations`.
    pub realisations: u32,
    /// The `[[sea_state]]` entries of the study's sea-state file.
    pub scatter_states: usize,
    /// The records of a record study (`None` for a scatter study).
    pub records: Option<usize>,
}

impl StudyContext<'_> {
    /// The sea states the constraints' indices refer to: the records of a record study, the
    /// scatter's sea states otherwise.
    pub(crate) fn design_states(&self) -> usize {
        self.records.unwrap_or(self.scatter_states)
    }

    /// The realisations of a Monte Carlo model with `factor` x the study's (the out-of-sample
    /// check's), refused naming `optimise.check_realisation_factor` when the excitation it
    /// holds is beyond the study's own size limit (`MAX_STUDY_SAMPLES`).
    pub(crate) fn realisations_times(&self, factor: usize) -> Result<u32> {
        let per_record =
            limits::sample_count(self.duration_s, self.dt_s, limits::MAX_SERIES_SAMPLES)
                .map_err(|e| Error::value("study.duration_s", e))?;
        let realisations = limits::checked_product(
            self.path,
            "optimise.check_realisation_factor",
            "realisations x factor",
            &[u64::from(self.realisations), factor.max(1) as u64],
            u64::from(u32::MAX),
        )?;
        limits::checked_product(
            self.path,
            "optimise.check_realisation_factor",
            "sea states x realisations x factor x samples per record",
            &[self.scatter_states as u64, realisations, per_record],
            limits::MAX_STUDY_SAMPLES,
        )?;
        Ok(realisations as u32)
    }
}
