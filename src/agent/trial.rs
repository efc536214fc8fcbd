//! The phases of one trial of Algorithm 1 (Section III; Appendix
//! "Experts"), in the order [`crate::experiment`] calls them:
//! [`Agent::begin_trial`] (l. 10-22: context matching, new contexts, goal
//! selection, transfer or expert selection), [`Agent::start_episode`], then
//! per step [`Agent::act`] (l. 24) and [`Agent::learn`] (l. 23-28) with
//! [`Agent::obstacle_failure`] (l. 29-33), then [`Agent::finish_trial`]
//! (l. 35-37, plus goal discovery) and [`Agent::hash_trial`] for the state
//! digest. What each phase decides is returned as a value ([`TrialPlan`],
//! [`TrialEnd`]) so that the experiment can record it.

use std::collections::BTreeMap;

use super::competence::{self, Competence};
use super::expert::{self, Expert, Factors, Forward, JOINTS, Noise, UNITS};
use super::expert_selector::{self, ARMS};
use super::goals::GoalImage;
use super::state::{Agent, ContextEntry, Goal};
use super::{context, goal_selector, transfer};
use crate::rng::Stream;

/// A context created in a trial: `(goal, phi^g, expert ids)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Created {
    /// The goal.
    pub goal: u8,
    /// phi^g.
    pub context: u16,
    /// Its two experts.
    pub experts: [u32; ARMS],
    /// The competent context of the same goal whose experts initialised
    /// the new ones (Algorithm 1 l. 18-19), if any.
    pub initialised_from: Option<u16>,
}

/// The decisions of the first half of a trial (Algorithm 1 l. 10-22).
#[derive(Debug, Clone, PartialEq)]
pub struct TrialPlan {
    /// I-Phi: phi^g of every known goal.
    pub goal_contexts: Vec<u16>,
    /// Contexts created this trial.
    pub created: Vec<Created>,
    /// Goal-selection probabilities (Eq. 8).
    pub goal_probabilities: Vec<f64>,
    /// The pursued goal (`None`: free exploration).
    pub goal: Option<u8>,
    /// phi^g of the pursued goal.
    pub goal_context: u16,
    /// chi(g | phi^g) before the trial.
    pub prior: f64,
    /// The arm that moves.
    pub arm: u8,
    /// The expert trained this trial (the learner when transferring).
    pub expert: Option<u32>,
    /// The teaching expert and its context, when transferring.
    pub teacher: Option<(u32, u16)>,
    /// Expert-selector probabilities of the pursued goal-context.
    pub expert_probabilities: Vec<f64>,
    /// Exploration noise sd of the expert that moves.
    pub noise_sd: f64,
}

/// What happened at one step, as the agent judges it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepEvent {
    /// Nothing touched, time left.
    None,
    /// GM: the pursued goal was achieved.
    Goal,
    /// A change that is not the pursued goal (another sphere).
    OtherChange,
    /// An obstacle was touched.
    Obstacle,
    /// The step limit was reached.
    Timeout,
}

/// The per-trial working state of the moving arm's controller.
#[derive(Debug, Clone)]
pub struct Episode {
    /// Activations at the current state, and their per-joint factors.
    pub(super) y: Box<[f64; UNITS]>,
    pub(super) f: Factors,
    /// Scratch for the next state's activations.
    pub(super) y_next: Box<[f64; UNITS]>,
    /// Activations at the previous state, where the pending update applies.
    pub(super) y_prev: Box<[f64; UNITS]>,
    /// The previous step's TD weight update (critic gain, actor gains), not
    /// yet added to the weights: it is added in the same pass that reads the
    /// weights at the next state (see [`Agent::learn`]).
    pub(super) pending: Option<(f64, [f64; JOINTS])>,
    /// The trained expert (taken out of its slot for the trial).
    pub(super) learner: Option<Expert>,
    /// Learner's forward pass at the current state.
    pub(super) cur: Forward,
    /// Teacher's forward pass at the current state (transfer trials).
    pub(super) teacher_cur: Forward,
    pub(super) cmd: [f64; JOINTS],
    pub(super) noise: Noise,
    pub(super) sd: f64,
}

