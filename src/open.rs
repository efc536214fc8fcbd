//! The open-ended experiment without cgrail's agent, for an agent of your
//! own: one episode is one trial of the experiment as C-GRAIL lives it.
//!
//! - **Context**: drawn from the seed's `contexts` stream exactly as
//!   `cgrail record` draws each trial's (`world.context_draw`), so episode
//!   `k` of [`OpenEnded::new`]`(config, seed)` is in the context of trial
//!   `k` of `cgrail record --seed SEED`; or fixed by the caller for one
//!   episode ([`Reset::context`]), which draws nothing.
//! - **Start**: both arms at the start posture, every sphere unlit.
//! - **Step**: both arms' joint commands, the left arm's applied first
//!   ([`crate::sim::World::step`]: each clamped to `±max_delta`, then to the
//!   joint limits); a command `a` in `[-1, 1]` moves joint `j` by
//!   `a * max_delta_j` ([`OpenEnded::step`]; NaN acts as 0).
//! - **End**: on a touch (a sphere or an obstacle, by either arm: when the
//!   left arm touches, the right arm's command of that step is not
//!   applied), or after `world.max_steps` steps (a time-out).
//! - **Goal**: none by default (the open-ended phase: every reward is 0). An
//!   episode may declare the sphere it pursues ([`Reset::goal`]); then the
//!   paper's rewards for that goal apply (`agent.reward_goal` for touching
//!   it, `reward_other_sphere`, `reward_obstacle`, `reward_timeout` at the
//!   last step; the Appendix's values by default) and the episode counts for
//!   that goal's performance.
//! - **Digest**: a chained blake3 digest of the world's state
//!   ([`OpenEnded::digest`]) after every reset and step (the context, the
//!   declared goal, both arms' joint angles to the bit, what was touched):
//!   two runs that give the same digest went through the same states.
//!
//! The Python environment `cgrail/OpenEnded-v0` and the recording of an
//! outside agent's trials build on this; [`Policy`] and [`run`] drive an
//! agent written in Rust.

use crate::config::Config;
use crate::error::{Error, Result};
use crate::percept::ChangeMap;
use crate::rng::{Stream, StreamId};
use crate::sim::{Arm, ContextDraw, N_CONTEXTS, N_SPHERES, Touch, World};

/// Both arms' joint commands: `[left, right]`, each shoulder pitch, roll,
/// yaw, elbow.
pub type Commands = [[f64; 4]; 2];

/// What [`OpenEnded::reset`] may fix for one episode.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Reset {
    /// The context (9 bits); `None` draws the next one from the seed's
    /// contexts stream.
    pub context: Option<u16>,
    /// The sphere the episode pursues (0 left, 1 centre, 2 right); `None`:
    /// no goal, no reward.
    pub goal: Option<u8>,
}

/// What ended an episode, and which arm touched.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum End {
    /// The arm's scoop touched a sphere or an obstacle.
    Touch(Arm, Touch),
    /// `world.max_steps` steps without a touch.
    Timeout,
}

/// What one step gave.
#[derive(Debug, Clone, PartialEq)]
pub struct Step {
    /// Set on the episode's last step.
    pub end: Option<End>,
    /// The camera's change map when the step lit a sphere (the paper's goal
    /// percept), else `None`.
    pub change: Option<ChangeMap>,
    /// The paper's reward for the declared goal (0 without one).
    pub reward: f64,
    /// Steps taken in this episode, this one included.
    pub steps: u32,
}

/// The rewards of a declared goal (`agent.reward_*` of the config).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Rewards {
    goal: f64,
    other_sphere: f64,
    obstacle: f64,
    timeout: f64,
}

/// The world of the open-ended experiment, one episode at a time (see the
/// module doc).
#[derive(Debug, Clone)]
pub struct OpenEnded {
    world: World,
    contexts: Stream,
    draw: ContextDraw,
    max_steps: u32,
    rewards: Rewards,
    goal: Option<u8>,
    steps: u32,
    episodes: u64,
    draws: u64,
    running: bool,
    digest: u64,
    seed: u64,
}

