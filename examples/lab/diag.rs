//! Diagnostic of one run: for every window of trials and every
//! discovered goal, how its trials ended (success, obstacle, another sphere,
//! time-out, transfer trials); every new relevant feature with the prior
//! competence, the goal's actual success over its last 30 attempts and the
//! noise sd at that moment; goal-matching misses; and at the end every
//! goal-context's competence, selector values, noise levels and actor biases.
//!
//! ```sh
//! cargo run --release --example diag -- c-grail 0 10000 1000 [config.toml]
//! ```
//!
//! Arguments: system, seed, trials, window, optional config file.
use cgrail::agent::System;
use cgrail::experiment::{Experiment, Outcome, RunSpec};
use cgrail::metrics::Performance;

fn main() {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let system: System = a[0].parse().unwrap();
    let seed: u64 = a[1].parse().unwrap();
    let trials: u64 = a[2].parse().unwrap();
    let window: u64 = a[3].parse().unwrap();
    let config = match a.get(4) {
        Some(p) => cgrail::Config::from_toml_file(std::path::Path::new(p)).unwrap(),
        None => Default::default(),
    };
    let spec = RunSpec {
        system,
        seed,
        trials,
        config,
    };
    let mut exp = Experiment::new(&spec).unwrap();
    let mut perf = Performance::new();
    let mut sph: Vec<u8> = vec![];
    // per goal: [sel, succ, obst, other, timeout, transfer]
    let mut w = vec![[0u32; 6]; 8];
    let mut explore = [0u32; 3];
    let mut last: Vec<std::collections::VecDeque<bool>> = vec![Default::default(); 8];
    let mut gm_miss = 0u32;
    let mut obst_steps = [0u32; 4];
    for t in 0..trials {
        let r = exp.step_trial();
        perf.observe(&r);
        for &(g, s) in &r.discovered_goals {
            sph.push(s);
            println!(
                "t{t}: discovered goal {g} = sphere {s} (pursuing {:?})",
                r.goal
            );
        }
        for &(g, b) in &r.rcf_added {
            let l = &last[g as usize];
            let rate = l.iter().filter(|&&x| x).count() as f64 / l.len().max(1) as f64;
            println!(
                "t{t}: rcf goal {g} (sphere {}) += bit {} prior {:.2} success over its last {} attempts {:.2} noise sd {:.2} at step {}",
                sph[g as usize],
                b.trailing_zeros(),
                r.prior,
                l.len(),
                rate,
                r.noise_sd,
                r.steps
            );
        }
        match r.goal {
            Some(g) => {
                let l = &mut last[g as usize];
                l.push_back(r.success);
                if l.len() > 30 {
                    l.pop_front();
                }
                if let Outcome::Sphere(s) = r.outcome
                    && !r.success
                    && sph.get(g as usize) == Some(&s)
                {
                    gm_miss += 1;
                }
                let e = &mut w[g as usize];
                e[0] += 1;
                if r.success {
                    e[1] += 1
                } else {
                    match r.outcome {
                        Outcome::Obstacle(_) => {
                            e[2] += 1;
                            obst_steps[match r.steps {
                                0..=50 => 0,
                                51..=100 => 1,
                                101..=300 => 2,
                                _ => 3,
                            }] += 1;
                        }
                        Outcome::Sphere(_) => e[3] += 1,
                        Outcome::Timeout => e[4] += 1,
                    }
                }
                if r.transfer.is_some() {
                    e[5] += 1
                }
            }
            None => match r.outcome {
                Outcome::Obstacle(_) => explore[0] += 1,
                Outcome::Sphere(_) => explore[1] += 1,
                Outcome::Timeout => explore[2] += 1,
            },
        }
        if (t + 1) % window == 0 {
            let p = perf.values();
            let mut line = format!(
                "t{:>6} perf {:.2}/{:.2}/{:.2} ctx {:>4} |",
                t + 1,
                p[0],
                p[1],
                p[2],
                r.contexts_total
            );
            for (g, e) in w.iter().enumerate().take(sph.len()) {
                line += &format!(
                    " g{g}(s{}) sel {} ok {} obs {} oth {} to {} tr {} |",
                    sph[g], e[0], e[1], e[2], e[3], e[4], e[5]
                );
            }
            if explore.iter().sum::<u32>() > 0 {
                line += &format!(" explore obs/sph/to {:?}", explore);
            }
            println!("{line}");
            w = vec![[0u32; 6]; 8];
            explore = [0; 3];
        }
    }
    print_end(&exp, &sph, obst_steps, gm_miss);
}

/// The end of the run: obstacle failures by step, goal-matching misses,
/// and every goal's representation and goal-contexts.
fn print_end(exp: &Experiment, sph: &[u8], obst_steps: [u32; 4], gm_miss: u32) {
    println!(
        "obstacle failures by step: <=50 {}, 51-100 {}, 101-300 {}, >300 {}",
        obst_steps[0], obst_steps[1], obst_steps[2], obst_steps[3]
    );
    println!("GM misses (pursued sphere touched, not matched): {gm_miss}");
    for g in 0..exp.agent().goals().len() {
        let m = exp.agent().goal_memory().representation(g);
        let px: Vec<(usize, usize)> = m
            .active()
            .map(|i| (i % cgrail::sim::WIDTH, i / cgrail::sim::WIDTH))
            .collect();
        println!("goal {g} representation: {} pixels {:?}", px.len(), px);
    }
    for (g, goal) in exp.agent().goals().iter().enumerate() {
        println!(
            "goal {g} sphere {} rcf {:09b} contexts {}",
            sph[g],
            goal.rcf,
            goal.contexts.len()
        );
        for (c, e) in &goal.contexts {
            let ex = &exp.agent().experts()[e.experts[0] as usize];
            let ey = &exp.agent().experts()[e.experts[1] as usize];
            let b = |x: &cgrail::agent::ExpertSlot| {
                x.params
                    .as_ref()
                    .map(|p| {
                        (
                            p.actor_bias,
                            p.critic_bias,
                            p.actor.iter().fold(0.0f64, |m, v| m.max(v.abs())),
                        )
                    })
                    .map(|(a, c, m)| format!("bias {:.2?} vb {:.2} max|u| {:.2}", a, c, m))
                    .unwrap_or_default()
            };
            println!(
                "   ctx {:09b} chi {:.2} sel {:.2?} d {:.2}/{:.2} L {} R {}",
                c,
                e.competence.chi,
                e.selector,
                ex.d,
                ey.d,
                b(ex),
                b(ey)
            );
        }
    }
}
