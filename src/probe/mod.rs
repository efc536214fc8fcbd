//! `cgrail probe`: the properties of a world that decide whether the
//! paper's regime can happen in it, measured in seconds without training.
//!
//! The smart context detector, the goal selector and the experts only
//! behave as Section III describes when the world has four properties
//! (`docs/world.md`, "Designing a world"). The probe measures the intermediate
//! quantities behind each and judges them:
//!
//! - **P1 no retreat.** Per arm, random exploration (an untrained expert:
//!   actor output 0.5, the agent's initial noise) touches each sphere the
//!   arm can reach at least as often as that sphere's own three plates, and
//!   all plates together at most as often as all spheres. Otherwise the -1
//!   plate rewards teach a blank expert to touch nothing.
//! - **P2 every context is easy for some arm.** For each sphere, in at least
//!   7 of the 8 settings of its own plates, some (arm, constant command)
//!   reaches it in at least 90% of noisy rollouts (`b(c) >= 0.9`).
//! - **P3 no one reach serves all.** For each sphere, the best single (arm,
//!   command), averaged over the 8 settings, succeeds at most 60% of the
//!   time (`B <= 0.6`): what one context-blind policy can do.
//! - **P4 parsimony.** Other spheres' plates take at most a quarter of the
//!   plate touches that can end a goal's failures and so become its
//!   relevant features, in three places: the untrained exploration of the
//!   arm that touches the sphere most often (the arm its expert selector
//!   comes to prefer); the *expert at the detector's threshold*
//!   ([`ThresholdExpert`]: the smart context detector adds whatever plate
//!   ends a failure once the goal-context's predictor passes 0.4, which
//!   happens while the expert's noise is still high); and the misses of the
//!   reaches of P2. The screens of the default world's design showed the threshold
//!   expert alone misses collection that happens earlier: worlds where it
//!   passed still gathered 64-78 goal-contexts, and there the untrained
//!   exploration's share was 0.3-0.4.
//!
//!   When the detector is gated on the moving expert's success level
//!   (`agent.scd_expert_level` > 0), no failure of an untrained expert can
//!   add a feature: the untrained exploration's share is then reported but
//!   not judged, and the threshold expert moves with the noise at the gate,
//!   `noise_sd (1 - scd_expert_level)`. Untrained exploration is goal-blind,
//!   and with two arms and three spheres it cannot meet the bound for
//!   every sphere: one arm is the most-touching arm of two spheres, and two
//!   spheres' own plates cannot each take three quarters of that arm's
//!   plate touches.
//!
//! # Method
//!
//! Experts are near-constant-command policies (5 RBF centres per joint over
//! the whole joint range), so reaches are modelled as constant actor
//! outputs `o` on a grid of `grid^4` values in `[0, 1]`, moved by the
//! agent's smoothed noise exactly as a trial moves them: per step four
//! normal draws, `n += ema (sd z - n)`, command `clamp(o + n, 0, 1)`, delta
//! `(2 cmd - 1) max_delta` through [`World::advance`] and the arm's forward
//! kinematics. A rollout runs with every obstacle absent until it touches a
//! sphere (spheres are always there) or times out, and records the first
//! step at which the sensor touches each of the nine plates. Since nothing
//! a rollout does depends on the plates until it ends, that one rollout
//! gives its exact outcome in all 512 contexts at once: in context `x` it
//! ends at the first present plate touched before the sphere (a plate wins a
//! tie, as in [`crate::sim::Scene::touch`]). Every figure below is therefore
//! an exact average over the 512 contexts of the sampled rollouts, each
//! context weighted by its probability under the world's
//! `context_draw` ([`crate::sim::ContextDraw::weight`]: all equally likely
//! by default); a per-setting figure (P2, P3) is that average over the
//! contexts with the sphere's own plates set so.
//!
//! Rollouts draw their noise from the [`StreamId::Probe`] stream, one stream
//! per job (an arm and a command, or a chunk of exploration rollouts) seeded
//! from the probe's seed and the job's index, so the result does not depend
//! on the thread count.
//!
//! # Where
//!
//! This module runs the measurement ([`probe`]); [`trace`] holds one
//! rollout and how it ends in each context, [`report`] what is reported,
//! the verdicts on P1-P4 and the text form, and `options.rs` what to
//! measure ([`ProbeOptions`]) and the verdicts' bounds. They use each other
//! one way (`tests/modules.rs` checks it): `options.rs` and [`trace`] at
//! the bottom, [`report`] on `options.rs`, this file on all three.