impl OpenEnded {
    /// The world of `config`, its contexts drawn from `seed`'s stream.
    pub fn new(config: &Config, seed: u64) -> Result<Self> {
        let a = &config.agent;
        Ok(OpenEnded {
            world: World::new(&config.world)?,
            contexts: Stream::new(seed, StreamId::Contexts),
            draw: config.world.context_draw,
            max_steps: config.world.max_steps,
            rewards: Rewards {
                goal: a.reward_goal,
                other_sphere: a.reward_other_sphere,
                obstacle: a.reward_obstacle,
                timeout: a.reward_timeout,
            },
            goal: None,
            steps: 0,
            episodes: 0,
            draws: 0,
            running: false,
            digest: 0,
            seed,
        })
    }

    /// Start the next episode; returns its context.
    pub fn reset(&mut self, opts: Reset) -> Result<u16> {
        if let Some(c) = opts.context
            && usize::from(c) >= N_CONTEXTS
        {
            return Err(Error::Invalid(format!(
                "context {c} is not a context: contexts are 0..{N_CONTEXTS} (9 bits, bit i = \
                 obstacle i present)"
            )));
        }
        if let Some(g) = opts.goal
            && usize::from(g) >= N_SPHERES
        {
            return Err(Error::Invalid(format!(
                "goal {g} is not a sphere: the goals are 0 (left), 1 (centre), 2 (right)"
            )));
        }
        let context = match opts.context {
            Some(c) => c,
            None => {
                self.draws += 1;
                crate::sim::draw_context_as(self.draw, &mut self.contexts)
            }
        };
        self.world.reset(context);
        self.goal = opts.goal;
        self.steps = 0;
        self.running = true;
        let mut h = self.hasher(b"reset");
        h.update(&self.episodes.to_le_bytes());
        h.update(&context.to_le_bytes());
        h.update(&[opts.goal.unwrap_or(u8::MAX)]);
        self.absorb(h);
        self.episodes += 1;
        Ok(context)
    }

    /// One step with both arms' commands in `[-1, 1]` (see the module doc).
    pub fn step(&mut self, commands: &Commands) -> Result<Step> {
        let m = self.world.max_delta();
        let deltas = commands.map(|c| std::array::from_fn(|j| c[j] * m[j]));
        self.step_deltas(&deltas)
    }

    /// One step with both arms' joint changes in radians (what
    /// [`OpenEnded::step`] scales its commands to).
    pub fn step_deltas(&mut self, deltas: &Commands) -> Result<Step> {
        if !self.running {
            return Err(Error::Invalid(
                "the episode has ended (or none was started): call reset first".into(),
            ));
        }
        self.steps += 1;
        let mut change = None;
        let mut end = None;
        for arm in Arm::ALL {
            let r = self.world.step(arm, deltas[arm.index()]);
            change = change.or(r.change);
            if let Some(t) = r.touch {
                end = Some(End::Touch(arm, t));
                break;
            }
        }
        if end.is_none() && self.steps >= self.max_steps {
            end = Some(End::Timeout);
        }
        let reward = match (self.goal, end) {
            (None, _) | (_, None) => 0.0,
            (Some(g), Some(End::Touch(_, Touch::Sphere(s)))) if s == g => self.rewards.goal,
            (Some(_), Some(End::Touch(_, Touch::Sphere(_)))) => self.rewards.other_sphere,
            (Some(_), Some(End::Touch(_, Touch::Obstacle(_)))) => self.rewards.obstacle,
            (Some(_), Some(End::Timeout)) => self.rewards.timeout,
        };
        self.running = end.is_none();
        let mut h = self.hasher(b"step");
        for arm in Arm::ALL {
            for q in self.world.joints(arm) {
                h.update(&q.to_bits().to_le_bytes());
            }
        }
        // Which spheres are lit and how the step ended (no allocation per step).
        let [l0, l1, l2] = self.world.lit().map(u8::from);
        h.update(&[l0, l1, l2, end_code(end), 0, 0]);
        self.absorb(h);
        Ok(Step {
            end,
            change,
            reward,
            steps: self.steps,
        })
    }

