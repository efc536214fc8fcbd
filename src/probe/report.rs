//! What `cgrail probe` reports (`--format json` is [`ProbeReport`]
//! serialised): the measured figures per arm and per sphere, the verdicts
//! on P1-P4 of [`super`] (`docs/world.md`), and the text form.

use serde::Serialize;

use super::options::{EASY, EASY_SETTINGS, ONE_REACH_BOUND, OTHER_PLATES_BOUND, ProbeOptions};
use super::trace::Ends;
use crate::agent::expert::JOINTS;
use crate::metrics::LOCAL_SETTINGS;

/// Random exploration of one arm.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Exploration {
    /// `"left"` or `"right"`.
    pub arm: &'static str,
    /// How its rollouts end.
    pub ends: Ends,
}

/// A constant actor output of one arm.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Reach {
    /// `"left"` or `"right"`.
    pub arm: &'static str,
    /// The actor outputs (shoulder pitch, roll, yaw, elbow), in `[0, 1]`.
    pub command: [f64; JOINTS],
    /// Its success on the sphere in each of the 8 settings of its own plates.
    pub success: [f64; LOCAL_SETTINGS],
}

/// Where the failures of some reaches of one sphere end.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Misses {
    /// Share of all rollout-context pairs that fail.
    pub failures: f64,
    /// Of the failures: share ending on the sphere's own plates (left, middle, right).
    pub own_plates: [f64; 3],
    /// Of the failures: share ending on other spheres' plates.
    pub other_plates: f64,
    /// Of the failures: share ending on another sphere.
    pub other_spheres: f64,
    /// Of the failures: share timing out.
    pub timeouts: f64,
    /// Of the plate touches: share on other spheres' plates (P4's figure).
    pub other_plate_share: f64,
    /// Mean step of the failures that end on a plate (0 without one).
    pub mean_step: f64,
}

/// An expert whose competence has just passed the detector's threshold:
/// the one reach `B` scaled toward the untrained output,
/// `o = 0.5 + lambda (o_B - 0.5)`, with the noise of the least-trained
/// expert the detector listens to (`noise_sd (1 - scd_expert_level)`: the
/// initial noise when the gate is off), at the smallest `lambda` in
/// `0, 0.1, ..., 1` at which it succeeds more often than
/// `competence_threshold` over all 512 contexts (1 if none does). This is
/// when the smart context detector starts to collect plates.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ThresholdExpert {
    /// The arm of `B`.
    pub arm: &'static str,
    /// How far its mean command has moved from 0.5 toward `B`'s.
    pub lambda: f64,
    /// Its noise sd: `noise_sd (1 - scd_expert_level)`.
    pub noise_sd: f64,
    /// Its success on the sphere over all contexts.
    pub success: f64,
    /// Where its failures end.
    pub misses: Misses,
}

impl Misses {
    /// The failures' ends, one phrase.
    pub fn describe(&self) -> String {
        format!(
            "own plates L/M/R {:.3}/{:.3}/{:.3}, other plates {:.3}, other spheres {:.3}, time-outs {:.3}; plate touches at step {:.0}",
            self.own_plates[0],
            self.own_plates[1],
            self.own_plates[2],
            self.other_plates,
            self.other_spheres,
            self.timeouts,
            self.mean_step
        )
    }

    /// What ends most of the failures ("none" without failures).
    pub fn worst(&self) -> &'static str {
        if self.failures == 0.0 {
            return "none";
        }
        let mut best = ("time-out", self.timeouts);
        for (k, name) in ["own left plate", "own middle plate", "own right plate"]
            .into_iter()
            .enumerate()
        {
            if self.own_plates[k] > best.1 {
                best = (name, self.own_plates[k]);
            }
        }
        if self.other_plates > best.1 {
            best = ("other spheres' plates", self.other_plates);
        }
        if self.other_spheres > best.1 {
            best = ("another sphere", self.other_spheres);
        }
        best.0
    }
}

