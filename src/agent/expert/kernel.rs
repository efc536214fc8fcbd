//! The hot loops of the experts (Section III-B6; the critic and actor
//! outputs of Eq. 12-13 and their TD updates, see [`super`]). Every dot
//! product over the 625 units has one order: eight lane sums `s_l` over
//! units `i = l mod 8` in index order, unit 624 last in `s_0`, folded as
//! `t_l = s_l + s_{l+4}` and then `((t0 + t1) + (t2 + t3))`. It is written
//! twice: plain loops (any CPU) and AVX2 + FMA (two 4-lane registers per
//! sum), the latter when the CPU has it (see [`best`]). Every multiply-add
//! is fused (one rounding, as `f64::mul_add`); lanes are independent, so
//! both give the same bits
//! (tested). (An AVX-512 version, one 8-lane register per sum, gave the same
//! bits but whole runs 5% slower on the 2-core Xeon of `docs/performance.md`'s figures,
//! so it was left out.)

#![allow(
    clippy::needless_range_loop,
    reason = "the lane index `l` is the reduction order of the module doc, and it \
              indexes the weights, the activations and the lane sums alike"
)]

use super::sizes::{JOINTS, UNITS};

const LANES: usize = 8;
const BLOCKS: usize = UNITS / LANES; // 78; unit 624 is the tail
const ROWS: usize = 1 + JOINTS;

/// The fold of the eight lane sums.
#[inline(always)]
fn fold(s: [f64; LANES]) -> f64 {
    let t = [s[0] + s[4], s[1] + s[5], s[2] + s[6], s[3] + s[7]];
    (t[0] + t[1]) + (t[2] + t[3])
}

/// The five rows (critic, then actor outputs 0..4) as arrays.
#[inline(always)]
fn rows<'a>(critic: &'a mut [f64], actor: &'a mut [f64]) -> [&'a mut [f64; UNITS]; ROWS] {
    let (a0, rest) = actor.split_at_mut(UNITS);
    let (a1, rest) = rest.split_at_mut(UNITS);
    let (a2, a3) = rest.split_at_mut(UNITS);
    let arr = |x: &'a mut [f64]| -> &'a mut [f64; UNITS] {
        x.try_into().expect("a weight row has 625 units")
    };
    [arr(critic), arr(a0), arr(a1), arr(a2), arr(a3)]
}

pub(super) fn dot_plain(w: &[f64; UNITS], y: &[f64; UNITS]) -> f64 {
    let mut s = [0.0f64; LANES];
    for b in 0..BLOCKS {
        for l in 0..LANES {
            let i = LANES * b + l;
            s[l] = w[i].mul_add(y[i], s[l]);
        }
    }
    s[0] = w[UNITS - 1].mul_add(y[UNITS - 1], s[0]);
    fold(s)
}

/// Row `r` `+= g_r y` for the five rows and, with `DOT`, the updated
/// rows' dot products at `yn` into `dots`. The rows are interleaved so
/// that their five sums run side by side.
#[inline(always)]
fn update_plain<const DOT: bool>(
    w: [&mut [f64; UNITS]; ROWS],
    g: [f64; ROWS],
    y: &[f64; UNITS],
    yn: &[f64; UNITS],
    dots: &mut [f64; ROWS],
) {
    let mut s = [[0.0f64; LANES]; ROWS];
    for b in 0..BLOCKS {
        for r in 0..ROWS {
            for l in 0..LANES {
                let i = LANES * b + l;
                w[r][i] = g[r].mul_add(y[i], w[r][i]);
                if DOT {
                    s[r][l] = w[r][i].mul_add(yn[i], s[r][l]);
                }
            }
        }
    }
    finish::<DOT>(w, g, y, yn, s, dots);
}

