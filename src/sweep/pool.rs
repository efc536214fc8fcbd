//! Running a sweep's jobs in parallel ([`run_parallel`]): longest first
//! ([`start_order`]), with at most half the workers on memory-heavy runs
//! ([`memory_heavy`]), results in job order.

use super::jobs::Job;
use crate::agent::System;
use crate::error::{Error, Result};

/// How much work a system's recording is, relative to the others: the mean
/// learning steps of a 50,000-trial run in the paper's protocol on the
/// default world, in millions (measured on seeds 0..9: C-Transfer 18.7,
/// Smart C-Bandit 14.0, C-GRAIL 5.3, Bandit 4.9; docs/performance.md).
/// Only the order the jobs start in depends on it, never what they write.
pub fn work_estimate(system: System) -> u32 {
    match system {
        System::CTransfer => 19,
        System::SmartCBandit => 14,
        System::CGrail => 5,
        System::Bandit => 5,
        System::Outside => 1,
    }
}

/// Whether a system's run holds much memory: C-Transfer keeps an expert
/// for each of its 1,536 goal-contexts (127 MB of peak resident memory for
/// 50,000 trials on the default world, against 9-13 MB for the others).
/// [`run_parallel`] runs at most half its threads' worth of them at a time
/// (at least one), so that a sweep's peak memory does not grow with its
/// order.
pub fn memory_heavy(system: System) -> bool {
    system == System::CTransfer
}

/// The order in which [`run_parallel`] prefers to start `jobs`: positions
/// into `jobs`, the largest [`work_estimate`] first, ties in job order.
/// Started longest first, a sweep does not end with one long job running
/// alone on one core while the others idle.
pub fn start_order(jobs: &[Job]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..jobs.len()).collect();
    order.sort_by_key(|&i| std::cmp::Reverse(work_estimate(jobs[i].system)));
    order
}

/// What the workers of [`run_parallel`] share: which jobs of the start
/// order are taken, and how many memory-heavy jobs are running.
struct Queue {
    taken: Vec<bool>,
    heavy_running: usize,
}

/// A running memory-heavy job's place in a [`Queue`], given back on drop.
struct Done<'a>(Option<(&'a std::sync::Mutex<Queue>, &'a std::sync::Condvar)>);

impl Drop for Done<'_> {
    fn drop(&mut self) {
        if let Some((queue, freed)) = self.0 {
            queue
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .heavy_running -= 1;
            freed.notify_all();
        }
    }
}

/// Run `work` on every job with `threads` worker threads (0 = all cores).
/// A free worker takes the first job of [`start_order`] not yet taken,
/// passing over a [`memory_heavy`] one while half the workers (at least
/// one) run such jobs; results come back in job order. Every job runs;
/// the first error in job order is returned after all have finished.
pub fn run_parallel<T, F>(jobs: &[Job], threads: usize, work: F) -> Result<Vec<T>>
where
    T: Send,
    F: Fn(&Job) -> Result<T> + Sync,
{
    use rayon::prelude::*;
    use std::sync::{Condvar, Mutex};
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Error::Invalid(format!("cannot start {threads} worker threads: {e}")))?;
    let order = start_order(jobs);
    let workers = pool.current_num_threads().min(jobs.len()).max(1);
    let heavy_limit = (workers / 2).max(1);
    let queue = Mutex::new(Queue {
        taken: vec![false; order.len()],
        heavy_running: 0,
    });
    let freed = Condvar::new();
    let lock = || queue.lock().unwrap_or_else(|e| e.into_inner());
    // The next job for a free worker, or None when every job is taken.
    let next = || -> Option<usize> {
        let mut q = lock();
        loop {
            let open = (0..order.len()).filter(|&k| !q.taken[k]);
            let mut any = false;
            let mut pick = None;
            for k in open {
                any = true;
                let heavy = memory_heavy(jobs[order[k]].system);
                if !heavy || q.heavy_running < heavy_limit {
                    pick = Some((k, heavy));
                    break;
                }
            }
            match pick {
                Some((k, heavy)) => {
                    q.taken[k] = true;
                    q.heavy_running += usize::from(heavy);
                    return Some(order[k]);
                }
                None if !any => return None,
                // Only heavy jobs are left and enough of them run: wait.
                None => q = freed.wait(q).unwrap_or_else(|e| e.into_inner()),
            }
        }
    };
    let slots: Vec<Mutex<Option<Result<T>>>> = jobs.iter().map(|_| Mutex::new(None)).collect();
    pool.install(|| {
        (0..workers).into_par_iter().for_each(|_| {
            while let Some(i) = next() {
                // Frees the job's heavy place even if `work` panics, so
                // that no worker waits for it forever.
                let _done = Done(memory_heavy(jobs[i].system).then_some((&queue, &freed)));
                let r = work(&jobs[i]);
                *slots[i].lock().unwrap_or_else(|e| e.into_inner()) = Some(r);
            }
        })
    });
    slots
        .into_iter()
        .map(|m| {
            m.into_inner()
                .unwrap_or_else(|e| e.into_inner())
                .expect("every job ran")
        })
        .collect()
}