mod options;
pub mod report;
pub mod trace;

pub use options::{EASY, EASY_SETTINGS, ONE_REACH_BOUND, OTHER_PLATES_BOUND, ProbeOptions};

use report::judge;
pub use report::{
    Exploration, Misses, ProbeReport, Properties, Reach, SphereReport, ThresholdExpert, Verdict,
};
use trace::EndCounts;
pub use trace::{End, Ends, Trace, local_setting, rollout};

use std::sync::atomic::{AtomicU64, Ordering};

use rayon::prelude::*;

use crate::agent::AgentConfig;
use crate::agent::expert::JOINTS;
use crate::error::{Error, Result};
use crate::metrics::LOCAL_SETTINGS;
use crate::rng::{Stream, StreamId};
use crate::sim::{Arm, ContextDraw, N_CONTEXTS, N_SPHERES, World, WorldConfig};

/// The format tag of the JSON output.
pub const FORMAT: &str = "cgrail-probe/1";
/// Names of the spheres, in index order.
pub use crate::metrics::SPHERE_NAMES;
/// Names of a sphere's plates, by `k`.
pub const PLATE_NAMES: [&str; 3] = ["left", "middle", "right"];

const EXPLORE_CHUNK: u32 = 100;

impl ProbeOptions {
    /// Check the options; the error names the first bad one.
    pub fn validate(&self) -> Result<()> {
        let bad = |name: &'static str, v: String, range: &str| {
            Err(Error::parameter(
                name,
                v,
                format!("out of range: give {range}"),
            ))
        };
        if !(1..=1_000_000).contains(&self.explore_rollouts) {
            return bad(
                "explore_rollouts",
                self.explore_rollouts.to_string(),
                "1..=1000000",
            );
        }
        if !(2..=15).contains(&self.grid) {
            return bad("grid", self.grid.to_string(), "2..=15 values per joint");
        }
        if !(1..=10_000).contains(&self.reach_rollouts) {
            return bad(
                "reach_rollouts",
                self.reach_rollouts.to_string(),
                "1..=10000",
            );
        }
        if !(self.reach_sd.is_finite() && (0.0..=10.0).contains(&self.reach_sd)) {
            return bad("reach_sd", self.reach_sd.to_string(), "0..=10");
        }
        if !(1..=100_000).contains(&self.early_rollouts) {
            return bad(
                "early_rollouts",
                self.early_rollouts.to_string(),
                "1..=100000",
            );
        }
        Ok(())
    }
}

fn arm_name(arm: Arm) -> &'static str {
    match arm {
        Arm::Left => "left",
        Arm::Right => "right",
    }
}

fn grid_command(grid: u32, index: u32) -> [f64; JOINTS] {
    let mut c = [0.0; JOINTS];
    let mut k = index;
    for j in (0..JOINTS).rev() {
        c[j] = (k % grid) as f64 / (grid - 1) as f64;
        k /= grid;
    }
    c
}

/// Per (arm, command): success on each sphere in each local setting, and its traces.
struct Graded {
    arm: Arm,
    command: [f64; JOINTS],
    success: [[f64; LOCAL_SETTINGS]; N_SPHERES],
}

fn grade(traces: &[Trace], draw: ContextDraw) -> [[f64; LOCAL_SETTINGS]; N_SPHERES] {
    let mut hits = [[0u64; LOCAL_SETTINGS]; N_SPHERES];
    for t in traces {
        let Some(s) = t.sphere else { continue };
        let s = s as usize;
        for ctx in 0..N_CONTEXTS as u16 {
            if let (End::Sphere(x), _) = t.in_context(ctx) {
                debug_assert_eq!(x as usize, s);
                hits[s][local_setting(ctx, s)] += draw.weight(ctx);
            }
        }
    }
    // Each setting's weight: the probability of the sphere's own plates
    // being set so, under the draw (the same for every sphere by symmetry).
    let mut per_setting = [[0u64; LOCAL_SETTINGS]; N_SPHERES];
    for (s, row) in per_setting.iter_mut().enumerate() {
        for ctx in 0..N_CONTEXTS as u16 {
            row[local_setting(ctx, s)] += draw.weight(ctx);
        }
    }
    let n = traces.len().max(1) as f64;
    std::array::from_fn(|s| {
        std::array::from_fn(|c| hits[s][c] as f64 / (n * per_setting[s][c] as f64))
    })
}

