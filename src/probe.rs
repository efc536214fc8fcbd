//! `cgrail probe`: the properties of a world that decide whether the
//! paper's regime can happen in it, measured in seconds without training.
//!
//! The smart context detector, the goal selector and the experts only
//! behave as Section III describes when the world has four properties
//! (DESIGN.md, "Environment"). The probe measures the intermediate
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
//!   reaches of P2. The screens of the world issue showed the threshold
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
//! an exact average over the 512 contexts (each equally likely, as
//! [`crate::sim::draw_context`] draws them) of the sampled rollouts.
//!
//! Rollouts draw their noise from the [`StreamId::Probe`] stream, one stream
//! per job (an arm and a command, or a chunk of exploration rollouts) seeded
//! from the probe's seed and the job's index, so the result does not depend
//! on the thread count.

use serde::Serialize;

use crate::agent::AgentConfig;
use crate::agent::expert::{JOINTS, Noise, to_delta};
use crate::error::{Error, Result};
use crate::rng::{Stream, StreamId};
use crate::sim::{Arm, N_CONTEXTS, N_OBSTACLES, N_SPHERES, World, WorldConfig};

/// The format tag of the JSON output.
pub const FORMAT: &str = "cgrail-probe/1";
/// P2: a setting is easy when some reach succeeds at least this often.
pub const EASY: f64 = 0.9;
/// P2: easy settings needed out of 8, per sphere.
pub const EASY_SETTINGS: usize = 7;
/// P3: the best single reach may succeed at most this often.
pub const ONE_REACH_BOUND: f64 = 0.6;
/// P4: the largest share of plate touches on other spheres' plates.
pub const OTHER_PLATES_BOUND: f64 = 0.25;
/// Names of the spheres, in index order.
pub const SPHERE_NAMES: [&str; N_SPHERES] = ["left", "centre", "right"];
/// Names of a sphere's plates, by `k`.
pub const PLATE_NAMES: [&str; 3] = ["left", "middle", "right"];

const NEVER: u32 = u32::MAX;
const EXPLORE_CHUNK: u32 = 100;

/// What to measure and how precisely.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ProbeOptions {
    /// Exploration rollouts per arm (default: `2000`).
    pub explore_rollouts: u32,
    /// Grid values per joint for the constant commands, `grid^4` per arm (default: `7`).
    pub grid: u32,
    /// Noisy rollouts per (arm, command) (default: `8`).
    pub reach_rollouts: u32,
    /// Noise sd of the reaches: `noise_sd (1 - d)` of an expert whose noise
    /// has come down by `d` (default: `1.0`, i.e. `d = 0.5` at the
    /// appendix's 2.0).
    pub reach_sd: f64,
    /// Rollouts per level of the expert at the detector's threshold (default: `64`).
    pub early_rollouts: u32,
    /// Seed of the probe's noise (default: `0`).
    pub seed: u64,
}

impl Default for ProbeOptions {
    fn default() -> Self {
        ProbeOptions {
            explore_rollouts: 2000,
            grid: 7,
            reach_rollouts: 8,
            reach_sd: 1.0,
            early_rollouts: 64,
            seed: 0,
        }
    }
}

impl ProbeOptions {
    /// Check the options; the error names the first bad one.
    pub fn validate(&self) -> Result<()> {
        let bad = |flag: &str, v: String, range: &str| {
            Err(Error::Invalid(format!(
                "{flag} {v} is out of range: give {range}"
            )))
        };
        if !(1..=1_000_000).contains(&self.explore_rollouts) {
            return bad(
                "--explore",
                self.explore_rollouts.to_string(),
                "1..=1000000",
            );
        }
        if !(2..=15).contains(&self.grid) {
            return bad("--grid", self.grid.to_string(), "2..=15 values per joint");
        }
        if !(1..=10_000).contains(&self.reach_rollouts) {
            return bad("--rollouts", self.reach_rollouts.to_string(), "1..=10000");
        }
        if !(self.reach_sd.is_finite() && (0.0..=10.0).contains(&self.reach_sd)) {
            return bad("--reach-sd", self.reach_sd.to_string(), "0..=10");
        }
        if !(1..=100_000).contains(&self.early_rollouts) {
            return bad("--early", self.early_rollouts.to_string(), "1..=100000");
        }
        Ok(())
    }
}

/// One rollout with every obstacle absent.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Trace {
    /// Step (1-based) at which the sensor first touched each plate, or `u32::MAX`.
    pub first: [u32; N_OBSTACLES],
    /// The sphere that ended the rollout, if any.
    pub sphere: Option<u8>,
    /// The step it ended at (the sphere's touch, or the time-out).
    pub end: u32,
}