/// The tail unit 624 and the folds.
#[inline(always)]
fn finish<const DOT: bool>(
    w: [&mut [f64; UNITS]; ROWS],
    g: [f64; ROWS],
    y: &[f64; UNITS],
    yn: &[f64; UNITS],
    mut s: [[f64; LANES]; ROWS],
    dots: &mut [f64; ROWS],
) {
    let i = UNITS - 1;
    for r in 0..ROWS {
        w[r][i] = g[r].mul_add(y[i], w[r][i]);
        if DOT {
            s[r][0] = w[r][i].mul_add(yn[i], s[r][0]);
            dots[r] = fold(s[r]);
        }
    }
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    use super::{BLOCKS, LANES, ROWS, UNITS, finish, fold};
    use std::arch::x86_64::*;

    /// Four f64 from `x[i..i + 4]`.
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    fn load4(x: &[f64; UNITS], i: usize) -> __m256d {
        let x = &x[i..i + 4];
        // SAFETY: `x` holds four f64 (the slice above is bounds-checked).
        unsafe { _mm256_loadu_pd(x.as_ptr()) }
    }

    #[inline]
    #[target_feature(enable = "avx2,fma")]
    fn store4(x: &mut [f64; UNITS], i: usize, v: __m256d) {
        let x = &mut x[i..i + 4];
        // SAFETY: `x` holds four f64 (the slice above is bounds-checked).
        unsafe { _mm256_storeu_pd(x.as_mut_ptr(), v) }
    }

    #[inline]
    #[target_feature(enable = "avx2,fma")]
    fn lanes4(lo: __m256d, hi: __m256d) -> [f64; LANES] {
        let mut s = [0.0f64; LANES];
        // SAFETY: `s` holds eight f64.
        unsafe {
            _mm256_storeu_pd(s.as_mut_ptr(), lo);
            _mm256_storeu_pd(s.as_mut_ptr().add(4), hi);
        }
        s
    }

    #[target_feature(enable = "avx2,fma")]
    pub fn dot_avx2(w: &[f64; UNITS], y: &[f64; UNITS]) -> f64 {
        let mut lo = _mm256_setzero_pd();
        let mut hi = _mm256_setzero_pd();
        for b in 0..BLOCKS {
            let i = LANES * b;
            lo = _mm256_fmadd_pd(load4(w, i), load4(y, i), lo);
            hi = _mm256_fmadd_pd(load4(w, i + 4), load4(y, i + 4), hi);
        }
        let mut s = lanes4(lo, hi);
        s[0] = w[UNITS - 1].mul_add(y[UNITS - 1], s[0]);
        fold(s)
    }

    /// The five rows' dot products at `y`, side by side: each row's two
    /// sums are [`dot_avx2`]'s, so each result has its bits, but the five
    /// rows' ten independent sums hide the fused multiply-add's latency
    /// that one row's two cannot.
    #[target_feature(enable = "avx2,fma")]
    pub fn dots_avx2(w: [&[f64; UNITS]; ROWS], y: &[f64; UNITS]) -> [f64; ROWS] {
        let mut lo = [_mm256_setzero_pd(); ROWS];
        let mut hi = [_mm256_setzero_pd(); ROWS];
        for b in 0..BLOCKS {
            let i = LANES * b;
            let (y0, y1) = (load4(y, i), load4(y, i + 4));
            for r in 0..ROWS {
                lo[r] = _mm256_fmadd_pd(load4(w[r], i), y0, lo[r]);
                hi[r] = _mm256_fmadd_pd(load4(w[r], i + 4), y1, hi[r]);
            }
        }
        std::array::from_fn(|r| {
            let mut s = lanes4(lo[r], hi[r]);
            s[0] = w[r][UNITS - 1].mul_add(y[UNITS - 1], s[0]);
            fold(s)
        })
    }

    #[target_feature(enable = "avx2,fma")]
    pub fn update_avx2<const DOT: bool>(
        w: [&mut [f64; UNITS]; ROWS],
        g: [f64; ROWS],
        y: &[f64; UNITS],
        yn: &[f64; UNITS],
        dots: &mut [f64; ROWS],
    ) {
        let gv = g.map(|x| _mm256_set1_pd(x));
        let mut lo = [_mm256_setzero_pd(); ROWS];
        let mut hi = [_mm256_setzero_pd(); ROWS];
        for b in 0..BLOCKS {
            let i = LANES * b;
            let (y0, y1) = (load4(y, i), load4(y, i + 4));
            let (n0, n1) = (load4(yn, i), load4(yn, i + 4));
            for r in 0..ROWS {
                let w0 = _mm256_fmadd_pd(gv[r], y0, load4(w[r], i));
                let w1 = _mm256_fmadd_pd(gv[r], y1, load4(w[r], i + 4));
                store4(w[r], i, w0);
                store4(w[r], i + 4, w1);
                if DOT {
                    lo[r] = _mm256_fmadd_pd(w0, n0, lo[r]);
                    hi[r] = _mm256_fmadd_pd(w1, n1, hi[r]);
                }
            }
        }
        let mut s = [[0.0f64; LANES]; ROWS];
        for r in 0..ROWS {
            s[r] = lanes4(lo[r], hi[r]);
        }
        finish::<DOT>(w, g, y, yn, s, dots);
    }
}