/// Everything measured about one target sphere.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SphereReport {
    /// Sphere index (0 left, 1 centre, 2 right).
    pub sphere: usize,
    /// Its name.
    pub name: &'static str,
    /// `b(c)`: the best success over (arm, command) per setting `c` of its
    /// own plates (bit k = plate k present: 1 left, 2 middle, 4 right).
    pub b: [f64; LOCAL_SETTINGS],
    /// The reach behind each `b(c)`.
    pub best: Vec<Reach>,
    /// Settings with `b(c) >= 0.9`.
    pub easy_settings: usize,
    /// `B`: the best single reach's success averaged over the 8 settings.
    pub one_reach: f64,
    /// The reach behind `B`.
    pub one_reach_best: Reach,
    /// Where the one reach's failures end, per setting: which plate ends them.
    pub one_reach_misses: Vec<Misses>,
    /// Where the misses of the best reach of each setting end, over all settings.
    pub misses: Misses,
    /// The expert at the detector's threshold (P4's exploration figure).
    pub early: ThresholdExpert,
    /// Per arm: the best success with all of its own plates absent.
    pub free_by_arm: [f64; 2],
    /// The arm whose exploration touches this sphere most often.
    pub exploring_arm: &'static str,
    /// Of that arm's exploration plate touches: the share on other spheres' plates.
    pub exploration_other_plate_share: f64,
}

/// One property's verdict.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Verdict {
    /// Whether it holds.
    pub holds: bool,
    /// The figures it was judged on, one line each.
    pub figures: Vec<String>,
}

/// P1-P4.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Properties {
    /// No retreat.
    #[serde(rename = "P1")]
    pub p1: Verdict,
    /// Every context is easy for some arm.
    #[serde(rename = "P2")]
    pub p2: Verdict,
    /// No one reach serves all.
    #[serde(rename = "P3")]
    pub p3: Verdict,
    /// Parsimony.
    #[serde(rename = "P4")]
    pub p4: Verdict,
}

impl Properties {
    /// Whether all four hold.
    pub fn all_hold(&self) -> bool {
        self.p1.holds && self.p2.holds && self.p3.holds && self.p4.holds
    }
}

/// The whole probe result (`--format json`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ProbeReport {
    /// `"cgrail-probe/1"`.
    pub format: &'static str,
    /// The options used.
    pub options: ProbeOptions,
    /// The noise sd of exploration (the agent's `noise_sd`).
    pub explore_sd: f64,
    /// The agent's noise EMA.
    pub noise_ema: f64,
    /// The judged properties.
    pub properties: Properties,
    /// Random exploration per arm.
    pub exploration: Vec<Exploration>,
    /// Per sphere: reaches, `b`, `B`, misses.
    pub spheres: Vec<SphereReport>,
}

pub(super) fn judge(
    exploration: &[Exploration],
    spheres: &[SphereReport],
    gated: bool,
) -> Properties {
    // P1: per arm, each sphere it can reach (b with its own plates absent,
    // by that arm, >= 0.9) at least as often as its own plates; all plates
    // at most as often as all spheres.
    let mut p1 = Verdict {
        holds: true,
        figures: Vec::new(),
    };
    for (a, e) in exploration.iter().enumerate() {
        let plates: f64 = e.ends.plates.iter().sum();
        let sph: f64 = e.ends.spheres.iter().sum();
        let mut line = format!("{} arm: spheres {:.3} vs plates {:.3}", e.arm, sph, plates);
        if plates > sph {
            p1.holds = false;
            line.push_str(" (fails)");
        }
        for s in spheres {
            if s.free_by_arm[a] < EASY {
                continue;
            }
            let own: f64 = (0..3).map(|k| e.ends.plates[3 * s.sphere + k]).sum();
            let ok = e.ends.spheres[s.sphere] >= own;
            line.push_str(&format!(
                "; {} sphere {:.3} vs its plates {:.3}{}",
                s.name,
                e.ends.spheres[s.sphere],
                own,
                if ok { "" } else { " (fails)" }
            ));
            p1.holds &= ok;
        }
        p1.figures.push(line);
    }
    let p2 = Verdict {
        holds: spheres.iter().all(|s| s.easy_settings >= EASY_SETTINGS),
        figures: spheres
            .iter()
            .map(|s| {
                format!(
                    "{}: b(c) >= {EASY} in {} of 8 settings (b = {})",
                    s.name,
                    s.easy_settings,
                    s.b.map(|x| format!("{x:.2}")).join(" ")
                )
            })
            .collect(),
    };
    let p3 = Verdict {
        holds: spheres.iter().all(|s| s.one_reach <= ONE_REACH_BOUND),
        figures: spheres
            .iter()
            .map(|s| {
                format!(
                    "{}: B = {:.3} (bound {ONE_REACH_BOUND})",
                    s.name, s.one_reach
                )
            })
            .collect(),
    };
    // With the detector gated on the moving expert's level, no failure of
    // an untrained expert can add a feature: its exploration is reported,
    // not judged.
    let p4 = Verdict {
        holds: spheres.iter().all(|s| {
            s.misses.other_plate_share <= OTHER_PLATES_BOUND
                && s.early.misses.other_plate_share <= OTHER_PLATES_BOUND
                && (gated || s.exploration_other_plate_share <= OTHER_PLATES_BOUND)
        }),
        figures: spheres
            .iter()
            .map(|s| {
                format!(
                    "{}: other spheres' plates take {:.3} of the plate touches in the {} arm's exploration{}, {:.3} of the expert at the detector's threshold ({} arm, lambda {:.1}, sd {:.2}), {:.3} in the misses of the best reaches (bound {OTHER_PLATES_BOUND} each)",
                    s.name,
                    s.exploration_other_plate_share,
                    s.exploring_arm,
                    if gated { " (not judged: the detector is gated on the moving expert's level)" } else { "" },
                    s.early.misses.other_plate_share,
                    s.early.arm,
                    s.early.lambda,
                    s.early.noise_sd,
                    s.misses.other_plate_share
                )
            })
            .collect(),
    };
    Properties { p1, p2, p3, p4 }
}

