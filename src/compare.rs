//! Field-by-field comparison of two trial records: the one notion of "the
//! same decision" that `replay` (recorded vs re-executed), `diff` (two
//! recordings) and `record --resume` (a cut file vs its continuation) share,
//! and the one-line description of a record their reports show around a
//! divergence.
//!
//! # Design
//!
//! Records are compared by their postcard bytes (the canonical encoding
//! that `record::schema` writes to the `/trial` channel), which equal exactly when
//! every field is bit-identical (floats included). Only when they differ
//! are both turned into `serde_json` values and walked in field order to
//! name the first differing field, e.g. `goal_probabilities[1]` or
//! `transfer.copied`; floats there are compared by their bits and printed
//! in the shortest form that reads back to the same bits. The walk knows no
//! field names, so fields added to the record are compared without change
//! here.

use serde::Serialize;
use serde_json::Value;

use crate::experiment::TrialRecord;

/// How many decisions before a divergence a report shows.
pub const CONTEXT_TRIALS: usize = 3;

/// The first field in which two records differ.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FieldDifference {
    /// Field path, e.g. `goal_probabilities[1]`, `transfer.copied`.
    pub path: String,
    /// The value in the first record (compact JSON).
    pub a: String,
    /// The value in the second record (compact JSON).
    pub b: String,
}

/// The first field (in declaration order) where `a` and `b` differ, or
/// `None` when they are bit-identical.
pub fn first_field_difference(a: &TrialRecord, b: &TrialRecord) -> Option<FieldDifference> {
    first_difference(a, b)
}

/// [`first_field_difference`] of any two records of one serde type (an
/// outside agent's [`crate::record::outside::OpenTrial`]s among them).
pub fn first_difference<T: Serialize>(a: &T, b: &T) -> Option<FieldDifference> {
    let ea = encode(a);
    let eb = encode(b);
    if ea == eb {
        return None;
    }
    let va = serde_json::to_value(a).unwrap_or(Value::Null);
    let vb = serde_json::to_value(b).unwrap_or(Value::Null);
    let mut path = String::new();
    Some(
        walk(&va, &vb, &mut path).unwrap_or_else(|| FieldDifference {
            // Bit patterns JSON cannot show (NaN payloads).
            path: "(a NaN payload)".into(),
            a: hex(&ea),
            b: hex(&eb),
        }),
    )
}

fn hex(b: &[u8]) -> String {
    b.iter().map(|x| format!("{x:02x}")).collect()
}

fn leaf(a: &Value, b: &Value, path: &str) -> FieldDifference {
    FieldDifference {
        path: if path.is_empty() {
            "(record)".into()
        } else {
            path.to_string()
        },
        a: a.to_string(),
        b: b.to_string(),
    }
}

fn walk(a: &Value, b: &Value, path: &mut String) -> Option<FieldDifference> {
    match (a, b) {
        (Value::Object(ma), Value::Object(mb)) => {
            // Keys are in declaration order (serde_json's `preserve_order`); other
            // keys mean another enum variant or Option state: report the whole value.
            if ma.keys().ne(mb.keys()) {
                return Some(leaf(a, b, path));
            }
            for (k, va) in ma {
                let vb = &mb[k];
                let len = path.len();
                if !path.is_empty() {
                    path.push('.');
                }
                path.push_str(k);
                if let Some(d) = walk(va, vb, path) {
                    return Some(d);
                }
                path.truncate(len);
            }
            None
        }
        (Value::Array(xa), Value::Array(xb)) => {
            for (i, (va, vb)) in xa.iter().zip(xb).enumerate() {
                let len = path.len();
                path.push_str(&format!("[{i}]"));
                if let Some(d) = walk(va, vb, path) {
                    return Some(d);
                }
                path.truncate(len);
            }
            if xa.len() != xb.len() {
                let mut d = leaf(a, b, path);
                d.path = format!("{}.len", d.path);
                d.a = xa.len().to_string();
                d.b = xb.len().to_string();
                return Some(d);
            }
            None
        }
        (Value::Number(na), Value::Number(nb)) => {
            let same = match (na.as_u64(), nb.as_u64(), na.as_i64(), nb.as_i64()) {
                (Some(x), Some(y), _, _) => x == y,
                (_, _, Some(x), Some(y)) => x == y,
                _ => match (na.as_f64(), nb.as_f64()) {
                    (Some(x), Some(y)) => x.to_bits() == y.to_bits(),
                    _ => false,
                },
            };
            (!same).then(|| leaf(a, b, path))
        }
        _ => (a != b).then(|| leaf(a, b, path)),
    }
}

/// The canonical bytes of a record: its postcard encoding (what
/// `record::schema::encode_trial` writes).
fn encode<T: Serialize>(r: &T) -> Vec<u8> {
    postcard::to_stdvec(r).expect("a record always serialises")
}