/// Add a pending TD weight update (see [`Agent::learn`]) to `learner`.
fn flush(learner: &mut Expert, y_prev: &[f64; UNITS], pending: &mut Option<(f64, [f64; JOINTS])>) {
    if let Some((gc, ga)) = pending.take() {
        learner.add_weights(y_prev, gc, ga);
    }
}

/// What the end of a trial changed (Algorithm 1 l. 35-37 and goal discovery).
#[derive(Debug, Clone, PartialEq)]
pub struct TrialEnd {
    /// chi(g | phi^g) after the trial.
    pub posterior: f64,
    /// The CB-IM signal.
    pub delta_c: f64,
    /// Q(g | phi^g) after its update.
    pub value: f64,
    /// Whether the teacher's parameters were copied into the learner.
    pub copied: bool,
    /// The index of a goal discovered this trial.
    pub discovered: Option<u8>,
}

impl<M: GoalImage + Clone> Agent<M> {
    /// Algorithm 1 l. 10-22 and Section III-B5/7: match contexts, create new
    /// ones, select a goal, then transfer or select an expert.
    pub fn begin_trial(
        &mut self,
        features: u16,
        goal_rng: &mut Stream,
        expert_rng: &mut Stream,
        transfer_rng: &mut Stream,
    ) -> TrialPlan {
        let mut goal_contexts = Vec::with_capacity(self.goals.len());
        let mut created = Vec::new();
        for g in 0..self.goals.len() {
            let phi = context::goal_context(features, self.goals[g].rcf);
            goal_contexts.push(phi);
            if !self.goals[g].contexts.contains_key(&phi) {
                let experts = self.new_experts(g as u8, phi);
                let source = if self.switches.transfer {
                    self.competent_context(g, phi, transfer_rng)
                } else {
                    None
                };
                let mut selector = [0.0; ARMS];
                if let Some(src) = source {
                    let from = self.goals[g].contexts[&src].clone();
                    selector = from.selector;
                    for (&t, &e) in from.experts.iter().zip(&experts) {
                        let t = t as usize;
                        let (params, d) = (self.experts[t].params.clone(), self.experts[t].d);
                        let slot = &mut self.experts[e as usize];
                        slot.params = params;
                        slot.d = d;
                    }
                }
                self.goals[g].contexts.insert(
                    phi,
                    ContextEntry {
                        competence: Competence::default(),
                        value: 0.0,
                        selector,
                        experts,
                    },
                );
                created.push(Created {
                    goal: g as u8,
                    context: phi,
                    experts,
                    initialised_from: source,
                });
            }
        }
        if self.goals.is_empty() {
            let arm = expert_rng.below(ARMS as u64) as u8;
            return TrialPlan {
                goal_contexts,
                created,
                goal_probabilities: vec![],
                goal: None,
                goal_context: 0,
                prior: 0.0,
                arm,
                expert: None,
                teacher: None,
                expert_probabilities: vec![],
                noise_sd: self.cfg.noise_sd,
            };
        }
        let values: Vec<f64> = (0..self.goals.len())
            .map(|g| self.goals[g].contexts[&goal_contexts[g]].value)
            .collect();
        let goal_probabilities = goal_selector::softmax(&values, self.cfg.goal_tau);
        let g = goal_rng.categorical(&goal_probabilities);
        let phi = goal_contexts[g];
        let entry = &self.goals[g].contexts[&phi];
        let prior = entry.competence.chi;
        let expert_probabilities =
            expert_selector::probabilities(&entry.selector, self.cfg.expert_tau);

        let mut teacher = None;
        if self.switches.transfer
            && prior < self.cfg.learning_threshold
            && let Some(c) = self.competent_context(g, phi, transfer_rng)
        {
            let te = &self.goals[g].contexts[&c];
            let arm = if te.selector[1] > te.selector[0] {
                1
            } else {
                0
            };
            teacher = Some((te.experts[arm], c, arm as u8));
        }
        let arm = match teacher {
            Some((_, _, arm)) => arm,
            None => expert_rng.categorical(&expert_probabilities) as u8,
        };
        let expert = entry.experts[arm as usize];
        let mover = teacher.map(|t| t.0).unwrap_or(expert);
        let noise_sd = self.cfg.noise_sd * (1.0 - self.experts[mover as usize].d);
        TrialPlan {
            goal_contexts,
            created,
            goal_probabilities,
            goal: Some(g as u8),
            goal_context: phi,
            prior,
            arm,
            expert: Some(expert),
            teacher: teacher.map(|(e, c, _)| (e, c)),
            expert_probabilities,
            noise_sd,
        }
    }

