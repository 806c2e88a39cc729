//! `summary.json` of a scatter study as a type: written by serde, read back by tests and
//! tools as [`StudySummary`]. The file's keys are sorted at every level (it is written
//! through a `serde_json::Value`, as it always was).

use crate::drive::Drive;
use crate::pump::{Heads, PumpParams};
use crate::solve::stepper::DriveTerms;
use crate::study::config::{RegularSettings, Study, StudySettings};
use crate::study::montecarlo::SeaStateStats;
use crate::study::run::{StudyResult, Timing};
use crate::study::transfer::{MatrixCell, RegularPoint, YearSummary};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// `pump` of the summary.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PumpSummary {
    pub params: PumpParams,
    pub heads: Heads,
    /// Names of the enabled effects.
    pub effects: Vec<String>,
}

/// `summary.json` of a scatter study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StudySummary {
    pub name: String,
    pub description: Option<String>,
    pub study_file: PathBuf,
    pub sea_state_file: PathBuf,
    pub settings: StudySettings,
    pub regular_settings: Option<RegularSettings>,
    pub drive: Drive,
    pub drive_terms: DriveTerms,
    pub pump: PumpSummary,
    pub year: YearSummary,
    pub sea_states: Vec<SeaStateStats>,
    pub matrix: Vec<MatrixCell>,
    pub regular: Vec<RegularPoint>,
    pub timing: Timing,
}

impl StudySummary {
    /// The summary of a study's result.
    pub fn of(study: &Study, result: &StudyResult) -> StudySummary {
        StudySummary {
            name: study.name.clone(),
            description: study.description.clone(),
            study_file: study.path.clone(),
            sea_state_file: study.settings.sea_states_file.clone(),
            settings: study.settings.clone(),
            regular_settings: study.regular.clone(),
            drive: study.drive.clone(),
            drive_terms: study.drive.terms(),
            pump: PumpSummary {
                params: study.pump.params.clone(),
                heads: study.pump.heads,
                effects: study
                    .pump
                    .effects
                    .enabled_names()
                    .iter()
                    .map(|s| s.to_string())
                    .collect(),
            },
            year: result.year,
            sea_states: result.sea_states.clone(),
            matrix: result.matrix.clone(),
            regular: result.regular.clone(),
            timing: result.timing,
        }
    }
}