/// How a trial ends.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum End {
    /// On sphere `i`.
    Sphere(u8),
    /// On plate `i`.
    Plate(u8),
    /// No touch before the time-out.
    Timeout,
}

impl Trace {
    /// The rollout's end and its step in `context`.
    pub fn in_context(&self, context: u16) -> (End, u32) {
        let mut best = (NEVER, 0u8);
        for i in 0..N_OBSTACLES {
            if (context >> i) & 1 == 1 && self.first[i] < best.0 {
                best = (self.first[i], i as u8);
            }
        }
        match self.sphere {
            Some(s) if self.end < best.0 => (End::Sphere(s), self.end),
            _ if best.0 != NEVER => (End::Plate(best.1), best.0),
            Some(s) => (End::Sphere(s), self.end),
            None => (End::Timeout, self.end),
        }
    }
}

/// Roll out actor output `o` on `arm` with noise `sd` from the start
/// posture, every obstacle absent (see the module doc).
pub fn rollout(
    world: &World,
    max_steps: u32,
    arm: Arm,
    o: [f64; JOINTS],
    sd: f64,
    ema: f64,
    rng: &mut Stream,
) -> Trace {
    let model = world.arm_model(arm);
    let scene = world.scene();
    let limits = world.joint_limits();
    let md = world.max_delta();
    let mut q = world.start_posture();
    let mut noise = Noise::default();
    let mut first = [NEVER; N_OBSTACLES];
    for step in 1..=max_steps {
        let z = [rng.normal(), rng.normal(), rng.normal(), rng.normal()];
        noise.advance(sd, ema, z);
        let delta = to_delta(&noise.apply(&o), &md);
        q = World::advance(&q, &delta, &md, &limits);
        let p = model.pose(&q).scoop;
        for (i, f) in first.iter_mut().enumerate() {
            if *f == NEVER && scene.touches_obstacle(&p, i) {
                *f = step;
            }
        }
        for s in 0..N_SPHERES {
            if scene.touches_sphere(&p, s) {
                return Trace {
                    first,
                    sphere: Some(s as u8),
                    end: step,
                };
            }
        }
    }
    Trace {
        first,
        sphere: None,
        end: max_steps,
    }
}

/// How a set of rollouts ends, averaged over the 512 contexts: shares of
/// the rollout-context pairs.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Ends {
    /// Rollouts counted.
    pub rollouts: u64,
    /// Share ending on each sphere.
    pub spheres: [f64; N_SPHERES],
    /// Share ending on each plate.
    pub plates: [f64; N_OBSTACLES],
    /// Share timing out.
    pub timeouts: f64,
    /// Mean step of the sphere touches (0 if none).
    pub mean_step_sphere: f64,
    /// Mean step of the plate touches (0 if none).
    pub mean_step_plate: f64,
}

#[derive(Default)]
struct EndCounts {
    rollouts: u64,
    spheres: [u64; N_SPHERES],
    plates: [u64; N_OBSTACLES],
    timeouts: u64,
    steps_sphere: u64,
    steps_plate: u64,
}

impl EndCounts {
    /// Add `trace` in every context for which `keep` says yes.
    fn add(&mut self, trace: &Trace, keep: impl Fn(u16) -> bool) {
        self.rollouts += 1;
        for ctx in 0..N_CONTEXTS as u16 {
            if !keep(ctx) {
                continue;
            }
            match trace.in_context(ctx) {
                (End::Sphere(s), t) => {
                    self.spheres[s as usize] += 1;
                    self.steps_sphere += t as u64;
                }
                (End::Plate(i), t) => {
                    self.plates[i as usize] += 1;
                    self.steps_plate += t as u64;
                }
                (End::Timeout, _) => self.timeouts += 1,
            }
        }
    }

    fn merge(&mut self, o: &EndCounts) {
        self.rollouts += o.rollouts;
        for s in 0..N_SPHERES {
            self.spheres[s] += o.spheres[s];
        }
        for i in 0..N_OBSTACLES {
            self.plates[i] += o.plates[i];
        }
        self.timeouts += o.timeouts;
        self.steps_sphere += o.steps_sphere;
        self.steps_plate += o.steps_plate;
    }