    /// With the transfer probability, one of goal `g`'s contexts (other
    /// than `phi`) whose competence is at least the transfer threshold,
    /// drawn uniformly; `None` when there is none or the draw says no. The
    /// teacher of a transfer trial (Section III-B7) and the context a new
    /// one is initialised from (Algorithm 1 l. 18-19).
    fn competent_context(&self, g: usize, phi: u16, transfer_rng: &mut Stream) -> Option<u16> {
        let cands = transfer::candidates(
            self.goals[g]
                .contexts
                .iter()
                .map(|(&c, e)| (c, e.competence.chi)),
            phi,
            self.cfg.transfer_threshold,
        );
        if cands.is_empty() || transfer_rng.uniform() >= self.cfg.transfer_probability {
            return None;
        }
        Some(cands[transfer_rng.below(cands.len() as u64) as usize])
    }

    /// Start the trial's movement from `joints` (the moving arm's angles).
    pub fn start_episode(&mut self, plan: &TrialPlan, joints: &[f64; JOINTS]) -> Episode {
        let mut y = Box::new([0.0; UNITS]);
        let f = self.rbf.encode(joints, &mut y);
        let learner = plan
            .expert
            .map(|e| self.experts[e as usize].params.take().unwrap_or_default());
        let cur = match &learner {
            Some(l) => l.forward(&y),
            None => Forward {
                value: 0.0,
                action: [0.5; JOINTS],
            },
        };
        let teacher_cur = match plan.teacher {
            Some((t, _)) => self.teacher(t).forward(&y),
            None => cur,
        };
        Episode {
            y,
            f,
            y_next: Box::new([0.0; UNITS]),
            y_prev: Box::new([0.0; UNITS]),
            pending: None,
            learner,
            cur,
            teacher_cur,
            cmd: [0.5; JOINTS],
            noise: Noise::default(),
            sd: plan.noise_sd,
        }
    }

    /// Algorithm 1 l. 24: the joint deltas of this step (actor of the
    /// controlling expert plus smoothed noise, Eq. 15), four normal draws
    /// from `noise_rng`.
    pub fn act(&self, plan: &TrialPlan, ep: &mut Episode, noise_rng: &mut Stream) -> [f64; JOINTS] {
        let z = [
            noise_rng.normal(),
            noise_rng.normal(),
            noise_rng.normal(),
            noise_rng.normal(),
        ];
        ep.noise.advance(ep.sd, self.cfg.noise_ema, z);
        let out = if plan.teacher.is_some() {
            ep.teacher_cur.action
        } else {
            ep.cur.action
        };
        ep.cmd = ep.noise.apply(&out);
        expert::to_delta(&ep.cmd, &self.max_delta)
    }

    /// The reward of a step event (Appendix "Experts").
    pub fn reward(&self, event: StepEvent) -> f64 {
        match event {
            StepEvent::None => 0.0,
            StepEvent::Goal => self.cfg.reward_goal,
            StepEvent::OtherChange => self.cfg.reward_other_sphere,
            StepEvent::Obstacle => self.cfg.reward_obstacle,
            StepEvent::Timeout => self.cfg.reward_timeout,
        }
    }

