//! `cgrail export`: a copy of a recording that Foxglove (and any MCAP tool
//! without a postcard decoder) can show and plot.
//!
//! The copy has channel `/trial` with every
//! [`TrialRecord`](crate::experiment::TrialRecord) as JSON
//! (schema encoding `jsonschema`, derived from the same serde layout as the
//! recording's own schema, so new record fields appear without change here),
//! and channel `/performance` with the Section IV-B metric after every trial
//! (`{"trial", "left", "centre", "right"}`). Its header profile is
//! `cgrail-export`, so cgrail's readers refuse it. Log time is simulated and
//! laid out by [`super::timeline`]: trial `t` is at `t` milliseconds (a
//! 50,000-trial run plays in 50 s), plus 8 s for every trial drawn in 3D
//! before it, whose steps play at 10 ms each. The
//! recording's metadata and config attachment are copied; checkpoints are
//! not. The copy is for viewing only: `replay`, `diff` and `summarize` read
//! the original.

use std::collections::BTreeMap;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use serde_json::{Value, json};
use serde_reflection::{ContainerFormat, Format, Registry, VariantFormat};

use crate::error::{Error, Result};
use crate::metrics;
use crate::record::schema;

use super::rows::{OWN_ONLY_COLUMNS, outcome_text};
pub use super::timeline::{NS_PER_STEP, NS_PER_TRIAL, Timeline};
use super::traces::{retrace_with_progress, write_traces};

/// What `cgrail export` should do.
#[derive(Debug, Clone)]
pub struct ExportPlan {
    /// The recording.
    pub input: PathBuf,
    /// The copy to write.
    pub output: PathBuf,
    /// Replace an existing output.
    pub force: bool,
    /// Trials to re-simulate and draw step by step in 3D (see [`super`]).
    pub trajectories: Vec<u64>,
}

/// The default name of the exported copy: `run.mcap` -> `run.foxglove.mcap`.
pub fn default_output(input: &Path) -> PathBuf {
    let stem = input
        .file_stem()
        .map_or("recording".into(), |s| s.to_string_lossy());
    input.with_file_name(format!("{stem}.foxglove.mcap"))
}

/// Write the viewable copy; returns the number of trials exported.
pub fn export(plan: &ExportPlan) -> Result<u64> {
    export_with_progress(plan, &mut |_, _| {})
}

/// [`export`], calling `progress(done, total)` as the trajectories are re-simulated.
pub fn export_with_progress(plan: &ExportPlan, progress: &mut dyn FnMut(u64, u64)) -> Result<u64> {
    let rec = crate::record::read_with_trials(&plan.input)?;
    if !plan.force && plan.output.exists() {
        return Err(Error::Exists {
            path: plan.output.clone(),
            cut: false,
        });
    }
    let mut wanted = plan.trajectories.clone();
    wanted.sort_unstable();
    wanted.dedup();
    let traces = retrace_with_progress(&rec, &wanted, progress)?;
    let path = &plan.output;
    let err = |e: mcap::McapError| Error::Format {
        path: path.clone(),
        message: format!("cannot write the copy: {e}"),
    };
    let file = std::fs::File::create(path).map_err(|e| Error::io(path, e))?;
    let mut w = crate::record::writer::write_options()
        .profile(schema::EXPORT_PROFILE)
        .create(BufWriter::new(file))
        .map_err(err)?;
    w.write_metadata(&mcap::records::Metadata {
        name: schema::METADATA_NAME.into(),
        metadata: rec.header.metadata(),
    })
    .map_err(err)?;
    w.attach(&mcap::Attachment {
        log_time: 0,
        create_time: 0,
        name: schema::CONFIG_ATTACHMENT.into(),
        media_type: "application/toml".into(),
        data: rec.header.spec.config.to_toml().into_bytes().into(),
    })
    .map_err(err)?;
    let trial_schema = serde_json::to_vec(&trial_json_schema()).expect("a schema serialises");
    let sid = w
        .add_schema(schema::TRIAL_SCHEMA_NAME, "jsonschema", &trial_schema)
        .map_err(err)?;
    let none = BTreeMap::new();
    let trial_ch = w
        .add_channel(sid, schema::TRIAL_TOPIC, "json", &none)
        .map_err(err)?;
    let perf_schema = json!({
        "type": "object",
        "title": "cgrail.Performance",
        "description": "Section IV-B performance per target sphere after the trial",
        "properties": {
            "trial": {"type": "integer"},
            "left": {"type": "number"},
            "centre": {"type": "number"},
            "right": {"type": "number"}
        }
    });
    let pid = w
        .add_schema(
            "cgrail.Performance",
            "jsonschema",
            &serde_json::to_vec(&perf_schema).expect("a schema serialises"),
        )
        .map_err(err)?;
    let perf_ch = w
        .add_channel(pid, "/performance", "json", &none)
        .map_err(err)?;
    let timeline = Timeline::new(&wanted, rec.header.spec.config.world.max_steps);
    let mut perf = metrics::Performance::new();
    for r in &rec.records {
        perf.observe(r);
        let time = timeline.trial_start(r.trial);
        let header = |channel_id| mcap::records::MessageHeader {
            channel_id,
            sequence: r.trial as u32,
            log_time: time,
            publish_time: time,
        };
        let data = if rec.header.is_open() {
            // An outside agent's: without what only C-GRAIL's agent decides.
            let mut v = serde_json::to_value(r).expect("a record serialises");
            if let Value::Object(m) = &mut v {
                for k in OWN_ONLY_COLUMNS {
                    m.remove(k);
                }
                if outcome_text(&rec.header, r) == "abandoned" {
                    m.insert("abandoned".into(), Value::Bool(true));
                }
            }
            serde_json::to_vec(&v).expect("a record serialises")
        } else {
            serde_json::to_vec(r).expect("a record serialises")
        };
        w.write_to_known_channel(&header(trial_ch), &data)
            .map_err(err)?;
        let [left, centre, right] = perf.values();
        let p = json!({"trial": r.trial, "left": left, "centre": centre, "right": right});
        w.write_to_known_channel(&header(perf_ch), p.to_string().as_bytes())
            .map_err(err)?;
        if r.trial % 1024 == 1023 {
            w.flush().map_err(err)?;
        }
    }
    write_traces(&mut w, &rec, &traces, &timeline)?;
    w.finish().map_err(err)?;
    Ok(rec.trials())
}