/// The target sphere of each goal index discovered in `records` before
/// trial `t` (`u8::MAX` where the index was not seen), for naming goals in
/// reports.
pub fn goal_spheres_before<'a>(
    records: impl IntoIterator<Item = &'a TrialRecord>,
    t: u64,
) -> Vec<u8> {
    let mut spheres = Vec::new();
    for r in records.into_iter().filter(|r| r.trial < t) {
        for &(g, s) in &r.discovered_goals {
            let g = g as usize;
            if spheres.len() <= g {
                spheres.resize(g + 1, u8::MAX);
            }
            spheres[g] = s;
        }
    }
    spheres
}

/// One line describing a trial's decisions, for reports; a goal is named
/// by its index (the record's) and its target sphere from `goal_spheres`
/// (see [`goal_spheres_before`]), e.g. `goal 1 (centre)`.
pub fn describe(r: &TrialRecord, goal_spheres: &[u8]) -> String {
    let opt = |x: Option<String>| x.unwrap_or_else(|| "-".into());
    let goal = |g: u8| match goal_spheres.get(g as usize) {
        Some(&s) if (s as usize) < crate::metrics::SPHERE_NAMES.len() => {
            format!("{g} ({})", crate::metrics::SPHERE_NAMES[s as usize])
        }
        _ => g.to_string(),
    };
    format!(
        "trial {}: context {:03x}, goal {}, arm {}, expert {}, {:?}{}, {} steps",
        r.trial,
        r.context,
        opt(r.goal.map(goal)),
        r.arm,
        opt(r.expert.map(|e| e.to_string())),
        r.outcome,
        if r.success { " (success)" } else { "" },
        r.steps
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiment::{Outcome, Transfer};

    /// A real record (so new fields are covered), with known values set.
    fn rec() -> TrialRecord {
        let spec = crate::experiment::RunSpec {
            system: crate::agent::System::CGrail,
            seed: 0,
            trials: 1,
            config: Default::default(),
        };
        let mut r = crate::experiment::Experiment::new(&spec)
            .unwrap()
            .step_trial();
        r.goal_contexts = vec![1, 2];
        r.goal_probabilities = vec![0.25, 0.75];
        r.prior = 0.1;
        r.transfer = Some(Transfer {
            teacher: 2,
            teacher_context: 7,
            copied: false,
        });
        r.outcome = Outcome::Sphere(1);
        r
    }

    #[test]
    fn equal_records_have_no_difference() {
        assert_eq!(first_field_difference(&rec(), &rec()), None);
    }

    #[test]
    fn names_a_vector_element() {
        let mut b = rec();
        b.goal_probabilities[1] = 0.7500000000000001;
        let d = first_field_difference(&rec(), &b).unwrap();
        assert_eq!(d.path, "goal_probabilities[1]");
        assert_eq!(d.a, "0.75");
        assert_eq!(d.b, "0.7500000000000001");
    }

    #[test]
    fn names_a_nested_field() {
        let mut b = rec();
        b.transfer.as_mut().unwrap().copied = true;
        let d = first_field_difference(&rec(), &b).unwrap();
        assert_eq!(d.path, "transfer.copied");
    }

    #[test]
    fn negative_zero_differs_from_zero() {
        let mut a = rec();
        let mut b = rec();
        a.prior = 0.0;
        b.prior = -0.0;
        let d = first_field_difference(&a, &b).unwrap();
        assert_eq!(d.path, "prior");
    }

    #[test]
    fn a_changed_variant_and_length_are_named() {
        let mut b = rec();
        b.outcome = Outcome::Timeout;
        assert_eq!(first_field_difference(&rec(), &b).unwrap().path, "outcome");
        let mut c = rec();
        c.goal_contexts.push(9);
        let d = first_field_difference(&rec(), &c).unwrap();
        assert_eq!(
            (d.path.as_str(), d.a.as_str(), d.b.as_str()),
            ("goal_contexts.len", "2", "3")
        );
    }

    #[test]
    fn describe_names_a_goal_by_its_sphere_as_discovered_before() {
        let mut first = rec();
        first.trial = 0;
        first.discovered_goals = vec![(0, 2), (1, 0)];
        let mut r = rec();
        r.trial = 5;
        r.goal = Some(0);
        let spheres = goal_spheres_before([&first, &r], 5);
        assert_eq!(spheres, vec![2, 0]);
        assert!(
            describe(&r, &spheres).contains("goal 0 (right)"),
            "{}",
            describe(&r, &spheres)
        );
        r.goal = Some(1);
        assert!(describe(&r, &spheres).contains("goal 1 (left)"));
        // A goal not discovered before the trial keeps its bare index.
        assert!(describe(&r, &[]).contains("goal 1,"));
        // Discoveries at or after the trial do not count.
        assert!(goal_spheres_before([&first], 0).is_empty());
    }
}