    /// GM for the plan's goal: does `change` match the pursued goal?
    pub fn goal_matched(&self, plan: &TrialPlan, change: &M) -> bool {
        match plan.goal {
            Some(g) => self.memory.matches(g as usize, change),
            None => false,
        }
    }

    /// Algorithm 1 l. 28: train on the transition to `joints_next` with
    /// `event` (TD(0), or the teacher's outputs when transferring).
    ///
    /// The TD step needs the critic at the next state with the current
    /// weights, `V_t(s') = w_t . y'`, before its own update
    /// `w_{t+1} = w_t + g_t y` is known, and then the forward pass at `s'`
    /// with `w_{t+1}`. Both come from one pass over the weights: the pass
    /// adds the previous step's pending update and reads the five rows at
    /// `y'` (giving `w_t . y'`); the new update is kept pending, and the
    /// forward pass at `s'` follows from `w_{t+1} . y' = w_t . y' + g_t
    /// (y . y')`, with `y . y'` from the factors ([`expert::overlap`]). A
    /// terminal step (and [`Agent::finish_trial`]) adds what is pending.
    pub fn learn(
        &self,
        plan: &TrialPlan,
        ep: &mut Episode,
        joints_next: &[f64; JOINTS],
        event: StepEvent,
    ) {
        let terminal = event != StepEvent::None;
        let Some(learner) = ep.learner.as_mut() else {
            return;
        };
        let lr_c = self.cfg.critic_lr;
        let lr_a = self.cfg.actor_lr;
        if let Some((t, _)) = plan.teacher {
            flush(learner, &ep.y_prev, &mut ep.pending);
            let (gc, ga) = transfer::teaching_steps(lr_c, lr_a, &ep.teacher_cur, &ep.cur);
            if terminal {
                learner.learn(&ep.y, gc, ga);
            } else {
                ep.f = self.rbf.encode(joints_next, &mut ep.y_next);
                ep.cur = learner.learn_and_forward(&ep.y, gc, ga, &ep.y_next);
                ep.teacher_cur = self.teacher(t).forward(&ep.y_next);
                std::mem::swap(&mut ep.y, &mut ep.y_next);
            }
            return;
        }
        let r = self.reward(event);
        if terminal {
            flush(learner, &ep.y_prev, &mut ep.pending);
            let delta = r - ep.cur.value;
            let ga = Expert::actor_steps(lr_a, delta, &ep.cmd, &ep.cur.action);
            learner.learn(&ep.y, lr_c * delta, ga);
        } else {
            let f_next = self.rbf.encode(joints_next, &mut ep.y_next);
            let d = match ep.pending.take() {
                Some((gc, ga)) => learner.add_weights_and_dot(&ep.y_prev, gc, ga, &ep.y_next),
                None => learner.dots(&ep.y_next),
            };
            let v_next = d[0] + learner.critic_bias;
            let delta = r + self.cfg.discount * v_next - ep.cur.value;
            let ga = Expert::actor_steps(lr_a, delta, &ep.cmd, &ep.cur.action);
            let gc = lr_c * delta;
            learner.add_biases(gc, ga);
            let p = expert::overlap(&ep.f, &f_next);
            let mut d_new = [d[0] + gc * p; 1 + JOINTS];
            for j in 0..JOINTS {
                d_new[1 + j] = d[1 + j] + ga[j] * p;
            }
            ep.cur = learner.forward_from(d_new);
            ep.pending = Some((gc, ga));
            ep.f = f_next;
            // y_prev <- y, y <- y_next; the old y_prev becomes scratch.
            std::mem::swap(&mut ep.y_prev, &mut ep.y);
            std::mem::swap(&mut ep.y, &mut ep.y_next);
        }
    }

