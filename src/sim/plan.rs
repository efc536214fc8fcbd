//! A joint-space reach planner, used to show that the world is solvable in
//! every context and that obstacles make it context dependent (tests, the
//! `scene` command's drawings). The agent never uses it: it reads the
//! world's ground truth.
//!
//! # Design
//!
//! Greedy best-first search on a grid of joint angles anchored at the start
//! posture (spacing [`PlanOptions::grid_deg`]), moving one joint one grid
//! step at a time, always expanding the posture whose scoop is nearest the
//! target sphere. Each grid move is executed as steps of at most
//! `max_delta` per joint with exactly the arithmetic of
//! [`World::step`](super::World::step), and every step's sensor position is
//! tested against the present objects: a plan is a list of step deltas
//! that, fed to `World::step` from the start posture, touches the target
//! and nothing before it.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use super::arm::Arm;
use super::scene::Touch;
use super::world::World;

/// Planner settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanOptions {
    /// Grid spacing in joint space, degrees (default: `3.0`).
    pub grid_deg: f64,
    /// Give up after expanding this many postures (default: `400000`).
    pub max_expansions: usize,
}

impl Default for PlanOptions {
    fn default() -> Self {
        PlanOptions {
            grid_deg: 3.0,
            max_expansions: 400_000,
        }
    }
}

/// A found reach.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    /// The per-step joint deltas (each within `±max_delta`), from the start posture.
    pub deltas: Vec<[f64; 4]>,
    /// Postures expanded by the search.
    pub expansions: usize,
}

struct Node {
    q: [f64; 4],
    parent: u32,
    joint: u8,
    sign: i8,
}

/// Search for a reach of sphere `target` with `arm` in `context`: a step
/// sequence from the start posture whose last step touches the sphere and
/// whose earlier steps touch nothing present. `None` if the search gives up.
pub fn plan_reach(
    world: &World,
    arm: Arm,
    target: usize,
    context: u16,
    opts: &PlanOptions,
) -> Option<Plan> {
    let mut w = world.clone();
    w.reset(context);
    let model = w.arm_model(arm).clone();
    let limits = w.joint_limits();
    let start = w.start_posture();
    let md = w.max_delta();
    let h = opts.grid_deg.to_radians();
    let centre = w.scene().spheres[target];
    // Grid bookkeeping.
    let offset: [i64; 4] = std::array::from_fn(|j| ((start[j] - limits[j].0) / h).floor() as i64);
    let count: [i64; 4] =
        std::array::from_fn(|j| offset[j] + ((limits[j].1 - start[j]) / h).floor() as i64 + 1);
    let cell = |q: &[f64; 4]| -> usize {
        let mut idx = 0i64;
        for j in 0..4 {
            let i = (((q[j] - start[j]) / h).round() as i64 + offset[j]).clamp(0, count[j] - 1);
            idx = idx * count[j] + i;
        }
        idx as usize
    };
    let total = count.iter().product::<i64>() as usize;
    let mut seen = vec![false; total];
    let key = |q: &[f64; 4]| -> u64 {
        let d = (model.pose(q).scoop - centre).norm();
        (d * 1e9) as u64
    };
    let mut nodes = vec![Node {
        q: start,
        parent: u32::MAX,
        joint: 0,
        sign: 0,
    }];
    seen[cell(&start)] = true;
    let mut heap = BinaryHeap::new();
    let mut tie = 0u64;
    heap.push(Reverse((key(&start), tie, 0u32)));
    let mut expansions = 0;
    while let Some(Reverse((_, _, id))) = heap.pop() {
        expansions += 1;
        if expansions > opts.max_expansions {
            return None;
        }
        let q0 = nodes[id as usize].q;
        for j in 0..4 {
            for sign in [1i8, -1] {
                let target_q = q0[j] + sign as f64 * h;
                if target_q < limits[j].0 - 1e-12 || target_q > limits[j].1 + 1e-12 {
                    continue;
                }
                let n = (h / md[j] - 1e-9).ceil().max(1.0) as usize;
                let mut d = [0.0; 4];
                d[j] = sign as f64 * h / n as f64;
                let mut q = q0;
                let mut ok = true;
                for s in 0..n {
                    q = World::advance(&q, &d, &md, &limits);
                    match w.touch_at(&model.pose(&q).scoop) {
                        None => {}
                        Some(Touch::Sphere(i)) if i as usize == target => {
                            let mut edges = Vec::new();
                            let mut at = id;
                            while at != 0 {
                                let node = &nodes[at as usize];
                                edges.push((node.joint as usize, node.sign));
                                at = node.parent;
                            }
                            edges.reverse();
                            let mut deltas = Vec::new();
                            for (jj, sg) in edges {
                                let m = (h / md[jj] - 1e-9).ceil().max(1.0) as usize;
                                let mut dd = [0.0; 4];
                                dd[jj] = sg as f64 * h / m as f64;
                                deltas.extend(std::iter::repeat_n(dd, m));
                            }
                            deltas.extend(std::iter::repeat_n(d, s + 1));
                            return Some(Plan { deltas, expansions });
                        }
                        Some(_) => {
                            ok = false;
                            break;
                        }
                    }
                }
                if !ok {
                    continue;
                }
                let c = cell(&q);
                if seen[c] {
                    continue;
                }
                seen[c] = true;
                nodes.push(Node {
                    q,
                    parent: id,
                    joint: j as u8,
                    sign,
                });
                tie += 1;
                heap.push(Reverse((key(&q), tie, (nodes.len() - 1) as u32)));
            }
        }
    }
    None
}

