//! JSON Schemas of the files users write (study, case, campaign), generated from their serde
//! types with `schemars`, so an editor completes and checks keys (docs/schema/README.md).
//!
//! The schemas describe what is typed: every table and key, with unknown keys refused
//! (`additionalProperties: false`, as `deny_unknown_fields` does). Ranges and cross-key rules
//! are checked by the tool itself (docs/limits.md), and the `[optimise]` table of a study is
//! an open object here: `wavepump optimise` checks its keys (docs/optimise.md).

use schemars::generate::SchemaSettings;
use schemars::{JsonSchema, Schema};

/// `(file name under docs/schema/, schema)` of each file kind, in a fixed order.
pub fn file_schemas() -> Vec<(&'static str, Schema)> {
    vec![
        (
            "study.schema.json",
            root::<crate::study::config::StudyFile>("wavepump study file"),
        ),
        (
            "case.schema.json",
            root::<crate::config::case::CaseFile>("wavepump case file"),
        ),
        (
            "campaign.schema.json",
            root::<crate::calibrate::campaign::CampaignFile>("wavepump calibration campaign file"),
        ),
    ]
}

/// The root schema of `T` (draft 2020-12) with its `title`. An optional key also admits
/// `null` in schemars' output; TOML has no null, so in a TOML file it is simply left out.
fn root<T: JsonSchema>(title: &str) -> Schema {
    let mut s = SchemaSettings::draft2020_12()
        .into_generator()
        .into_root_schema_for::<T>();
    s.insert("title".into(), title.into());
    s
}

/// The text checked in for `schema`: pretty JSON and a final newline.
pub fn schema_text(schema: &Schema) -> String {
    let mut t = serde_json::to_string_pretty(schema).expect("a schema is JSON");
    t.push('\n');
    t
}