    fn ends(&self) -> Ends {
        let s_sum: u64 = self.spheres.iter().sum();
        let p_sum: u64 = self.plates.iter().sum();
        let total = (s_sum + p_sum + self.timeouts).max(1) as f64;
        let mean = |steps: u64, n: u64| if n == 0 { 0.0 } else { steps as f64 / n as f64 };
        Ends {
            rollouts: self.rollouts,
            spheres: self.spheres.map(|c| c as f64 / total),
            plates: self.plates.map(|c| c as f64 / total),
            timeouts: self.timeouts as f64 / total,
            mean_step_sphere: mean(self.steps_sphere, s_sum),
            mean_step_plate: mean(self.steps_plate, p_sum),
        }
    }
}

/// The setting (0..8, bit `k` = plate `k` present) of sphere `s`'s own plates in `context`.
pub fn local_setting(context: u16, s: usize) -> usize {
    ((context >> (3 * s)) & 0b111) as usize
}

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
    pub success: [f64; 8],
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
    pub b: [f64; 8],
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

fn arm_name(arm: Arm) -> &'static str {
    match arm {
        Arm::Left => "left",
        Arm::Right => "right",
    }
}

fn job_stream(seed: u64, job: u64) -> Stream {
    Stream::for_job(seed, StreamId::Probe, job)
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
    success: [[f64; 8]; N_SPHERES],
}

fn grade(traces: &[Trace]) -> [[f64; 8]; N_SPHERES] {
    let mut hits = [[0u64; 8]; N_SPHERES];
    for t in traces {
        let Some(s) = t.sphere else { continue };
        let s = s as usize;
        for ctx in 0..N_CONTEXTS as u16 {
            if let (End::Sphere(x), _) = t.in_context(ctx) {
                debug_assert_eq!(x as usize, s);
                hits[s][local_setting(ctx, s)] += 1;
            }
        }
    }
    let per_setting = (traces.len() * N_CONTEXTS / 8).max(1) as f64;
    hits.map(|row| row.map(|h| h as f64 / per_setting))
}

