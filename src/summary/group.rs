//! Which runs are seeds of one experiment: grouping by system and
//! settings, the labels that say what differs, and the refusal of a run
//! given twice.

use std::collections::BTreeMap;

use serde::Serialize;

use crate::error::{Error, Result};
use crate::record::Recording;

/// A setting by dotted path and its value (TOML text).
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Setting {
    /// `trials` or a config leaf by dotted path, e.g. `world.max_steps`,
    /// `world.sphere_centres[1][2]`.
    pub key: String,
    /// Its value in this group.
    pub value: String,
}

/// Runs with the same system and the same settings (world, agent, number
/// of trials requested): the seeds of one experiment.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Group {
    /// The system.
    pub system: String,
    /// Trials each run asked for.
    pub trials: u64,
    /// [`crate::Config::fingerprint`] of the runs' config.
    pub fingerprint: String,
    /// The system, then `key = value` of the settings that differ between
    /// the groups of this summary (at most [`LABEL_SETTINGS`] of them, then
    /// how many more).
    pub label: String,
    /// Every setting whose value differs between the groups, with this
    /// group's value (empty when there is one group).
    pub differs: Vec<Setting>,
    /// The files, in the order given.
    pub runs: Vec<std::path::PathBuf>,
    /// Their seeds, in the same order (all different).
    pub seeds: Vec<u64>,
}

/// Settings named in a group's label before "and N more".
pub const LABEL_SETTINGS: usize = 3;

/// The settings of a run that are not its system or seed: `trials` and
/// every config leaf.
fn settings(r: &Recording) -> BTreeMap<String, String> {
    let mut m = r.header.spec.config.leaf_settings();
    m.insert("trials".into(), r.header.spec.trials.to_string());
    m
}

/// The group of every recording (index into the returned groups, in order
/// of first appearance). Refuses the same run given twice: the same file,
/// or the same system, settings and seed.
pub fn group(recs: &[Recording]) -> Result<(Vec<Group>, Vec<usize>)> {
    let mut groups: Vec<Group> = Vec::new();
    let mut keys: Vec<(String, u64, String)> = Vec::new();
    let mut leaves: Vec<BTreeMap<String, String>> = Vec::new();
    let mut of = Vec::with_capacity(recs.len());
    for r in recs {
        let spec = &r.header.spec;
        let key = (
            r.header.system_name().to_string(),
            spec.trials,
            spec.config.to_toml(),
        );
        let g = match keys.iter().position(|k| *k == key) {
            Some(g) => g,
            None => {
                keys.push(key);
                leaves.push(settings(r));
                groups.push(Group {
                    system: r.header.system_name().to_string(),
                    trials: spec.trials,
                    fingerprint: spec.config.fingerprint(),
                    label: String::new(),
                    differs: vec![],
                    runs: vec![],
                    seeds: vec![],
                });
                groups.len() - 1
            }
        };
        let grp = &mut groups[g];
        if let Some(i) = grp.seeds.iter().position(|&s| s == spec.seed) {
            let first = &grp.runs[i];
            return Err(Error::Invalid(if *first == r.path {
                format!(
                    "summarize: {} is given twice: a run given twice would count as two \
                     seeds; give each recording once",
                    r.path.display()
                )
            } else {
                format!(
                    "summarize: {} and {} are the same run ({}, seed {}, the same settings): \
                     given twice it would count as two seeds; give each run once (`cgrail \
                     diff {} {}` compares the two files)",
                    first.display(),
                    r.path.display(),
                    r.header.system_name(),
                    spec.seed,
                    first.display(),
                    r.path.display()
                )
            }));
        }
        grp.runs.push(r.path.clone());
        grp.seeds.push(spec.seed);
        of.push(g);
    }
    // The settings whose values are not the same in every group.
    let mut differing: Vec<&String> = Vec::new();
    if groups.len() > 1 {
        let mut all: Vec<&String> = leaves.iter().flat_map(|m| m.keys()).collect();
        all.sort();
        all.dedup();
        // `trials` first, then config fields in sorted order.
        all.sort_by_key(|k| *k != "trials");
        differing = all
            .into_iter()
            .filter(|k| leaves.iter().any(|m| m.get(*k) != leaves[0].get(*k)))
            .collect();
    }
    for (grp, m) in groups.iter_mut().zip(&leaves) {
        grp.differs = differing
            .iter()
            .map(|k| Setting {
                key: (*k).clone(),
                value: m.get(*k).cloned().unwrap_or_else(|| "(absent)".into()),
            })
            .collect();
        grp.label = label(&grp.system, &grp.differs);
    }
    // Labels cut at LABEL_SETTINGS may coincide: then the group number tells them apart.
    let labels: Vec<String> = groups.iter().map(|g| g.label.clone()).collect();
    for (i, g) in groups.iter_mut().enumerate() {
        if labels.iter().filter(|l| **l == g.label).count() > 1 {
            g.label = format!("{} (group {})", g.label, i + 1);
        }
    }
    Ok((groups, of))
}

fn label(system: &str, differs: &[Setting]) -> String {
    let mut l = system.to_string();
    for s in differs.iter().take(LABEL_SETTINGS) {
        l += &format!(", {} = {}", s.key, s.value);
    }
    if differs.len() > LABEL_SETTINGS {
        l += &format!(" and {} more settings", differs.len() - LABEL_SETTINGS);
    }
    l
}
