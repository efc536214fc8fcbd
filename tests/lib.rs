//! cgrail's one integration-test binary. Each module is one area.

mod agent;
mod util;
// `record`, `replay`, `diff`, `summarize` through the binary.
mod cli;
// The recording format through the library: cut and damaged files, resume.
mod record;
// Flipped bits and cuts in every region; replay, doctor, repair; a reader fuzz test.
mod damage;
// The seeded world: kinematics, touch, camera, solvability, `scene`.
mod world;
// `sweep`: byte-identical across thread counts and shards.
mod sweep;
// `sweep --sbatch` on a real one-node Slurm cluster (.ci/slurm-up).
mod slurm;
// `export`: CSV, JSON lines, Foxglove MCAP validated against its schemas.
mod export;
// Bytes that do not depend on CPU features.
mod determinism;
// Golden learning curves of the four systems (golden/).
mod golden;
// fixtures/: replayed by the test build and the release build; old formats refused.
mod fixtures;
// fixtures/vN/: every earlier format version read, with the answers its version gave.
mod archive;
// Foxglove's own MCAP reader (TypeScript) reads every file cgrail writes.
mod foxglove;
// `eval`: a scripted agent's blocked reach, threads, nothing changed, CLI.
mod eval;
// Every config field said one way, printed, and acted on.
mod config;
// `summarize` groups runs by system and settings.
mod summarize;
// `probe`: traces agree with World::step in every context; P1-P4 judged.
mod probe;
// `eval` on damaged files, forged checkpoints, hostile files.
mod readers;
// The step loop allocates nothing (a counting allocator).
mod alloc;
// Bounded counts, output policy, one CLI convention, progress.
mod conventions;
// `paper` and `claims`: the protocol in one command, the claims table, bad inputs.
mod paper;
// `--version` with the commit, completions and the manual page.
mod meta;
// `-` as an output name: standard output, or a refusal naming the flag.
mod stdout;
// The module graph of src/ has no cycle; the agent knows no simulator; short files.
mod modules;
// Every relative link in README.md and docs/ resolves; README.md stays short.
mod docs;
// An outside agent's recording (format 5): every command on it.
mod outside;