/// Where the failures on sphere `s` of `traces` end, over the contexts `keep` admits.
fn misses(traces: &[Trace], s: usize, weight: impl Fn(u16) -> u64 + Copy) -> Misses {
    let mut c = EndCounts::default();
    for t in traces {
        c.add(t, weight);
    }
    misses_of(&c, s)
}

fn misses_of(c: &EndCounts, s: usize) -> Misses {
    let pairs = c.spheres.iter().sum::<u64>() + c.plates.iter().sum::<u64>() + c.timeouts;
    let fail = pairs - c.spheres[s];
    let f = fail.max(1) as f64;
    let own: [u64; 3] = std::array::from_fn(|k| c.plates[3 * s + k]);
    let all_plates: u64 = c.plates.iter().sum();
    let other_plates = all_plates - own.iter().sum::<u64>();
    let other_spheres: u64 = (0..N_SPHERES)
        .filter(|&x| x != s)
        .map(|x| c.spheres[x])
        .sum();
    Misses {
        failures: fail as f64 / pairs.max(1) as f64,
        own_plates: own.map(|x| x as f64 / f),
        other_plates: other_plates as f64 / f,
        other_spheres: other_spheres as f64 / f,
        timeouts: c.timeouts as f64 / f,
        other_plate_share: if all_plates == 0 {
            0.0
        } else {
            other_plates as f64 / all_plates as f64
        },
        mean_step: if all_plates == 0 {
            0.0
        } else {
            c.steps_plate as f64 / all_plates as f64
        },
    }
}

/// The noise sd of the least-trained expert whose failures the smart
/// context detector acts on: the initial noise, lowered as Eq. 14 lowers it
/// by the gate's success level when `agent.scd_expert_level` is set.
fn threshold_sd(agent: &AgentConfig) -> f64 {
    agent.noise_sd * (1.0 - agent.scd_expert_level)
}

/// Run the probe on `world` with the agent's noise model.
pub fn probe(
    world_cfg: &WorldConfig,
    agent: &AgentConfig,
    opts: &ProbeOptions,
) -> Result<ProbeReport> {
    probe_with_progress(world_cfg, agent, opts, &|_, _| {})
}

/// [`probe`], calling `progress(done, total)` as its jobs (exploration
/// chunks, reaches, threshold-expert levels) finish, from worker threads.
///
/// The stages, in order (each a method of the private `Probe`): (a)
/// untrained exploration per arm (`Probe::explore`), (b) the
/// constant-command reaches, graded in every local setting
/// (`Probe::reaches`), then per sphere what those give (`Probe::sphere`:
/// b(c), B, the threshold expert), and the verdicts.
pub fn probe_with_progress(
    world_cfg: &WorldConfig,
    agent: &AgentConfig,
    opts: &ProbeOptions,
    progress: &(dyn Fn(u64, u64) + Sync),
) -> Result<ProbeReport> {
    opts.validate()?;
    let probe = Probe {
        world: World::new(world_cfg)?,
        max_steps: world_cfg.max_steps,
        draw: world_cfg.context_draw,
        agent,
        opts,
        progress,
        done: AtomicU64::new(0),
        total: jobs_total(opts),
    };
    let exploration = probe.explore();
    let graded = probe.reaches();
    let spheres: Vec<SphereReport> = (0..N_SPHERES)
        .map(|s| probe.sphere(s, &graded, &exploration))
        .collect();
    let properties = judge(&exploration, &spheres, agent.scd_expert_level > 0.0);
    Ok(ProbeReport {
        format: FORMAT,
        options: opts.clone(),
        explore_sd: agent.noise_sd,
        noise_ema: agent.noise_ema,
        properties,
        exploration,
        spheres,
    })
}