/// Feed `deltas` to `world` (after `reset(context)`) with `arm` and report
/// the first touch and the step (1-based) at which it happened.
pub fn replay(
    world: &mut World,
    arm: Arm,
    context: u16,
    deltas: &[[f64; 4]],
) -> Option<(Touch, usize)> {
    world.reset(context);
    for (i, d) in deltas.iter().enumerate() {
        if let Some(t) = world.step(arm, *d).touch {
            return Some((t, i + 1));
        }
    }
    None
}

/// The direct reach of sphere `target` with `arm`, the path that works
/// when no obstacle is in the way: a straight line in joint space, at full
/// speed, from the start posture to the touching posture nearest to it
/// (fewest steps, i.e. smallest largest-joint change). The touching posture
/// is the best of a `grid_deg` grid over the joint limits, refined by
/// halving coordinate steps. `None` if no grid posture touches the sphere.
pub fn direct_reach(
    world: &World,
    arm: Arm,
    target: usize,
    grid_deg: f64,
) -> Option<Vec<[f64; 4]>> {
    let model = world.arm_model(arm);
    let limits = world.joint_limits();
    let start = world.start_posture();
    let md = world.max_delta();
    let scene = world.scene();
    let touches = |q: &[f64; 4]| scene.touches_sphere(&model.pose(q).scoop, target);
    let cost = |q: &[f64; 4]| -> f64 {
        (0..4)
            .map(|j| ((q[j] - start[j]) / md[j]).abs())
            .fold(0.0, f64::max)
    };
    let h = grid_deg.to_radians();
    let n: [usize; 4] =
        std::array::from_fn(|j| ((limits[j].1 - limits[j].0) / h).floor() as usize + 1);
    let mut best: Option<([f64; 4], f64)> = None;
    for a in 0..n[0] {
        for b in 0..n[1] {
            for c in 0..n[2] {
                for d in 0..n[3] {
                    let idx = [a, b, c, d];
                    let q: [f64; 4] = std::array::from_fn(|j| limits[j].0 + idx[j] as f64 * h);
                    let k = cost(&q);
                    if best.is_none_or(|(_, bk)| k < bk) && touches(&q) {
                        best = Some((q, k));
                    }
                }
            }
        }
    }
    let (mut q, mut k) = best?;
    let mut step = h / 2.0;
    while step > 1e-4 {
        let mut improved = true;
        while improved {
            improved = false;
            for j in 0..4 {
                for sign in [-1.0, 1.0] {
                    let mut p = q;
                    p[j] = (p[j] + sign * step).clamp(limits[j].0, limits[j].1);
                    let pk = cost(&p);
                    if pk < k && touches(&p) {
                        q = p;
                        k = pk;
                        improved = true;
                    }
                }
            }
        }
        step /= 2.0;
    }
    let steps = k.ceil().max(1.0) as usize;
    let delta: [f64; 4] = std::array::from_fn(|j| (q[j] - start[j]) / steps as f64);
    Some(vec![delta; steps])
}
