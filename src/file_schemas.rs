//! JSON Schemas (draft 2020-12) of every JSON file place-cloud writes, generated from
//! the serde types with `schemars`, so a new field is a matter of regenerating:
//! `place-cloud schemas docs/schemas` (hidden) writes them, and a test fails when the
//! committed files differ from the generated ones.

use crate::{Error, Result};
use serde_json::Value;
use std::path::{Path, PathBuf};

/// One schema: its file name in `docs/schemas/`, what it describes, and the schema.
#[derive(Debug, Clone)]
pub struct FileSchema {
    /// File name (`arrangement.schema.json`).
    pub file: &'static str,
    /// The files it describes (`OUT/arrangement.json`).
    pub describes: &'static str,
    /// The schema.
    pub schema: Value,
}

/// Every schema, in documentation order.
pub fn file_schemas() -> Vec<FileSchema> {
    use crate::job::BatchSummary;
    use crate::rating::{RatingKey, RatingTable, KEY_FORMAT};
    use crate::report::{ArrangementReport, InspectReport};
    use crate::synth::benchmark::{BenchmarkIndex, INDEX_FORMAT};
    use crate::synth::scene_file::{SceneFile, SCENE_FORMAT};
    let of = |s: schemars::Schema| s.to_value();
    vec![
        entry(
            "arrangement.schema.json",
            "arrangement.json of the main job (and its --json output)",
            of(schemars::schema_for!(ArrangementReport)),
            Some(crate::report::ARRANGEMENT_FORMAT),
        ),
        entry(
            "inspect.schema.json",
            "inspect.json of `inspect --out` (and `inspect --json`)",
            of(schemars::schema_for!(InspectReport)),
            Some(crate::report::INSPECT_FORMAT),
        ),
        entry(
            "batch-summary.schema.json",
            "summary.json (or summary-I-of-N.json) of `batch`",
            of(schemars::schema_for!(BatchSummary<'static>)),
            Some(crate::job::BATCH_SUMMARY_FORMAT),
        ),
        entry(
            "scene.schema.json",
            "ROOM/scene.json of a benchmark written by `synth`",
            of(schemars::schema_for!(SceneFile)),
            Some(SCENE_FORMAT),
        ),
        entry(
            "benchmark-index.schema.json",
            "index.json of a benchmark written by `synth`",
            of(schemars::schema_for!(BenchmarkIndex)),
            Some(INDEX_FORMAT),
        ),
        entry(
            "model.schema.json",
            "the model file written by `train`",
            of(crate::model::model_file::model_file_schema()),
            Some(crate::model::HumanModel::FORMAT),
        ),
        entry(
            "eval.schema.json",
            "RESULTS/eval.json of `eval`",
            of(schemars::schema_for!(
                crate::evaluation::table1::EvalFile<'static>
            )),
            Some(crate::evaluation::table1::EVAL_FORMAT),
        ),
        entry(
            "rating-key.schema.json",
            "key.json of `rate export`",
            of(schemars::schema_for!(RatingKey)),
            Some(KEY_FORMAT),
        ),
        entry(
            "rating-table.schema.json",
            "the output of `rate summarize --json` (Table 2)",
            of(schemars::schema_for!(RatingTable)),
            None,
        ),
        entry(
            "generated-scene.schema.json",
            "clouds/*.scene.json, the ground truth of the committed clouds",
            of(schemars::schema_for!(crate::synth::SceneFacts)),
            Some("place-cloud/generated-scene@1"),
        ),
    ]
}

/// A schema with its `$id` and, when the file has a fixed `format`, that value as a
/// `const`.
fn entry(
    file: &'static str,
    describes: &'static str,
    mut schema: Value,
    format: Option<&str>,
) -> FileSchema {
    if let Some(obj) = schema.as_object_mut() {
        obj.insert(
            "$id".into(),
            Value::String(format!("https://place-cloud.invalid/schemas/{file}")),
        );
        if let Some(f) = format {
            if let Some(p) = obj
                .get_mut("properties")
                .and_then(|p| p.get_mut("format"))
                .and_then(Value::as_object_mut)
            {
                p.insert("const".into(), Value::String(f.into()));
            }
        }
    }
    FileSchema {
        file,
        describes,
        schema,
    }
}

/// The text of a schema file: pretty JSON and a final newline.
pub fn schema_text(s: &FileSchema) -> String {
    let mut text = serde_json::to_string_pretty(&s.schema).expect("a schema serialises");
    text.push('\n');
    text
}

/// Writes every schema into `dir` (created if missing), each atomically; returns
/// the paths written.
pub fn write_schemas(dir: &Path) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let mut out = Vec::new();
    for s in file_schemas() {
        let path = dir.join(s.file);
        let text = schema_text(&s);
        crate::atomic_write::write_atomic(&path, |w| w.write_all(text.as_bytes()))?;
        out.push(path);
    }
    Ok(out)
}