/// `y[25 p + q] = a[p] b[q]` (the last step of the RBF encoding).
#[inline(always)]
fn outer_plain(a: &[f64; 25], b: &[f64; 25], y: &mut [f64; UNITS]) {
    for (p, row) in y.chunks_exact_mut(25).enumerate() {
        for (q, yq) in row.iter_mut().enumerate() {
            *yq = a[p] * b[q];
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn outer_avx2(a: &[f64; 25], b: &[f64; 25], y: &mut [f64; UNITS]) {
    use std::arch::x86_64::*;
    // `b` as six 4-lane registers and its last element; each row of `y` is
    // `a[p]` times them (one product per unit, as the plain loop).
    // SAFETY: every pointer below stays inside `b` (25 f64) or inside the
    // 25-unit row `row` of `y`.
    unsafe {
        let bv: [__m256d; 6] = std::array::from_fn(|k| _mm256_loadu_pd(b.as_ptr().add(4 * k)));
        for (p, row) in y.chunks_exact_mut(25).enumerate() {
            let av = _mm256_set1_pd(a[p]);
            for (k, v) in bv.iter().enumerate() {
                _mm256_storeu_pd(row.as_mut_ptr().add(4 * k), _mm256_mul_pd(av, *v));
            }
            row[24] = a[p] * b[24];
        }
    }
}

/// `y[25 p + q] = a[p] b[q]` at `level` (one product per unit, so every
/// level gives the same bits).
pub fn outer_at(level: Level, a: &[f64; 25], b: &[f64; 25], y: &mut [f64; UNITS]) {
    match level {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `level` was detected on this CPU.
        Level::Avx2 => unsafe { outer_avx2(a, b, y) },
        _ => outer_plain(a, b, y),
    }
}

/// [`outer_at`] at [`best`].
pub fn outer(a: &[f64; 25], b: &[f64; 25], y: &mut [f64; UNITS]) {
    outer_at(best(), a, b, y)
}

/// Which implementation this CPU runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Level {
    /// Plain loops.
    Plain,
    /// AVX2.
    Avx2,
}

/// Every level this CPU can run, widest last.
pub fn levels() -> Vec<Level> {
    let mut v = vec![Level::Plain];
    #[cfg(target_arch = "x86_64")]
    {
        if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
            v.push(Level::Avx2);
        }
    }
    v
}

/// The level [`dot`], [`outer`] and the experts' updates use: AVX2 + FMA if
/// the CPU has them, else plain loops; `CGRAIL_KERNEL=plain` forces the
/// plain loops. Both give the same bits; the variable exists to show
/// that end to end and to time them.
#[inline]
pub fn best() -> Level {
    static CHOSEN: std::sync::OnceLock<Level> = std::sync::OnceLock::new();
    *CHOSEN.get_or_init(|| {
        let available = levels();
        let has = |l| available.contains(&l);
        match std::env::var("CGRAIL_KERNEL").as_deref() {
            Ok("plain") => Level::Plain,
            _ if has(Level::Avx2) => Level::Avx2,
            _ => Level::Plain,
        }
    })
}

/// `w . y` at `level` (which must be one of [`levels`]).
pub fn dot_at(level: Level, w: &[f64; UNITS], y: &[f64; UNITS]) -> f64 {
    match level {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `level` was detected on this CPU.
        Level::Avx2 => unsafe { x86::dot_avx2(w, y) },
        _ => dot_plain(w, y),
    }
}

/// `w . y` at [`best`].
pub fn dot(w: &[f64; UNITS], y: &[f64; UNITS]) -> f64 {
    dot_at(best(), w, y)
}

/// The five rows' `w_r . y` at `level`, each with [`dot_at`]'s bits.
pub fn dots_at(level: Level, w: [&[f64; UNITS]; ROWS], y: &[f64; UNITS]) -> [f64; ROWS] {
    match level {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `level` was detected on this CPU.
        Level::Avx2 => unsafe { x86::dots_avx2(w, y) },
        _ => w.map(|row| dot_plain(row, y)),
    }
}

/// [`dots_at`] at [`best`].
pub fn dots(w: [&[f64; UNITS]; ROWS], y: &[f64; UNITS]) -> [f64; ROWS] {
    dots_at(best(), w, y)
}

/// Critic `+= gc y`, actor output `j` `+= ga_j y`; with `yn`, the five
/// updated dot products at `yn` go to `dots` (critic first), at `level`.
#[allow(
    clippy::too_many_arguments,
    reason = "each level's kernel borrows the critic and actor rows, their gradients and \
              both activations apart; a struct would only carry them into one call"
)]
pub fn update_at(
    level: Level,
    critic: &mut [f64],
    actor: &mut [f64],
    gc: f64,
    ga: [f64; JOINTS],
    y: &[f64; UNITS],
    yn: Option<&[f64; UNITS]>,
    dots: &mut [f64; ROWS],
) {
    let w = rows(critic, actor);
    let g = [gc, ga[0], ga[1], ga[2], ga[3]];
    match (level, yn) {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `level` was detected on this CPU.
        (Level::Avx2, Some(yn)) => unsafe { x86::update_avx2::<true>(w, g, y, yn, dots) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: as above.
        (Level::Avx2, None) => unsafe { x86::update_avx2::<false>(w, g, y, y, dots) },
        (_, Some(yn)) => update_plain::<true>(w, g, y, yn, dots),
        (_, None) => update_plain::<false>(w, g, y, y, dots),
    }
}