impl ProbeReport {
    /// A person's reading of the report.
    pub fn to_text(&self) -> String {
        use std::fmt::Write;
        let mut o = String::new();
        let p = &self.properties;
        let v = |x: &Verdict| if x.holds { "holds" } else { "FAILS" };
        for (name, what, x) in [
            ("P1", "no retreat", &p.p1),
            ("P2", "every context is easy for some arm", &p.p2),
            ("P3", "no one reach serves all", &p.p3),
            ("P4", "parsimony", &p.p4),
        ] {
            let _ = writeln!(o, "{name} {what}: {}", v(x));
            for f in &x.figures {
                let _ = writeln!(o, "    {f}");
            }
        }
        let _ = writeln!(
            o,
            "\nRandom exploration (untrained expert, noise sd {}, the 512 contexts as the world draws them):",
            self.explore_sd
        );
        for e in &self.exploration {
            let n = &e.ends;
            let _ = writeln!(
                o,
                "  {} arm ({} rollouts): spheres L/C/R {:.3}/{:.3}/{:.3} (mean step {:.0}); plates {}; time-outs {:.3}; plate mean step {:.0}",
                e.arm,
                n.rollouts,
                n.spheres[0],
                n.spheres[1],
                n.spheres[2],
                n.mean_step_sphere,
                n.plates.map(|x| format!("{x:.3}")).join(" "),
                n.timeouts,
                n.mean_step_plate
            );
        }
        let _ = writeln!(
            o,
            "\nReaches ({}^4 constant commands per arm, {} rollouts each, noise sd {}); settings c: bit 1 left, 2 middle, 4 right plate present:",
            self.options.grid, self.options.reach_rollouts, self.options.reach_sd
        );
        for s in &self.spheres {
            let _ = writeln!(
                o,
                "  {} sphere: b(c) = {}; B = {:.3} ({} arm, command {:?}: {})",
                s.name,
                s.b.map(|x| format!("{x:.2}")).join(" "),
                s.one_reach,
                s.one_reach_best.arm,
                s.one_reach_best
                    .command
                    .map(|x| (x * 100.0).round() / 100.0),
                s.one_reach_best
                    .success
                    .map(|x| format!("{x:.2}"))
                    .join(" "),
            );
            for (c, r) in s.best.iter().enumerate() {
                let _ = writeln!(
                    o,
                    "      c={c} best: {} arm {:?} -> {:.2}",
                    r.arm,
                    r.command.map(|x| (x * 100.0).round() / 100.0),
                    r.success[c]
                );
            }
            let ends: Vec<String> = s
                .one_reach_misses
                .iter()
                .enumerate()
                .map(|(c, m)| format!("c={c} fails {:.2}: {}", m.failures, m.worst()))
                .collect();
            let _ = writeln!(o, "    what ends B's failures: {}", ends.join("; "));
            let _ = writeln!(
                o,
                "    misses of the best reaches ({:.3} of trials): {}",
                s.misses.failures,
                s.misses.describe()
            );
            let _ = writeln!(
                o,
                "    expert at the detector's threshold ({} arm, lambda {:.1}, sd {:.2}): success {:.3}; failures: {}",
                s.early.arm,
                s.early.lambda,
                s.early.noise_sd,
                s.early.success,
                s.early.misses.describe()
            );
        }
        o
    }
}
