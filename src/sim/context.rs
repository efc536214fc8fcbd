//! The 9-bit context of a trial, which says which obstacles are present:
//! each obstacle's bit, how each trial's context is drawn
//! ([`ContextDraw`], `world.context_draw`) and how one is written on the
//! command line ([`parse_context`]). The leaf of `sim/`.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::percept::{N_CONTEXTS, N_OBSTACLES};
use crate::rng::Stream;

/// The index of obstacle `k` (0 left of it, 1 middle, 2 right of it) of
/// target `target` (0 left, 1 centre, 2 right sphere): `3 target + k`, which
/// is also its bit in a context.
pub const fn obstacle_index(target: usize, k: usize) -> usize {
    3 * target + k
}

/// Whether obstacle `i` is present in `context` (bit `i`).
pub const fn obstacle_present(context: u16, i: usize) -> bool {
    (context >> i) & 1 == 1
}

/// The context of one trial: 9 uniform bits from the contexts stream
/// ([`crate::rng::StreamId::Contexts`]), one `u64` draw per trial
/// ([`ContextDraw::Independent`]).
pub fn draw_context(stream: &mut Stream) -> u16 {
    (stream.next_u64() & 0x1ff) as u16
}

/// How each trial's context is drawn (`world.context_draw`). The paper
/// says only that "at the beginning of each trial, the number of the
/// obstacles changes, thus configuring a new context" (Section IV-A).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ContextDraw {
    /// Every obstacle present with probability 1/2, independently: all 512
    /// contexts equally likely, one `u64` per trial. Each goal-context then
    /// comes about 33 times in 50,000 trials, too seldom for any to reach
    /// the transfer threshold, and C-Transfer stays at 0.1-0.2
    /// (docs/lab/screens/c-transfer). Every recording made before
    /// `context_draw` existed drew contexts so.
    Independent,
    /// The number of obstacles uniform in 0..=9, then which ones uniformly
    /// among the C(9, n) sets: the obstacle-free and the all-obstacle
    /// contexts each come in 1 trial of 10, a two-obstacle context in 1 of
    /// 360. Two unbiased draws ([`Stream::below`]) per trial. The default:
    /// the frequent contexts are practised enough to become teachers, and
    /// C-Transfer reaches the paper's level (docs/lab/screens/c-transfer).
    #[default]
    ByCount,
}

impl ContextDraw {
    /// The probability of `context` under this draw, exactly, as an integer
    /// weight out of [`ContextDraw::total_weight`] (what the probe averages
    /// contexts with).
    pub fn weight(self, context: u16) -> u64 {
        match self {
            ContextDraw::Independent => 1,
            ContextDraw::ByCount => BY_COUNT_LCM / SETS_WITH[context.count_ones() as usize],
        }
    }

    /// The sum of [`ContextDraw::weight`] over the 512 contexts.
    pub fn total_weight(self) -> u64 {
        match self {
            ContextDraw::Independent => N_CONTEXTS as u64,
            ContextDraw::ByCount => (N_OBSTACLES as u64 + 1) * BY_COUNT_LCM,
        }
    }
}

/// C(9, n): how many contexts have `n` obstacles.
const SETS_WITH: [u64; N_OBSTACLES + 1] = [1, 9, 36, 84, 126, 126, 84, 36, 9, 1];

/// The least common multiple of C(9, n) over n: 252, so that every
/// by-count weight `252 / C(9, n)` is an integer.
const BY_COUNT_LCM: u64 = 252;

/// The contexts with `n` obstacles, in increasing order.
fn contexts_with(n: u32) -> impl Iterator<Item = u16> {
    (0..N_CONTEXTS as u16).filter(move |c| c.count_ones() == n)
}

/// The context of one trial drawn as `draw` says, from the contexts stream.
pub fn draw_context_as(draw: ContextDraw, stream: &mut Stream) -> u16 {
    match draw {
        ContextDraw::Independent => draw_context(stream),
        ContextDraw::ByCount => {
            let n = stream.below(N_OBSTACLES as u64 + 1) as u32;
            let sets = SETS_WITH[n as usize];
            let k = stream.below(sets) as usize;
            contexts_with(n)
                .nth(k)
                .expect("k is below the number of sets")
        }
    }
}

/// Parse a context given as `0b...` (binary), `0x...` (hex) or decimal;
/// it must fit in 9 bits.
pub fn parse_context(text: &str) -> Result<u16> {
    let t = text.trim().replace('_', "");
    let parsed = if let Some(b) = t.strip_prefix("0b").or_else(|| t.strip_prefix("0B")) {
        u64::from_str_radix(b, 2)
    } else if let Some(h) = t.strip_prefix("0x").or_else(|| t.strip_prefix("0X")) {
        u64::from_str_radix(h, 16)
    } else {
        t.parse::<u64>()
    };
    let value = parsed.map_err(|_| {
        Error::Invalid(format!(
            "context '{text}' is not a number: give the 9 obstacle bits as binary \
             (0b101000011), hex (0x143) or decimal (323)"
        ))
    })?;
    if value >= N_CONTEXTS as u64 {
        return Err(Error::Invalid(format!(
            "context '{text}' ({value}) is out of range: a context has 9 bits, \
             one per obstacle, so it is 0..=511"
        )));
    }
    Ok(value as u16)
}