/// A JSON Schema of [`TrialRecord`](crate::experiment::TrialRecord) as serde_json writes it, from its traced layout.
pub fn trial_json_schema() -> Value {
    let reg = schema::trial_layout();
    let mut s = container(&reg, "TrialRecord");
    s["title"] = json!(schema::TRIAL_SCHEMA_NAME);
    s
}

fn container(reg: &Registry, name: &str) -> Value {
    match reg.get(name) {
        Some(ContainerFormat::UnitStruct) => json!({"type": "null"}),
        Some(ContainerFormat::NewTypeStruct(f)) => format(reg, f),
        Some(ContainerFormat::TupleStruct(fs)) => tuple(reg, fs),
        Some(ContainerFormat::Struct(fields)) => object(reg, fields),
        Some(ContainerFormat::Enum(variants)) => {
            let options: Vec<Value> = variants
                .values()
                .map(|v| match &v.value {
                    VariantFormat::Unit | VariantFormat::Variable(_) => {
                        json!({"type": "string", "const": v.name})
                    }
                    VariantFormat::NewType(f) => variant(&v.name, format(reg, f)),
                    VariantFormat::Tuple(fs) => variant(&v.name, tuple(reg, fs)),
                    VariantFormat::Struct(fs) => variant(&v.name, object(reg, fs)),
                })
                .collect();
            json!({ "anyOf": options })
        }
        None => json!({}),
    }
}

fn variant(name: &str, inner: Value) -> Value {
    json!({"type": "object", "properties": { name: inner }, "required": [name]})
}

fn object(reg: &Registry, fields: &[serde_reflection::Named<Format>]) -> Value {
    let mut props = serde_json::Map::new();
    for f in fields {
        props.insert(f.name.clone(), format(reg, &f.value));
    }
    json!({"type": "object", "properties": props})
}

fn tuple(reg: &Registry, fs: &[Format]) -> Value {
    let items: Vec<Value> = fs.iter().map(|f| format(reg, f)).collect();
    json!({"type": "array", "prefixItems": items, "minItems": fs.len(), "maxItems": fs.len()})
}

fn format(reg: &Registry, f: &Format) -> Value {
    match f {
        Format::TypeName(n) => container(reg, n),
        Format::Unit => json!({"type": "null"}),
        Format::Bool => json!({"type": "boolean"}),
        Format::I8
        | Format::I16
        | Format::I32
        | Format::I64
        | Format::I128
        | Format::U8
        | Format::U16
        | Format::U32
        | Format::U64
        | Format::U128 => json!({"type": "integer"}),
        Format::F32 | Format::F64 => json!({"type": "number"}),
        Format::Char | Format::Str => json!({"type": "string"}),
        Format::Bytes => json!({"type": "array", "items": {"type": "integer"}}),
        Format::Option(inner) => json!({"anyOf": [{"type": "null"}, format(reg, inner)]}),
        Format::Seq(inner) => json!({"type": "array", "items": format(reg, inner)}),
        Format::Map { value, .. } => {
            json!({"type": "object", "additionalProperties": format(reg, value)})
        }
        Format::Tuple(fs) => tuple(reg, fs),
        Format::TupleArray { content, size } => {
            json!({"type": "array", "items": format(reg, content), "minItems": size, "maxItems": size})
        }
        Format::Variable(_) => json!({}),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiment::TrialRecord;

    #[test]
    fn the_json_schema_describes_every_record_field() {
        let s = trial_json_schema();
        let props = s["properties"].as_object().unwrap();
        let rec = serde_json::to_value(TrialRecord::default()).unwrap();
        let keys: Vec<&String> = rec.as_object().unwrap().keys().collect();
        assert_eq!(props.keys().collect::<Vec<_>>(), keys);
        assert_eq!(props["steps"]["type"], "integer");
        assert_eq!(props["goal_probabilities"]["items"]["type"], "number");
        assert!(props["outcome"]["anyOf"].is_array());
    }
}