/// The stream tag of an exploration chunk's job (bits 60.. of its index).
const EXPLORE_TAG: u64 = 0;
/// The stream tag of a constant-command reach's job.
const REACH_TAG: u64 = 1 << 60;
/// The stream tag of a threshold-expert level's job.
const LEVEL_TAG: u64 = 2 << 60;
/// Where a job's arm (or sphere) sits in its index: `tag | owner << 40 | n`.
const OWNER_SHIFT: u32 = 40;
/// The threshold expert's levels are `lambda = l / LEVEL_STEPS`, `l` in
/// `0..=LEVEL_STEPS`.
const LEVEL_STEPS: u32 = 10;
/// Threshold-expert levels per sphere (`0..=LEVEL_STEPS`), one job each.
const LEVELS: u64 = LEVEL_STEPS as u64 + 1;

/// The stream of job `n` of kind `tag` for `owner` (an arm or a sphere).
fn job_stream(seed: u64, tag: u64, owner: usize, n: u32) -> Stream {
    Stream::for_job(
        seed,
        StreamId::Probe,
        tag | (owner as u64) << OWNER_SHIFT | u64::from(n),
    )
}

/// The probe's jobs, the `total` of its progress: exploration chunks and
/// reaches per arm, threshold-expert levels per sphere.
fn jobs_total(opts: &ProbeOptions) -> u64 {
    (Arm::ALL.len() as u64)
        * (u64::from(opts.explore_rollouts.div_ceil(EXPLORE_CHUNK))
            + u64::from(opts.grid.pow(JOINTS as u32)))
        + N_SPHERES as u64 * LEVELS
}

/// One probe run: the world, the noise model and the progress counter
/// its stages share.
struct Probe<'a> {
    world: World,
    max_steps: u32,
    draw: ContextDraw,
    agent: &'a AgentConfig,
    opts: &'a ProbeOptions,
    progress: &'a (dyn Fn(u64, u64) + Sync),
    done: AtomicU64,
    total: u64,
}

