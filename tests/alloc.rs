//! The step loop allocates nothing: a counting allocator (per thread, so
//! tests running beside this one do not count) shows that the allocations
//! of a trial do not grow with its number of steps.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use cgrail::agent::System as Sys;
use cgrail::experiment::{Experiment, RunSpec};

struct Counting;

thread_local! {
    static ALLOCS: Cell<u64> = const { Cell::new(0) };
}

// SAFETY: every call is forwarded to the system allocator unchanged.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCS.with(|c| c.set(c.get() + 1));
        // SAFETY: forwarded with the caller's layout.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from `System.alloc` with this layout.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCS.with(|c| c.set(c.get() + 1));
        // SAFETY: forwarded unchanged.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> u64 {
    ALLOCS.with(|c| c.get())
}

#[test]
fn allocations_per_trial_do_not_grow_with_its_steps() {
    for system in [Sys::CGrail, Sys::CTransfer] {
        let spec = RunSpec {
            system,
            seed: 2,
            trials: 1_000,
            config: Default::default(),
        };
        let mut exp = Experiment::new(&spec).unwrap();
        let mut per_trial = Vec::new();
        for _ in 0..spec.trials {
            let before = allocations();
            let rec = exp.step_trial();
            per_trial.push((rec.steps, allocations() - before));
        }
        let long: Vec<_> = per_trial.iter().filter(|(s, _)| *s >= 400).collect();
        let most = per_trial.iter().map(|(_, a)| *a).max().unwrap();
        // The test means something only if long trials happened.
        assert!(
            long.len() > 50,
            "{system}: only {} trials of 400+ steps",
            long.len()
        );
        eprintln!(
            "{system}: most allocations in a trial: {most}, long trials {}",
            long.len()
        );
        // A single allocation per step would give 400+ for those.
        assert!(
            most <= 64,
            "{system}: a trial made {most} allocations; per trial (steps, allocations): {:?}",
            per_trial
                .iter()
                .filter(|(_, a)| *a > 64)
                .take(10)
                .collect::<Vec<_>>()
        );
    }
}
