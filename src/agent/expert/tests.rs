//! Tests of the RBF encoding, the experts' learning and the kernels' bits.

use super::*;

fn grid() -> Rbf {
    Rbf::new([(-1.0, 1.0), (0.0, 4.0), (-2.0, 6.0), (10.0, 20.0)])
}

#[test]
fn activation_is_one_half_midway_between_centres() {
    let rbf = grid();
    for d in 0..JOINTS {
        let c = rbf.centres(d);
        for k in 0..CENTRES - 1 {
            let mid = 0.5 * (c[k] + c[k + 1]);
            let f = rbf.factors(d, mid);
            assert!((f[k] - 0.5).abs() < 1e-12, "joint {d} unit {k}: {}", f[k]);
            assert!((f[k + 1] - 0.5).abs() < 1e-12);
        }
        // At a centre the unit is fully active.
        assert_eq!(rbf.factors(d, c[2])[2], 1.0);
    }
}

#[test]
fn encoding_matches_eq_11() {
    let rbf = grid();
    let x = [0.3, 1.1, 4.4, 12.0];
    let mut y = [0.0; UNITS];
    rbf.encode(&x, &mut y);
    // Unit (k0, k1, k2, k3) = (3, 1, 4, 0).
    let i = ((3 * 5 + 1) * 5 + 4) * 5;
    let mut s = 0.0;
    for (d, k) in [(0, 3), (1, 1), (2, 4), (3, 0)] {
        let c = rbf.centres(d)[k];
        let r = Rbf::new([(-1.0, 1.0), (0.0, 4.0), (-2.0, 6.0), (10.0, 20.0)]);
        s += (x[d] - c) * (x[d] - c) * r.inv_two_var[d];
    }
    let direct = libm::exp(-s);
    assert!(
        (y[i] - direct).abs() < 1e-14 * direct.max(1e-300),
        "{} vs {direct}",
        y[i]
    );
}

