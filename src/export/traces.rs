//! 3D trajectories by re-simulation (see the module doc): the trials
//! asked for re-run from the nearest checkpoint and checked against the
//! recording ([`retrace`]), and their steps written as Foxglove scene
//! updates and frame transforms ([`write_traces`]).

use std::collections::BTreeMap;
use std::io::{Seek, Write};

use serde_json::{Value, json};

use super::timeline;
use crate::error::{Error, Result};
use crate::experiment::{Experiment, Outcome, TraceStep};
use crate::record::Recording;
use crate::sim::{Arm, N_OBSTACLES, N_SPHERES, World};

fn xyz() -> Value {
    json!({"type": "object", "properties": {"x": {"type": "number"}, "y": {"type": "number"}, "z": {"type": "number"}}, "required": ["x", "y", "z"]})
}

fn time() -> Value {
    json!({"type": "object", "properties": {"sec": {"type": "integer", "minimum": 0}, "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999u32}}, "required": ["sec", "nsec"]})
}

fn quat() -> Value {
    json!({"type": "object", "properties": {"x": {"type": "number"}, "y": {"type": "number"}, "z": {"type": "number"}, "w": {"type": "number"}}, "required": ["x", "y", "z", "w"]})
}

fn colour() -> Value {
    json!({"type": "object", "properties": {"r": {"type": "number", "minimum": 0, "maximum": 1}, "g": {"type": "number", "minimum": 0, "maximum": 1}, "b": {"type": "number", "minimum": 0, "maximum": 1}, "a": {"type": "number", "minimum": 0, "maximum": 1}}, "required": ["r", "g", "b", "a"]})
}

fn pose() -> Value {
    json!({"type": "object", "properties": {"position": xyz(), "orientation": quat()}, "required": ["position", "orientation"]})
}

/// The JSON Schemas of the trajectory channels, by schema name: the subset
/// of Foxglove's well-known message types that cgrail writes (Foxglove
/// recognises them by name).
pub fn foxglove_schemas() -> Vec<(&'static str, Value)> {
    let num = json!({"type": "number"});
    let shape = json!({"type": "object", "properties": {"pose": pose(), "size": xyz(), "color": colour()}, "required": ["pose", "size", "color"]});
    let line = json!({"type": "object", "properties": {
        "type": {"type": "integer", "enum": [0, 1, 2]}, "pose": pose(), "thickness": num, "scale_invariant": {"type": "boolean"},
        "points": {"type": "array", "items": xyz()}, "color": colour(), "colors": {"type": "array", "items": colour()},
        "indices": {"type": "array", "items": {"type": "integer", "minimum": 0}}},
        "required": ["type", "pose", "thickness", "scale_invariant", "points", "color", "colors", "indices"]});
    let entity = json!({"type": "object", "properties": {
        "timestamp": time(), "frame_id": {"type": "string"}, "id": {"type": "string"}, "lifetime": time(),
        "frame_locked": {"type": "boolean"}, "metadata": {"type": "array"},
        "cubes": {"type": "array", "items": shape}, "spheres": {"type": "array", "items": shape},
        "lines": {"type": "array", "items": line}},
        "required": ["timestamp", "frame_id", "id", "lifetime", "frame_locked", "cubes", "spheres", "lines"]});
    let draft = "https://json-schema.org/draft/2020-12/schema";
    vec![
        (
            "foxglove.SceneUpdate",
            json!({"$schema": draft, "title": "foxglove.SceneUpdate", "type": "object", "properties": {
                "deletions": {"type": "array"}, "entities": {"type": "array", "items": entity}}, "required": ["deletions", "entities"]}),
        ),
        (
            "foxglove.FrameTransform",
            json!({"$schema": draft, "title": "foxglove.FrameTransform", "type": "object", "properties": {
                "timestamp": time(), "parent_frame_id": {"type": "string"}, "child_frame_id": {"type": "string"},
                "translation": xyz(), "rotation": quat()},
                "required": ["timestamp", "parent_frame_id", "child_frame_id", "translation", "rotation"]}),
        ),
    ]
}

/// Topics of the trajectory channels, with their schema names.
pub const TRACE_TOPICS: [(&str, &str); 2] = [
    ("/scene", "foxglove.SceneUpdate"),
    ("/scoop", "foxglove.FrameTransform"),
];

fn stamp(ns: u64) -> Value {
    json!({"sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000})
}

fn p(v: &nalgebra::Point3<f64>) -> Value {
    json!({"x": v.x, "y": v.y, "z": v.z})
}

fn rgba(r: f64, g: f64, b: f64, a: f64) -> Value {
    json!({"r": r, "g": g, "b": b, "a": a})
}

fn at(v: &nalgebra::Point3<f64>) -> Value {
    json!({"position": p(v), "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}})
}

/// The scene after one step of a traced trial, as a `foxglove.SceneUpdate`.
fn scene_message(world: &World, ns: u64, lit: [bool; N_SPHERES]) -> Value {
    let scene = world.scene();
    let context = world.context();
    let d = 2.0 * scene.sphere_radius;
    let spheres: Vec<Value> = (0..N_SPHERES)
        .map(|i| {
            let c = if lit[i] { rgba(0.1, 0.85, 0.2, 1.0) } else { rgba(0.85, 0.85, 0.8, 1.0) };
            json!({"pose": at(&scene.spheres[i]), "size": {"x": d, "y": d, "z": d}, "color": c})
        })
        .chain(Arm::ALL.iter().map(|&arm| {
            let s = 2.0 * scene.sensor_radius();
            json!({"pose": at(&world.scoop_centre(arm)), "size": {"x": s, "y": s, "z": s}, "color": rgba(1.0, 0.8, 0.0, 1.0)})
        }))
        .collect();
    let cubes: Vec<Value> = (0..N_OBSTACLES)
        .filter(|&i| crate::sim::obstacle_present(context, i))
        .map(|i| {
            let o = &scene.obstacles[i];
            json!({"pose": at(&o.centre), "size": {"x": 2.0 * o.half.x, "y": 2.0 * o.half.y, "z": 2.0 * o.half.z}, "color": rgba(0.55, 0.35, 0.2, 0.9)})
        })
        .collect();
    let lines: Vec<Value> = Arm::ALL
        .iter()
        .map(|&arm| {
            let pose = world.pose(arm);
            json!({"type": 0, "pose": at(&nalgebra::Point3::origin()), "thickness": 0.02, "scale_invariant": false,
                "points": [p(&pose.shoulder), p(&pose.elbow), p(&pose.wrist), p(&pose.scoop)],
                "color": rgba(0.15, 0.3, 0.9, 1.0), "colors": [], "indices": []})
        })
        .collect();
    json!({"deletions": [], "entities": [{
        "timestamp": stamp(ns), "frame_id": "world", "id": "cgrail", "lifetime": stamp(0), "frame_locked": false,
        "metadata": [], "cubes": cubes, "spheres": spheres, "lines": lines}]})
}

/// Re-run the trials `wanted` (ascending, deduplicated) of `rec`, checking
/// each against the recording, and return their step traces.
pub fn retrace(rec: &Recording, wanted: &[u64]) -> Result<Vec<(u64, Vec<TraceStep>)>> {
    retrace_with_progress(rec, wanted, &mut |_, _| {})
}

/// [`retrace`], calling `progress(done, total)` after each wanted trial.
pub fn retrace_with_progress(
    rec: &Recording,
    wanted: &[u64],
    progress: &mut dyn FnMut(u64, u64),
) -> Result<Vec<(u64, Vec<TraceStep>)>> {
    if rec.header.is_open() {
        return crate::record::outside::retrace_open(rec, wanted, progress);
    }
    let path = &rec.path;
    let mut out = Vec::new();
    let mut exp: Option<Experiment> = None;
    for &t in wanted {
        let Some(recorded) = rec.record(t) else {
            return Err(Error::Invalid(format!(
                "{}: trial {t} is not in the recording (it holds trials {})",
                path.display(),
                crate::record::reader::ranges_text(&rec.intact())
            )));
        };
        // Jump to the nearest checkpoint when it is ahead of where we are.
        let ahead = rec
            .checkpoint_at_or_before(t)
            .filter(|c| exp.as_ref().is_none_or(|e| c.trials > e.next_trial_index()));
        if let Some(c) = ahead {
            exp = Some(Experiment::restore(
                &rec.header.spec,
                &rec.checkpoint_state(c)?,
            )?);
        } else if exp.is_none() {
            exp = Some(Experiment::new(&rec.header.spec)?);
        }
        let e = exp.as_mut().expect("set above");
        while e.next_trial_index() < t {
            e.step_trial();
        }
        let mut trace = Vec::new();
        let again = e.step_trial_traced(&mut trace);
        if &again != recorded {
            return Err(Error::Format {
                path: path.clone(),
                message: format!(
                    "re-running trial {t} does not give the recorded decisions (a recording of another cgrail version?): `cgrail replay {}` shows where they part",
                    path.display()
                ),
            });
        }
        out.push((t, trace));
        progress(out.len() as u64, wanted.len() as u64);
    }
    Ok(out)
}

/// Add the trajectory channels to `w` and write every step of `traces`
/// (from [`retrace`]) of recording `rec` at the log times of `timeline`.
pub fn write_traces<W: Write + Seek>(
    w: &mut mcap::Writer<W>,
    rec: &Recording,
    traces: &[(u64, Vec<TraceStep>)],
    timeline: &timeline::Timeline,
) -> Result<()> {
    if traces.is_empty() {
        return Ok(());
    }
    let err = |e: mcap::McapError| Error::Format {
        path: rec.path.clone(),
        message: format!("cannot write the trajectories: {e}"),
    };
    let schemas = foxglove_schemas();
    let mut channel = BTreeMap::new();
    for (topic, schema_name) in TRACE_TOPICS {
        let (_, schema) = schemas
            .iter()
            .find(|(n, _)| *n == schema_name)
            .expect("every topic has a schema");
        let sid = w
            .add_schema(schema_name, "jsonschema", schema.to_string().as_bytes())
            .map_err(err)?;
        let cid = w
            .add_channel(sid, topic, "json", &BTreeMap::new())
            .map_err(err)?;
        channel.insert(topic, cid);
    }
    let mut seq: BTreeMap<&str, u32> = BTreeMap::new();
    let mut put =
        |w: &mut mcap::Writer<W>, topic: &'static str, ns: u64, v: &Value| -> Result<()> {
            let s = seq.entry(topic).or_insert(0);
            *s += 1;
            let header = mcap::records::MessageHeader {
                channel_id: channel[topic],
                sequence: *s,
                log_time: ns,
                publish_time: ns,
            };
            w.write_to_known_channel(&header, v.to_string().as_bytes())
                .map_err(err)
        };
    let mut world = World::new(&rec.header.spec.config.world)?;
    for (t, steps) in traces {
        let Some(r) = rec.record(*t) else {
            continue; // retrace only returns intact trials
        };
        world.reset(r.context);
        // An outside agent moves both arms each step: two trace entries.
        let per = if rec.header.is_open() { 2 } else { 1 };
        let n = steps.len() / per;
        for (s, st) in steps.chunks(per).enumerate() {
            let ns = timeline.step_time(*t, s as u64);
            for st in st {
                let arm = if st.arm == 0 { Arm::Left } else { Arm::Right };
                world.set_joints(arm, st.joints);
            }
            let mut lit = [false; N_SPHERES];
            if s + 1 == n
                && let Outcome::Sphere(i) = r.outcome
            {
                lit[i as usize] = true;
            }
            put(w, "/scene", ns, &scene_message(&world, ns, lit))?;
            for a in Arm::ALL {
                let c = world.scoop_centre(a);
                let child = if a == Arm::Left {
                    "scoop_left"
                } else {
                    "scoop_right"
                };
                let tf = json!({"timestamp": stamp(ns), "parent_frame_id": "world", "child_frame_id": child,
                    "translation": p(&c), "rotation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}});
                put(w, "/scoop", ns, &tf)?;
            }
        }
        w.flush().map_err(err)?;
    }
    Ok(())
}