impl Probe<'_> {
    /// One job finished.
    fn tick(&self) {
        (self.progress)(self.done.fetch_add(1, Ordering::Relaxed) + 1, self.total);
    }

    /// One rollout of `arm` around constant output `o` with noise `sd`.
    fn rollout(&self, arm: Arm, o: [f64; JOINTS], sd: f64, rng: &mut Stream) -> Trace {
        rollout(
            &self.world,
            self.max_steps,
            arm,
            o,
            sd,
            self.agent.noise_ema,
            rng,
        )
    }

    /// Where `traces` end, each context weighted by the draw.
    fn counts(&self, traces: impl Iterator<Item = Trace>) -> EndCounts {
        let mut counts = EndCounts::default();
        for t in traces {
            counts.add(&t, |ctx| self.draw.weight(ctx));
        }
        counts
    }

    /// A context's weight when sphere `s`'s own plates must be set as `c`.
    fn in_setting(&self, ctx: u16, s: usize, c: usize) -> u64 {
        if local_setting(ctx, s) == c {
            self.draw.weight(ctx)
        } else {
            0
        }
    }

    /// (a) Random exploration: chunks of rollouts per arm, in parallel.
    fn explore(&self) -> Vec<Exploration> {
        let opts = self.opts;
        let chunks = opts.explore_rollouts.div_ceil(EXPLORE_CHUNK);
        let jobs: Vec<(Arm, u32)> = Arm::ALL
            .iter()
            .flat_map(|&a| (0..chunks).map(move |c| (a, c)))
            .collect();
        let counts: Vec<EndCounts> = jobs
            .par_iter()
            .map(|&(arm, c)| {
                let mut rng = job_stream(opts.seed, EXPLORE_TAG, arm.index(), c);
                let n = EXPLORE_CHUNK.min(opts.explore_rollouts - c * EXPLORE_CHUNK);
                let counts = self.counts(
                    (0..n).map(|_| self.rollout(arm, [0.5; JOINTS], self.agent.noise_sd, &mut rng)),
                );
                self.tick();
                counts
            })
            .collect();
        Arm::ALL
            .iter()
            .map(|&arm| {
                let mut sum = EndCounts::default();
                for ((a, _), c) in jobs.iter().zip(&counts) {
                    if *a == arm {
                        sum.merge(c);
                    }
                }
                Exploration {
                    arm: arm_name(arm),
                    ends: sum.ends(),
                }
            })
            .collect()
    }

    /// (b) Constant-command reaches: every grid command of every arm,
    /// graded in each local setting of each sphere, with its traces.
    fn reaches(&self) -> Vec<(Graded, Vec<Trace>)> {
        let opts = self.opts;
        let per_arm = opts.grid.pow(JOINTS as u32);
        let reach_jobs: Vec<(Arm, u32)> = Arm::ALL
            .iter()
            .flat_map(|&a| (0..per_arm).map(move |i| (a, i)))
            .collect();
        reach_jobs
            .par_iter()
            .map(|&(arm, i)| {
                let command = grid_command(opts.grid, i);
                let mut rng = job_stream(opts.seed, REACH_TAG, arm.index(), i);
                let traces: Vec<Trace> = (0..opts.reach_rollouts)
                    .map(|_| self.rollout(arm, command, opts.reach_sd, &mut rng))
                    .collect();
                let success = grade(&traces, self.draw);
                self.tick();
                let graded = Graded {
                    arm,
                    command,
                    success,
                };
                (graded, traces)
            })
            .collect()
    }

    /// What the reaches and the exploration give for sphere `s`: b(c) and
    /// its reaches (P2), B and its reach (P3), the misses and the threshold
    /// expert (P4).
    fn sphere(
        &self,
        s: usize,
        graded: &[(Graded, Vec<Trace>)],
        exploration: &[Exploration],
    ) -> SphereReport {
        let best_idx = best_per_setting(graded, s);
        let one = best_single(graded, s);
        let b: [f64; LOCAL_SETTINGS] = std::array::from_fn(|c| graded[best_idx[c]].0.success[s][c]);
        let mut free_by_arm = [0.0f64; 2];
        for (g, _) in graded {
            let a = g.arm.index();
            free_by_arm[a] = free_by_arm[a].max(g.success[s][0]);
        }
        let one_reach_misses = (0..LOCAL_SETTINGS)
            .map(|c| misses(&graded[one].1, s, |ctx| self.in_setting(ctx, s, c)))
            .collect();
        // Misses of each setting's best reach, in that setting.
        let mut miss_counts = EndCounts::default();
        for (c, &k) in best_idx.iter().enumerate() {
            for t in &graded[k].1 {
                miss_counts.add(t, |ctx| self.in_setting(ctx, s, c));
            }
        }
        let early = self.threshold_expert(s, &graded[one].0);
        let (serving, exploration_other_plate_share) = exploring_arm(exploration, s);
        SphereReport {
            sphere: s,
            name: SPHERE_NAMES[s],
            b,
            best: best_idx
                .iter()
                .map(|&k| reach_of(&graded[k].0, s))
                .collect(),
            easy_settings: b.iter().filter(|&&x| x >= EASY).count(),
            one_reach: mean_success(&graded[one].0, s),
            one_reach_best: reach_of(&graded[one].0, s),
            one_reach_misses,
            misses: misses_of(&miss_counts, s),
            early,
            free_by_arm,
            exploring_arm: exploration[serving].arm,
            exploration_other_plate_share,
        }
    }

    /// The expert at the detector's threshold: B's reach (`one`) scaled
    /// toward the untrained output 0.5 until, with the initial noise, it
    /// succeeds above the competence threshold in the average context.
    fn threshold_expert(&self, s: usize, one: &Graded) -> ThresholdExpert {
        let early_sd = threshold_sd(self.agent);
        let levels: Vec<(f64, EndCounts)> = (0..=LEVEL_STEPS)
            .into_par_iter()
            .map(|l| {
                let lambda = l as f64 / LEVEL_STEPS as f64;
                let o = one.command.map(|x| 0.5 + lambda * (x - 0.5));
                let mut rng = job_stream(self.opts.seed, LEVEL_TAG, s, l);
                let counts = self.counts(
                    (0..self.opts.early_rollouts)
                        .map(|_| self.rollout(one.arm, o, early_sd, &mut rng)),
                );
                self.tick();
                (lambda, counts)
            })
            .collect();
        let success_of = |c: &EndCounts| c.ends().spheres[s];
        let (lambda, early) = levels
            .iter()
            .find(|(_, c)| success_of(c) > self.agent.competence_threshold)
            .unwrap_or(levels.last().expect("LEVELS levels"));
        ThresholdExpert {
            arm: arm_name(one.arm),
            lambda: *lambda,
            noise_sd: early_sd,
            success: success_of(early),
            misses: misses_of(early, s),
        }
    }
}