    /// Algorithm 1 l. 29-33: the trial ended early on `obstacle`; returns
    /// the rcf bits added for the pursued goal.
    pub fn obstacle_failure(&mut self, plan: &TrialPlan, obstacle: u8) -> Option<u16> {
        let g = plan.goal? as usize;
        // The expert that moved: the teacher's in a transfer, else the
        // goal-context's own.
        let mover = plan.teacher.map(|t| t.0).or(plan.expert)?;
        let bits = context::relevant_feature(
            self.switches.smart_context_detector,
            self.goals[g].rcf,
            obstacle,
            plan.prior,
            self.cfg.competence_threshold,
            self.experts[mover as usize].d,
            self.cfg.scd_expert_level,
        )?;
        self.goals[g].rcf |= bits;
        Some(bits)
    }

    /// Algorithm 1 l. 35-37 and goal discovery: update predictor, Delta C,
    /// Q, expert selector and noise decrease, copy on a successful
    /// transfer, and store a new goal if `change` is new.
    pub fn finish_trial(
        &mut self,
        plan: &TrialPlan,
        mut ep: Episode,
        success: bool,
        change: Option<&M>,
    ) -> TrialEnd {
        let mut end = TrialEnd {
            posterior: 0.0,
            delta_c: 0.0,
            value: 0.0,
            copied: false,
            discovered: None,
        };
        if let (Some(g), Some(e)) = (plan.goal, plan.expert) {
            let cfg = &self.cfg;
            let pt = cfg.im_window as usize;
            let entry = self.goals[g as usize]
                .contexts
                .get_mut(&plan.goal_context)
                .expect("the pursued context exists");
            entry.competence.update(success, cfg.competence_rate, pt);
            end.posterior = entry.competence.chi;
            end.delta_c = competence::delta_c(
                cfg.im_signal,
                cfg.im_absolute,
                &entry.competence,
                plan.prior,
                pt,
            );
            competence::ema(&mut entry.value, end.delta_c, cfg.goal_value_ema);
            end.value = entry.value;
            let s = if success { 1.0 } else { 0.0 };
            competence::ema(
                &mut entry.selector[plan.arm as usize],
                s,
                cfg.expert_value_ema,
            );
            let mut learner = ep.learner.take().unwrap_or_default();
            flush(&mut learner, &ep.y_prev, &mut ep.pending);
            if let (Some((t, _)), true) = (plan.teacher, success) {
                transfer::copy(self.teacher(t), &mut learner);
                self.experts[e as usize].d = self.experts[t as usize].d;
                end.copied = true;
            }
            let rate = self.cfg.noise_decrease_ema;
            let slot = &mut self.experts[e as usize];
            competence::ema(&mut slot.d, s, rate);
            slot.params = Some(learner);
        }
        if let Some(m) = change
            && let Some(i) = self.memory.discover(m)
        {
            self.goals.push(Goal {
                rcf: self.switches.initial_rcf,
                contexts: BTreeMap::new(),
            });
            end.discovered = Some(i as u8);
        }
        end
    }

    /// Feed what `plan`'s trial changed to the state digest: the trained
    /// expert's weights and d, the pursued goal-context's predictor, value
    /// and selector, the goal's rcf, and the number of goals and experts, and the size of the goal memory.
    pub fn hash_trial(&self, plan: &TrialPlan, h: &mut blake3::Hasher) {
        h.update(&(self.goals.len() as u64).to_le_bytes());
        h.update(&self.memory.total_size().to_le_bytes());
        h.update(&(self.experts.len() as u64).to_le_bytes());
        if let (Some(g), Some(e)) = (plan.goal, plan.expert) {
            let slot = &self.experts[e as usize];
            h.update(&slot.d.to_bits().to_le_bytes());
            if let Some(p) = &slot.params {
                p.hash_into(h);
            }
            let goal = &self.goals[g as usize];
            h.update(&goal.rcf.to_le_bytes());
            let entry = &goal.contexts[&plan.goal_context];
            h.update(&entry.competence.chi.to_bits().to_le_bytes());
            for x in &entry.competence.history {
                h.update(&x.to_bits().to_le_bytes());
            }
            h.update(&entry.value.to_bits().to_le_bytes());
            for x in &entry.selector {
                h.update(&x.to_bits().to_le_bytes());
            }
        }
    }
}