/// Where the failures on sphere `s` of `traces` end, over the contexts `keep` admits.
fn misses(traces: &[Trace], s: usize, keep: impl Fn(u16) -> bool + Copy) -> Misses {
    let mut c = EndCounts::default();
    for t in traces {
        c.add(t, keep);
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
    use rayon::prelude::*;
    opts.validate()?;
    let world = World::new(world_cfg)?;
    let max_steps = world_cfg.max_steps;
    let ema = agent.noise_ema;

    // (a) Random exploration: chunks of rollouts per arm, in parallel.
    let chunks = opts.explore_rollouts.div_ceil(EXPLORE_CHUNK);
    let jobs: Vec<(Arm, u32)> = Arm::ALL
        .iter()
        .flat_map(|&a| (0..chunks).map(move |c| (a, c)))
        .collect();
    let counts: Vec<EndCounts> = jobs
        .par_iter()
        .map(|&(arm, c)| {
            let mut rng = job_stream(opts.seed, (arm.index() as u64) << 40 | c as u64);
            let n = EXPLORE_CHUNK.min(opts.explore_rollouts - c * EXPLORE_CHUNK);
            let mut counts = EndCounts::default();
            for _ in 0..n {
                let t = rollout(
                    &world,
                    max_steps,
                    arm,
                    [0.5; JOINTS],
                    agent.noise_sd,
                    ema,
                    &mut rng,
                );
                counts.add(&t, |_| true);
            }
            counts
        })
        .collect();
    let exploration: Vec<Exploration> = Arm::ALL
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
        .collect();

    // (b) Constant-command reaches.
    let per_arm = opts.grid.pow(JOINTS as u32);
    let reach_jobs: Vec<(Arm, u32)> = Arm::ALL
        .iter()
        .flat_map(|&a| (0..per_arm).map(move |i| (a, i)))
        .collect();
    let graded: Vec<(Graded, Vec<Trace>)> = reach_jobs
        .par_iter()
        .map(|&(arm, i)| {
            let command = grid_command(opts.grid, i);
            let mut rng = job_stream(opts.seed, 1 << 60 | (arm.index() as u64) << 40 | i as u64);
            let traces: Vec<Trace> = (0..opts.reach_rollouts)
                .map(|_| {
                    rollout(
                        &world,
                        max_steps,
                        arm,
                        command,
                        opts.reach_sd,
                        ema,
                        &mut rng,
                    )
                })
                .collect();
            let success = grade(&traces);
            (
                Graded {
                    arm,
                    command,
                    success,
                },
                traces,
            )
        })
        .collect();

    let reach_of = |g: &Graded, s: usize| Reach {
        arm: arm_name(g.arm),
        command: g.command,
        success: g.success[s],
    };
    let mut spheres = Vec::new();
    for s in 0..N_SPHERES {
        // b(c) and its reach; ties go to the first in (arm, command) order.
        let mut best_idx = [0usize; 8];
        for c in 0..8 {
            for (k, (g, _)) in graded.iter().enumerate() {
                if g.success[s][c] > graded[best_idx[c]].0.success[s][c] {
                    best_idx[c] = k;
                }
            }
        }
        let mean8 = |g: &Graded| g.success[s].iter().sum::<f64>() / 8.0;
        let mut one = 0usize;
        for (k, (g, _)) in graded.iter().enumerate() {
            if mean8(g) > mean8(&graded[one].0) {
                one = k;
            }
        }
        let b: [f64; 8] = std::array::from_fn(|c| graded[best_idx[c]].0.success[s][c]);
        let mut free_by_arm = [0.0f64; 2];
        for (g, _) in &graded {
            let a = g.arm.index();
            free_by_arm[a] = free_by_arm[a].max(g.success[s][0]);
        }
        let one_reach_misses = (0..8)
            .map(|c| misses(&graded[one].1, s, |ctx| local_setting(ctx, s) == c))
            .collect();
        // Misses of each setting's best reach, in that setting.
        let mut miss_counts = EndCounts::default();
        for (c, &k) in best_idx.iter().enumerate() {
            for t in &graded[k].1 {
                miss_counts.add(t, |ctx| local_setting(ctx, s) == c);
            }
        }
        // The expert at the detector's threshold: B's reach scaled toward
        // the untrained output 0.5 until, with the initial noise, it
        // succeeds above the competence threshold in the average context.
        let one_cmd = graded[one].0.command;
        let one_arm = graded[one].0.arm;
        let early_sd = threshold_sd(agent);
        let levels: Vec<(f64, EndCounts)> = (0..=10u32)
            .into_par_iter()
            .map(|l| {
                let lambda = l as f64 / 10.0;
                let o = one_cmd.map(|x| 0.5 + lambda * (x - 0.5));
                let mut rng = job_stream(opts.seed, 2 << 60 | (s as u64) << 40 | l as u64);
                let mut counts = EndCounts::default();
                for _ in 0..opts.early_rollouts {
                    let t = rollout(&world, max_steps, one_arm, o, early_sd, ema, &mut rng);
                    counts.add(&t, |_| true);
                }
                (lambda, counts)
            })
            .collect();
        let success_of = |c: &EndCounts| {
            let e = c.ends();
            e.spheres[s]
        };
        let (lambda, early) = levels
            .iter()
            .find(|(_, c)| success_of(c) > agent.competence_threshold)
            .unwrap_or(levels.last().expect("eleven levels"));
        let early = ThresholdExpert {
            arm: arm_name(one_arm),
            lambda: *lambda,
            noise_sd: early_sd,
            success: success_of(early),
            misses: misses_of(early, s),
        };
        let serving = if exploration[1].ends.spheres[s] > exploration[0].ends.spheres[s] {
            1
        } else {
            0
        };
        let plates = &exploration[serving].ends.plates;
        let all: f64 = plates.iter().sum();
        let own: f64 = (0..3).map(|k| plates[3 * s + k]).sum();
        let exploration_other_plate_share = if all > 0.0 { (all - own) / all } else { 0.0 };
        spheres.push(SphereReport {
            sphere: s,
            name: SPHERE_NAMES[s],
            b,
            best: best_idx
                .iter()
                .map(|&k| reach_of(&graded[k].0, s))
                .collect(),
            easy_settings: b.iter().filter(|&&x| x >= EASY).count(),
            one_reach: mean8(&graded[one].0),
            one_reach_best: reach_of(&graded[one].0, s),
            one_reach_misses,
            misses: misses_of(&miss_counts, s),
            early,
            free_by_arm,
            exploring_arm: exploration[serving].arm,
            exploration_other_plate_share,
        });
    }

    let properties = judge(&exploration, &spheres, agent.scd_expert_level > 0.0);
    Ok(ProbeReport {
        format: FORMAT,
        options: opts.clone(),
        explore_sd: agent.noise_sd,
        noise_ema: ema,
        properties,
        exploration,
        spheres,
    })
}

fn judge(exploration: &[Exploration], spheres: &[SphereReport], gated: bool) -> Properties {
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
            "\nRandom exploration (untrained expert, noise sd {}, all 512 contexts):",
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