    /// The chained digest of every state so far.
    pub fn digest(&self) -> u64 {
        self.digest
    }

    /// Is an episode running (reset, and not ended)?
    pub fn running(&self) -> bool {
        self.running
    }

    /// The goal declared for this episode.
    pub fn goal(&self) -> Option<u8> {
        self.goal
    }

    /// Steps taken in this episode.
    pub fn steps(&self) -> u32 {
        self.steps
    }

    /// Episodes started.
    pub fn episodes(&self) -> u64 {
        self.episodes
    }

    /// Contexts drawn from the seed's stream so far.
    pub fn draws(&self) -> u64 {
        self.draws
    }

    /// Put the world where an episode `episodes` starts after `draws`
    /// contexts were drawn, the chained digest at `digest` (no episode
    /// running): so one recorded episode can be re-simulated on its own.
    pub fn seek(&mut self, episodes: u64, draws: u64, digest: u64) {
        if draws < self.draws {
            self.contexts = Stream::new(self.seed, StreamId::Contexts);
            self.draws = 0;
        }
        while self.draws < draws {
            crate::sim::draw_context_as(self.draw, &mut self.contexts);
            self.draws += 1;
        }
        self.episodes = episodes;
        self.digest = digest;
        self.running = false;
        self.steps = 0;
        self.goal = None;
    }

    /// The step limit of an episode (`world.max_steps`).
    pub fn max_steps(&self) -> u32 {
        self.max_steps
    }

    /// The world (joint angles, context, lit spheres, camera).
    pub fn world(&self) -> &World {
        &self.world
    }

    fn hasher(&self, what: &[u8]) -> blake3::Hasher {
        let mut h = blake3::Hasher::new();
        h.update(&self.digest.to_le_bytes());
        h.update(what);
        h
    }

    fn absorb(&mut self, h: blake3::Hasher) {
        let bytes = h.finalize();
        self.digest = u64::from_le_bytes(bytes.as_bytes()[..8].try_into().expect("8 bytes"));
    }
}

/// One byte for how a step ended: 0 not, 1 timeout, 2+i sphere i by the
/// left arm, 5+i by the right, 8+k obstacle k by the left, 17+k by the right.
fn end_code(end: Option<End>) -> u8 {
    match end {
        None => 0,
        Some(End::Timeout) => 1,
        Some(End::Touch(arm, Touch::Sphere(i))) => 2 + 3 * arm.index() as u8 + i,
        Some(End::Touch(arm, Touch::Obstacle(k))) => 8 + 9 * arm.index() as u8 + k,
    }
}

/// An agent of your own, in Rust: told each episode's start, asked for
/// both arms' commands at every step, told each step's result.
pub trait Policy {
    /// The episode's options (context, declared goal) before it starts;
    /// `Reset::default()` draws the context and declares no goal.
    fn begin(&mut self, episode: u64) -> Reset;
    /// Both arms' commands in `[-1, 1]`, given the world as it is.
    fn act(&mut self, world: &World, steps: u32) -> Commands;
    /// What the step did.
    fn observe(&mut self, step: &Step);
}

/// One episode as [`run`] reports it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Episode {
    /// Its context.
    pub context: u16,
    /// The goal it declared.
    pub goal: Option<u8>,
    /// How it ended.
    pub end: End,
    /// Its steps.
    pub steps: u32,
    /// The reward of its last step (the paper's, for the declared goal).
    pub reward: f64,
}

/// Run `episodes` episodes of `policy` in `env`.
pub fn run(env: &mut OpenEnded, policy: &mut dyn Policy, episodes: u64) -> Result<Vec<Episode>> {
    let mut out = Vec::new();
    for k in 0..episodes {
        let opts = policy.begin(k);
        let context = env.reset(opts)?;
        loop {
            let commands = policy.act(env.world(), env.steps());
            let step = env.step(&commands)?;
            policy.observe(&step);
            if let Some(end) = step.end {
                out.push(Episode {
                    context,
                    goal: opts.goal,
                    end,
                    steps: step.steps,
                    reward: step.reward,
                });
                break;
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests;
