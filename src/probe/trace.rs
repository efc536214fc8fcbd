//! One probe rollout (see the Method of [`super`]): an actor output moved
//! by the agent's smoothed noise with every obstacle absent, the first step
//! at which it touches each plate, and from that its exact end in each of
//! the 512 contexts; counts of those ends over many rollouts.

use serde::Serialize;

use crate::agent::expert::{JOINTS, Noise, to_delta};
use crate::rng::Stream;
use crate::sim::{Arm, N_CONTEXTS, N_OBSTACLES, N_SPHERES, World};

/// A touch that never happened (the step of the first touch, when none).
const NEVER: u32 = u32::MAX;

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
pub(super) struct EndCounts {
    pub(super) rollouts: u64,
    pub(super) spheres: [u64; N_SPHERES],
    pub(super) plates: [u64; N_OBSTACLES],
    pub(super) timeouts: u64,
    pub(super) steps_sphere: u64,
    pub(super) steps_plate: u64,
}

impl EndCounts {
    /// Add `trace` in every context, each counted `weight(context)` times
    /// (its probability under the world's context draw as an integer, 0 to
    /// leave it out; see [`crate::sim::ContextDraw::weight`]).
    pub(super) fn add(&mut self, trace: &Trace, weight: impl Fn(u16) -> u64) {
        self.rollouts += 1;
        for ctx in 0..N_CONTEXTS as u16 {
            let w = weight(ctx);
            if w == 0 {
                continue;
            }
            match trace.in_context(ctx) {
                (End::Sphere(s), t) => {
                    self.spheres[s as usize] += w;
                    self.steps_sphere += w * t as u64;
                }
                (End::Plate(i), t) => {
                    self.plates[i as usize] += w;
                    self.steps_plate += w * t as u64;
                }
                (End::Timeout, _) => self.timeouts += w,
            }
        }
    }

    pub(super) fn merge(&mut self, o: &EndCounts) {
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

    pub(super) fn ends(&self) -> Ends {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::ContextDraw;

    /// A rollout through plate 0, then plate 1, then onto sphere 0.
    fn through_two_plates() -> Trace {
        let mut first = [NEVER; N_OBSTACLES];
        first[0] = 10;
        first[1] = 20;
        Trace {
            first,
            sphere: Some(0),
            end: 30,
        }
    }

    #[test]
    fn ends_are_weighted_by_how_the_world_draws_contexts() {
        let t = through_two_plates();
        let share = |draw: ContextDraw| {
            let mut c = EndCounts::default();
            c.add(&t, |ctx| draw.weight(ctx));
            c.ends()
        };
        // Independent: plate 0 present 1/2; plate 1 first 1/4; neither 1/4.
        let e = share(ContextDraw::Independent);
        assert_eq!((e.plates[0], e.plates[1], e.spheres[0]), (0.5, 0.25, 0.25));
        // By count (n uniform in 0..=9): plate 0 present still 1/2, but
        // P(not 0, 1) = E[n (9 - n)] / 72 = 1/6 and P(neither) = 1/3.
        let e = share(ContextDraw::ByCount);
        assert!((e.plates[0] - 0.5).abs() < 1e-12, "{e:?}");
        assert!((e.plates[1] - 1.0 / 6.0).abs() < 1e-12, "{e:?}");
        assert!((e.spheres[0] - 1.0 / 3.0).abs() < 1e-12, "{e:?}");
        // A weight of 0 leaves a context out.
        let mut c = EndCounts::default();
        c.add(&t, |ctx| u64::from(ctx & 1 == 1));
        assert_eq!(c.ends().plates[0], 1.0);
    }
}