/// A reach as reported for sphere `s`.
fn reach_of(g: &Graded, s: usize) -> Reach {
    Reach {
        arm: arm_name(g.arm),
        command: g.command,
        success: g.success[s],
    }
}

/// b(c)'s reach per local setting `c` of sphere `s`: the index of the
/// most successful; ties go to the first in (arm, command) order.
fn best_per_setting(graded: &[(Graded, Vec<Trace>)], s: usize) -> [usize; LOCAL_SETTINGS] {
    let mut best_idx = [0usize; LOCAL_SETTINGS];
    for (c, best) in best_idx.iter_mut().enumerate() {
        for (k, (g, _)) in graded.iter().enumerate() {
            if g.success[s][c] > graded[*best].0.success[s][c] {
                *best = k;
            }
        }
    }
    best_idx
}

/// A reach's success on sphere `s`, averaged over its local settings.
fn mean_success(g: &Graded, s: usize) -> f64 {
    g.success[s].iter().sum::<f64>() / LOCAL_SETTINGS as f64
}

/// B's reach for sphere `s`: the index of the best single reach averaged
/// over the settings; ties go to the first.
fn best_single(graded: &[(Graded, Vec<Trace>)], s: usize) -> usize {
    let mut one = 0usize;
    for (k, (g, _)) in graded.iter().enumerate() {
        if mean_success(g, s) > mean_success(&graded[one].0, s) {
            one = k;
        }
    }
    one
}

/// The arm whose untrained exploration touches sphere `s` most (the right
/// only when strictly more), and the share of its plate touches on other
/// spheres' plates.
fn exploring_arm(exploration: &[Exploration], s: usize) -> (usize, f64) {
    let serving = if exploration[1].ends.spheres[s] > exploration[0].ends.spheres[s] {
        1
    } else {
        0
    };
    let plates = &exploration[serving].ends.plates;
    let all: f64 = plates.iter().sum();
    let own: f64 = (0..3).map(|k| plates[3 * s + k]).sum();
    let share = if all > 0.0 { (all - own) / all } else { 0.0 };
    (serving, share)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn small() -> ProbeOptions {
        ProbeOptions {
            explore_rollouts: 100,
            grid: 3,
            reach_rollouts: 2,
            reach_sd: 1.0,
            early_rollouts: 8,
            seed: 5,
        }
    }

    #[test]
    fn the_threshold_expert_explores_with_the_noise_at_the_gate() {
        let world = WorldConfig::default();
        let mut agent = AgentConfig {
            scd_expert_level: 0.0,
            ..AgentConfig::default()
        };
        let off = probe(&world, &agent, &small()).unwrap();
        agent.scd_expert_level = 0.25;
        let on = probe(&world, &agent, &small()).unwrap();
        for (a, b) in off.spheres.iter().zip(&on.spheres) {
            assert_eq!(a.early.noise_sd, 2.0);
            assert_eq!(b.early.noise_sd, 1.5);
            // Exploration and the reaches do not depend on the gate.
            assert_eq!(
                a.exploration_other_plate_share,
                b.exploration_other_plate_share
            );
            assert_eq!(a.b, b.b);
        }
        assert_eq!(off.exploration, on.exploration);
    }

    #[test]
    fn a_gated_detector_judges_p4_without_untrained_exploration() {
        let mut report = probe(&WorldConfig::default(), &AgentConfig::default(), &small()).unwrap();
        for s in &mut report.spheres {
            s.exploration_other_plate_share = 0.9;
            s.early.misses.other_plate_share = 0.1;
            s.misses.other_plate_share = 0.2;
        }
        assert!(judge(&report.exploration, &report.spheres, true).p4.holds);
        assert!(!judge(&report.exploration, &report.spheres, false).p4.holds);
        // The threshold expert and the misses are judged either way.
        report.spheres[1].early.misses.other_plate_share = 0.3;
        assert!(!judge(&report.exploration, &report.spheres, true).p4.holds);
        report.spheres[1].early.misses.other_plate_share = 0.1;
        report.spheres[2].misses.other_plate_share = 0.26;
        assert!(!judge(&report.exploration, &report.spheres, true).p4.holds);
        let text = judge(&report.exploration, &report.spheres, true)
            .p4
            .figures
            .join("\n");
        assert!(text.contains("not judged"), "{text}");
    }
}