/// Reproducible pseudo-random values in [-1, 1) (a 64-bit LCG).
fn values(seed: u64, n: usize) -> Vec<f64> {
    let mut x = seed;
    (0..n)
        .map(|_| {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (x >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        })
        .collect()
}

fn units(v: &[f64]) -> [f64; UNITS] {
    v[..UNITS].try_into().unwrap()
}

/// The documented order, written out from its definition.
fn dot_by_definition(w: &[f64], y: &[f64]) -> f64 {
    let lane = |l: usize| {
        (0..UNITS)
            .filter(|i| i % 8 == l)
            .fold(0.0, |s, i| w[i].mul_add(y[i], s))
    };
    let t: Vec<f64> = (0..4).map(|l| lane(l) + lane(l + 4)).collect();
    (t[0] + t[1]) + (t[2] + t[3])
}

#[test]
fn mul_add_is_the_correctly_rounded_fma() {
    // `f64::mul_add` (hardware FMA here, or the platform's fma) against
    // libm's software fma: both round once, so the bits must agree.
    let a = values(7, 20_000);
    let b = values(8, 20_000);
    let c = values(9, 20_000);
    for i in 0..a.len() {
        let (x, y, z) = (a[i], b[i] * 1e-7, c[i] * libm::exp2((i % 60) as f64 - 30.0));
        assert_eq!(
            x.mul_add(y, z).to_bits(),
            libm::fma(x, y, z).to_bits(),
            "{x} {y} {z}"
        );
    }
}

#[test]
fn every_kernel_level_gives_the_documented_bits() {
    let levels = kernel::levels();
    assert_eq!(levels[0], kernel::Level::Plain);
    for seed in 1..20u64 {
        let w = units(&values(seed, UNITS));
        // Activations span many magnitudes, as the RBF's do.
        let y = units(
            &values(seed + 100, UNITS)
                .iter()
                .map(|v| libm::exp(-20.0 * v.abs()))
                .collect::<Vec<_>>(),
        );
        let want = dot_by_definition(&w, &y);
        for &level in &levels {
            assert_eq!(
                kernel::dot_at(level, &w, &y).to_bits(),
                want.to_bits(),
                "{level:?}"
            );
        }
        // The encoding's outer product: one product per unit at every level.
        let (fa, fb) = (values(seed + 700, 25), values(seed + 800, 25));
        let (fa, fb): ([f64; 25], [f64; 25]) = (fa.try_into().unwrap(), fb.try_into().unwrap());
        for &level in &levels {
            let mut out = [0.0; UNITS];
            kernel::outer_at(level, &fa, &fb, &mut out);
            for i in 0..UNITS {
                assert_eq!(
                    out[i].to_bits(),
                    (fa[i / 25] * fb[i % 25]).to_bits(),
                    "{level:?}"
                );
            }
        }
        // Five rows at once: each row with the one-row dot's bits.
        let rows5: Vec<[f64; UNITS]> = (0..5)
            .map(|r| units(&values(seed + 600 + r, UNITS)))
            .collect();
        let refs: [&[f64; UNITS]; 5] = std::array::from_fn(|r| &rows5[r]);
        for &level in &levels {
            let got = kernel::dots_at(level, refs, &y);
            for r in 0..5 {
                let want = dot_by_definition(&rows5[r], &y);
                assert_eq!(got[r].to_bits(), want.to_bits(), "{level:?} row {r}");
            }
        }
        let yn = units(&values(seed + 200, UNITS));
        let critic0 = values(seed + 300, UNITS);
        let actor0 = values(seed + 400, UNITS * JOINTS);
        let g = values(seed + 500, 5);
        let mut reference = None;
        for &level in &levels {
            for with_dot in [true, false] {
                let (mut c, mut a) = (critic0.clone(), actor0.clone());
                let mut dots = [0.0; 5];
                let ga = [g[1], g[2], g[3], g[4]];
                kernel::update_at(
                    level,
                    &mut c,
                    &mut a,
                    g[0],
                    ga,
                    &y,
                    with_dot.then_some(&yn),
                    &mut dots,
                );
                // The update is w + g y per unit, whatever the level.
                for i in 0..UNITS {
                    assert_eq!(c[i].to_bits(), g[0].mul_add(y[i], critic0[i]).to_bits());
                    for j in 0..JOINTS {
                        let k = j * UNITS + i;
                        assert_eq!(a[k].to_bits(), g[1 + j].mul_add(y[i], actor0[k]).to_bits());
                    }
                }
                if with_dot {
                    assert_eq!(dots[0].to_bits(), dot_by_definition(&c, &yn).to_bits());
                    for j in 0..JOINTS {
                        let want = dot_by_definition(&a[j * UNITS..(j + 1) * UNITS], &yn);
                        assert_eq!(dots[1 + j].to_bits(), want.to_bits(), "{level:?} row {j}");
                    }
                    let bits = dots.map(f64::to_bits);
                    assert_eq!(*reference.get_or_insert(bits), bits, "{level:?}");
                }
            }
        }
    }
}

#[test]
fn untrained_expert_outputs_zero_delta() {
    let e = Expert::new();
    let y = [0.1; UNITS];
    let f = e.forward(&y);
    assert_eq!(f.value, 0.0);
    assert_eq!(f.action, [0.5; 4]);
    assert_eq!(to_delta(&f.action, &[0.01; 4]), [0.0; 4]);
}

#[test]
fn fused_update_equals_update_then_forward() {
    let rbf = grid();
    let mut y = [0.0; UNITS];
    let mut y2 = [0.0; UNITS];
    rbf.encode(&[0.1, 2.0, 1.0, 15.0], &mut y);
    rbf.encode(&[0.2, 2.1, 1.2, 15.5], &mut y2);
    let mut a = Expert::new();
    a.critic[7] = 0.3;
    a.actor[2 * UNITS + 9] = -0.7;
    let mut b = a.clone();
    let ga = [0.01, -0.02, 0.03, 0.0];
    let fa = a.learn_and_forward(&y, 0.05, ga, &y2);
    b.learn(&y, 0.05, ga);
    let fb = b.forward(&y2);
    assert_eq!(a, b);
    assert_eq!(fa, fb);
    assert!((b.value(&y2) - fb.value).abs() < 1e-14);
}

#[test]
fn td_update_moves_value_toward_target() {
    // One state, reward 1, terminal: V must approach 1 at rate lr_c |y|^2.
    let rbf = grid();
    let mut y = [0.0; UNITS];
    rbf.encode(&[0.0, 2.0, 2.0, 15.0], &mut y);
    let mut e = Expert::new();
    for _ in 0..200 {
        let v = e.value(&y);
        let delta = 1.0 - v;
        e.learn(&y, 0.02 * delta, [0.0; 4]);
    }
    let v = e.value(&y);
    assert!((v - 1.0).abs() < 0.05, "{v}");
}

#[test]
fn actor_moves_toward_rewarded_command() {
    let out = [0.5; 4];
    let g = Expert::actor_steps(0.4, 1.0, &[1.0, 0.0, 0.5, 0.75], &out);
    assert_eq!(g, [0.05, -0.05, 0.0, 0.025]);
    // A negative TD error pushes away from the command.
    let g = Expert::actor_steps(0.4, -1.0, &[1.0, 0.0, 0.5, 0.75], &out);
    assert_eq!(g, [-0.05, 0.05, 0.0, -0.025]);
}

#[test]
fn noise_ema_and_clamping() {
    let mut n = Noise::default();
    n.advance(2.0, 0.08, [1.0, -1.0, 0.0, 10.0]);
    assert_eq!(n.n, [0.16, -0.16, 0.0, 1.6]);
    n.advance(2.0, 0.08, [1.0, -1.0, 0.0, 10.0]);
    assert!((n.n[0] - (0.16 + 0.08 * (2.0 - 0.16))).abs() < 1e-15);
    let c = n.apply(&[0.5; 4]);
    assert_eq!(c[3], 1.0);
    assert_eq!(c[2], 0.5);
    assert_eq!(
        to_delta(&[1.0, 0.0, 0.5, 0.75], &[2.0; 4]),
        [2.0, -2.0, 0.0, 1.0]
    );
}
