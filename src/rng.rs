//! Named deterministic random streams and a libm-based Gaussian sampler.
//!
//! Every random draw of an experiment comes from one of the [`StreamId`]
//! streams. All are ChaCha8 generators seeded from the run's seed and told
//! apart by ChaCha's 64-bit stream number, so
//!
//! - the context sequence of a seed is the same for every system (paired
//!   comparisons between `bandit`, `c-transfer`, `smart-c-bandit`, `c-grail`);
//! - a new draw in one mechanism never shifts the draws of another.
//!
//! Uniform floats take the top 53 bits of a `u64`. Gaussian samples use the
//! Box–Muller transform with `libm::log`, `libm::sqrt`, `libm::cos` and
//! `libm::sin` (never `f64::ln` & co., whose bits depend on the host's libm
//! and CPU), and keep the second sample of each pair for the next call.
//!
//! A stream's position is its ChaCha word position plus the cached spare
//! Gaussian, so checkpoints store [`StreamState`] rather than the generator.

use rand_chacha::ChaCha8Rng;
use rand_core::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};

/// The purposes that own a random stream. The discriminant is the ChaCha
/// stream number and is part of the determinism contract: never renumber.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[repr(u64)]
pub enum StreamId {
    /// The 9-bit obstacle context drawn at the start of each trial.
    Contexts = 1,
    /// Exploration noise added to the experts' actor outputs.
    Noise = 2,
    /// The goal selector's softmax draw.
    GoalSelection = 3,
    /// The expert selector's softmax draw (which arm).
    ExpertSelection = 4,
    /// Whether to transfer, and from which teacher.
    Transfer = 5,
    /// Anything the world itself draws (reserved; the default world draws nothing).
    World = 6,
    /// Reproducible statistics in `summarize` (bootstrap resampling).
    Statistics = 7,
    /// `cgrail probe`'s rollouts (never used by an experiment).
    Probe = 8,
    /// `cgrail eval`'s episodes (never used by an experiment).
    Eval = 9,
}

/// One named stream: a ChaCha8 generator plus the spare Gaussian sample.
#[derive(Debug, Clone)]
pub struct Stream {
    rng: ChaCha8Rng,
    spare: Option<f64>,
}

/// The serialisable position of a [`Stream`] (for checkpoints and digests).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct StreamState {
    /// ChaCha word position.
    pub word_pos: u128,
    /// The cached second Box–Muller sample, as bits.
    pub spare: Option<u64>,
}

impl Stream {
    /// The stream `id` of the run with `seed`.
    pub fn new(seed: u64, id: StreamId) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(id as u64);
        Stream { rng, spare: None }
    }

    /// A stream restored to `state`.
    /// Stream `id` of job `job` of a tool's parallel work (`probe`, `eval`):
    /// seeded from `seed` and the job's index, so each job's draws are the
    /// same whatever thread runs it. The seed is
    /// `seed * 0x9e3779b97f4a7c15 ^ (job + 1)` (wrapping).
    pub fn for_job(seed: u64, id: StreamId, job: u64) -> Self {
        Stream::new(
            seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ job.wrapping_add(1),
            id,
        )
    }

    pub fn restore(seed: u64, id: StreamId, state: StreamState) -> Self {
        let mut s = Stream::new(seed, id);
        s.rng.set_word_pos(state.word_pos);
        s.spare = state.spare.map(f64::from_bits);
        s
    }

    /// Where this stream is.
    pub fn state(&self) -> StreamState {
        StreamState {
            word_pos: self.rng.get_word_pos(),
            spare: self.spare.map(f64::to_bits),
        }
    }

    /// A uniform `u64`.
    pub fn next_u64(&mut self) -> u64 {
        self.rng.next_u64()
    }

    /// A uniform float in `[0, 1)` with 53 random bits.
    pub fn uniform(&mut self) -> f64 {
        (self.rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// A uniform integer in `0..n` (`n > 0`), by rejection so it is unbiased.
    pub fn below(&mut self, n: u64) -> u64 {
        assert!(n > 0, "below(0)");
        let zone = u64::MAX - (u64::MAX % n);
        loop {
            let x = self.rng.next_u64();
            if x < zone {
                return x % n;
            }
        }
    }

    /// A standard normal sample (mean 0, sd 1), Box–Muller with libm.
    pub fn normal(&mut self) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        // u1 in (0, 1] so that ln(u1) is finite.
        let u1 = 1.0 - self.uniform();
        let u2 = self.uniform();
        let r = libm::sqrt(-2.0 * libm::log(u1));
        let theta = 2.0 * core::f64::consts::PI * u2;
        // sincos has the bits of sin and cos (tested in `sim::arm`).
        let (s, c) = libm::sincos(theta);
        self.spare = Some(r * s);
        r * c
    }

    /// Index drawn with probability proportional to `weights` (non-negative,
    /// not all zero). The cumulative sum runs in index order.
    pub fn categorical(&mut self, weights: &[f64]) -> usize {
        let total: f64 = weights.iter().sum();
        let u = self.uniform() * total;
        let mut acc = 0.0;
        for (i, w) in weights.iter().enumerate() {
            acc += w;
            if u < acc {
                return i;
            }
        }
        // Rounding can leave u == total: take the last non-zero weight.
        weights.iter().rposition(|&w| w > 0.0).unwrap_or(0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_are_independent_and_repeatable() {
        let mut a = Stream::new(7, StreamId::Contexts);
        let mut b = Stream::new(7, StreamId::Contexts);
        let mut c = Stream::new(7, StreamId::Noise);
        let xa: Vec<u64> = (0..8).map(|_| a.next_u64()).collect();
        let xb: Vec<u64> = (0..8).map(|_| b.next_u64()).collect();
        let xc: Vec<u64> = (0..8).map(|_| c.next_u64()).collect();
        assert_eq!(xa, xb);
        assert_ne!(xa, xc);
    }

    #[test]
    fn restore_continues_where_it_stopped() {
        let mut a = Stream::new(3, StreamId::Noise);
        for _ in 0..5 {
            a.normal();
        }
        let st = a.state();
        let mut b = Stream::restore(3, StreamId::Noise, st);
        for _ in 0..9 {
            assert_eq!(a.normal().to_bits(), b.normal().to_bits());
        }
    }

    #[test]
    fn normal_has_unit_moments() {
        let mut s = Stream::new(11, StreamId::Noise);
        let n = 200_000;
        let (mut m, mut v) = (0.0, 0.0);
        for _ in 0..n {
            let z = s.normal();
            m += z;
            v += z * z;
        }
        m /= n as f64;
        v = v / n as f64 - m * m;
        assert!(m.abs() < 0.01, "mean {m}");
        assert!((v - 1.0).abs() < 0.01, "variance {v}");
    }

    #[test]
    fn categorical_follows_weights() {
        let mut s = Stream::new(5, StreamId::GoalSelection);
        let mut counts = [0usize; 3];
        for _ in 0..30_000 {
            counts[s.categorical(&[1.0, 0.0, 3.0])] += 1;
        }
        assert_eq!(counts[1], 0);
        let frac = counts[2] as f64 / 30_000.0;
        assert!((frac - 0.75).abs() < 0.02, "{frac}");
    }
}
