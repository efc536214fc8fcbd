//! The paper's results from the recordings of its protocol: the claims
//! table ([`crate::claims`]), Fig. 3 and Fig. 9 ([`crate::plot`]), as
//! `cgrail paper` writes them.
//!
//! - Fig. 3: one panel per system (the paper's order), each goal's
//!   performance over trials, the mean over seeds with the min..max band;
//!   a point every [`fig3_every`] trials. The same figure as
//!   `cgrail summarize DIR --every E --plot fig3.svg`.
//! - Fig. 9: C-GRAIL on its first seed, the goal of the left sphere (the
//!   paper's goal 1): performance in each of the 8 contexts of the target's
//!   own obstacles, new relevant features, transfers and copies, Delta C; a
//!   point every [`fig9_every`] trials. The same figure as
//!   `cgrail summarize DIR/c-grail-seed0.mcap --every E --detail-plot fig9.svg --goal left`.
//!
//! Each recording is read once, and dropped once its part is taken, so the
//! whole protocol (40 recordings of 50,000 trials) needs no more memory
//! than the recordings being read at the same time.

use std::path::Path;

use crate::agent::System;
use crate::claims::{self, RunSummary};
use crate::error::{Error, Result};
use crate::metrics::CurvePoint;
use crate::sweep::{self, Job};

/// Trials between two points of Fig. 3: a hundredth of the run (500 for
/// the paper's 50,000 trials), at least 1.
pub fn fig3_every(trials: u64) -> u64 {
    (trials / 100).max(1)
}

/// Trials between two points of Fig. 9: a two-hundredth of the run (250
/// for the paper's 50,000 trials), at least 1.
pub fn fig9_every(trials: u64) -> u64 {
    (trials / 200).max(1)
}

/// The sphere Fig. 9 draws: the left one (the paper's goal 1).
pub const FIG9_SPHERE: usize = 0;

/// The paper's results from the recordings of a protocol.
#[derive(Debug, Clone)]
pub struct Results {
    /// The claims table.
    pub claims: claims::Table,
    /// Fig. 3 as SVG.
    pub fig3: String,
    /// Fig. 9 as SVG, and the seed it shows (`None` without C-GRAIL).
    pub fig9: Option<(u64, String)>,
}

/// What one recording gives.
struct Part {
    summary: RunSummary,
    curve: Vec<CurvePoint>,
    fig9: Option<String>,
}

/// The results from the complete recordings `dir/{system}-seed{seed}.mcap`
/// of every system of `systems` with every seed of `seeds`, `trials` trials
/// each, read with `threads` threads (0: one per core).
pub fn results(
    dir: &Path,
    systems: &[System],
    seeds: std::ops::Range<u64>,
    trials: u64,
    threads: usize,
) -> Result<Results> {
    let jobs = sweep::jobs(systems, seeds.clone(), None);
    let fig9_seed = seeds.start;
    let parts = sweep::run_parallel(&jobs, threads, |job: &Job| {
        let path = sweep::job_path(dir, job);
        let rec = crate::record::read_with_trials(&path)?;
        if !rec.is_complete() || rec.trials() < trials {
            let p = path.display();
            return Err(Error::Invalid(rec.warning().unwrap_or_else(|| {
                format!(
                    "{p} holds {} trials, not the {trials} asked for",
                    rec.trials()
                )
            })));
        }
        let records = &rec.records[..trials as usize];
        let fig9 = (job.system == System::CGrail && job.seed == fig9_seed)
            .then(|| {
                let run = format!("{}, seed {}", job.system.name(), job.seed);
                let opts = crate::plot::PlotOptions::default();
                crate::plot::goal_detail_svg(records, FIG9_SPHERE, fig9_every(trials), &run, &opts)
            })
            .transpose()?;
        Ok(Part {
            summary: claims::summarise(job.system, job.seed, records, claims::DEFAULT_EVERY),
            curve: crate::metrics::curve(records, fig3_every(trials)),
            fig9,
        })
    })?;
    // One panel per system, in the paper's order (Fig. 3 a-d), labelled as
    // `summarize` labels a group whose settings are all the same.
    let mut panels: Vec<crate::plot::Panel> = Vec::new();
    for (job, part) in jobs.iter().zip(&parts) {
        let k = match panels.iter().position(|p| p.label == job.system.name()) {
            Some(k) => k,
            None => {
                panels.push(crate::plot::Panel {
                    label: job.system.name().to_string(),
                    ..Default::default()
                });
                panels.len() - 1
            }
        };
        panels[k].curves.push(part.curve.clone());
        panels[k].seeds.push(job.seed);
    }
    panels.sort_by_key(|p| System::ALL.iter().position(|s| s.name() == p.label));
    let fig3 = crate::plot::learning_curves_svg(&panels, &crate::plot::PlotOptions::default())?;
    let fig9 = parts
        .iter()
        .find_map(|p| p.fig9.clone())
        .map(|svg| (fig9_seed, svg));
    let summaries: Vec<RunSummary> = parts.into_iter().map(|p| p.summary).collect();
    Ok(Results {
        claims: claims::table(&summaries, trials, claims::DEFAULT_EVERY)?,
        fig3,
        fig9,
    })
}
