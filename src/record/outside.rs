//! The record of an agent cgrail does not know (format version
//! [`OPEN_FORMAT_VERSION`](super::schema::OPEN_FORMAT_VERSION)): one
//! [`OpenTrial`] per episode of the open-ended experiment
//! ([`crate::open`]), and the ways in and back: [`Recorder`] (an agent in
//! Rust, or Python's `cgrail.RecordTrials`) writes them, [`resimulate`]
//! re-simulates one from its commands (for `cgrail replay`, `repair` and
//! `export`'s trajectories).
//!
//! An [`OpenTrial`] holds what the world needs to be re-simulated and what
//! the paper's metrics need: the context (and whether it was drawn from the
//! seed's stream or fixed by the agent), the declared goal, every step's
//! commands to the bit, how the episode ended, its reward, the chained
//! world-state digest before and after it, and an optional blob of the
//! agent's own fields (at most [`MAX_FIELDS_BYTES`]). An episode that is
//! reset before it ended (the agent gave up on it) is a trial whose `end` is
//! `None`: it counts as a failed attempt at its declared goal.

use std::io::{BufWriter, Seek, Write};
use std::path::{Path, PathBuf};

pub use super::open_trial::{
    CommandLog, MAX_FIELDS_BYTES, MAX_RECORDED_STEPS, OpenEnd, OpenTrial, check_agent_name,
    open_end,
};
use super::schema::{CheckpointPolicy, RecordingHeader};
use super::writer::RecordingWriter;
use crate::compare::first_difference;
use crate::config::Config;
use crate::error::{Error, Result};
use crate::experiment::{RunSpec, TraceStep};
use crate::open::{Commands, OpenEnded, Policy, Reset, Step};
use crate::sim::{Arm, N_SPHERES};

/// The header of a new recording of outside agent `agent` in the world of
/// `config`, contexts from `seed`.
pub fn header(agent: &str, config: &Config, seed: u64) -> Result<RecordingHeader> {
    check_agent_name(agent)?;
    if config.world.max_steps > MAX_RECORDED_STEPS {
        return Err(Error::Invalid(format!(
            "world.max_steps = {}: an outside agent's recording holds episodes of at most \
             {MAX_RECORDED_STEPS} steps",
            config.world.max_steps
        )));
    }
    let spec = RunSpec {
        system: crate::agent::System::Outside,
        seed,
        trials: 0,
        config: config.clone(),
    };
    let mut h = RecordingHeader::new(
        &spec,
        CheckpointPolicy {
            every: 0,
            budget_bytes: 0,
        },
    );
    h.format_version = crate::record::schema::OPEN_FORMAT_VERSION;
    h.agent = Some(agent.to_string());
    Ok(h)
}

/// How many finished trials may wait for a recorder's writer thread
/// before the agent's next reset waits for it (at most this many trials'
/// commands, 640 kB each at the longest, are in the queue).
pub const WRITE_QUEUE_TRIALS: usize = 4;

/// Where a recorder's trials are encoded, compressed and written.
enum Writing<W: Write + Seek> {
    /// On the agent's thread ([`Recorder::on`]). In a mutex only so that a
    /// recorder can be shared between threads (its compressors are `Send`,
    /// not `Sync`): every use is through `&mut self`, which needs no lock.
    Here(std::sync::Mutex<Option<Box<RecordingWriter<W>>>>),
    /// On a thread of the recorder's own ([`Recorder::create`]): the agent's
    /// next steps overlap the writing of the trials before them. The file's
    /// bytes are the same: one writer writes the same trials in order.
    Thread(Option<WriterThread<W>>),
}

/// A writer thread: the queue of trials to it, and the writer it returns
/// (or the error that stopped it).
struct WriterThread<W: Write + Seek> {
    /// `None` once closed: the thread then writes the summary and footer.
    queue: Option<std::sync::mpsc::SyncSender<OpenTrial>>,
    /// The trials written and the output, or what stopped the thread.
    thread: std::thread::JoinHandle<Result<(u64, W)>>,
}

impl<W: Write + Seek + Send + 'static> WriterThread<W> {
    fn start(w: RecordingWriter<W>) -> Result<Self> {
        let (queue, trials) = std::sync::mpsc::sync_channel::<OpenTrial>(WRITE_QUEUE_TRIALS);
        let thread = std::thread::Builder::new()
            .name("cgrail-record".into())
            .spawn(move || {
                let mut w = w;
                for t in trials {
                    w.write_open_trial(&t)?;
                }
                let n = w.trials_written();
                Ok((n, w.finish()?))
            })
            .map_err(|e| Error::Invalid(format!("cannot start the recording's writer: {e}")))?;
        Ok(WriterThread {
            queue: Some(queue),
            thread,
        })
    }
}

impl<W: Write + Seek> WriterThread<W> {
    /// Every trial queued written and the file closed: the trials written
    /// and the output, or what stopped the thread.
    fn join(mut self) -> Result<(u64, W)> {
        self.queue = None;
        self.thread
            .join()
            .unwrap_or_else(|_| Err(Error::Invalid("the recording's writer panicked".into())))
    }
}

/// Records an outside agent: drives an [`OpenEnded`] (use it as you would
/// the world itself) and writes every episode as one trial.
pub struct Recorder<W: Write + Seek = BufWriter<std::fs::File>> {
    env: OpenEnded,
    writer: Writing<W>,
    /// Trials recorded so far (written, or queued to the writer thread).
    written: u64,
    /// Has [`Recorder::finish`] closed the file?
    finished: bool,
    path: PathBuf,
    current: Option<OpenTrial>,
    /// The current episode's commands (its log is made when it is written).
    log: Vec<Commands>,
    fields: Vec<u8>,
    declared: [bool; N_SPHERES],
}

impl Recorder {
    /// Create `path` (refused when it exists, unless `force`) and record
    /// agent `agent` in the world of `config`, contexts from `seed`; the
    /// file is written by a thread of its own ([`Recorder::on_thread`])
    /// when this process may use more than one core.
    pub fn create(
        path: &Path,
        agent: &str,
        config: &Config,
        seed: u64,
        force: bool,
    ) -> Result<Self> {
        let h = header(agent, config, seed)?;
        let env = OpenEnded::new(config, seed)?;
        let file = if force {
            std::fs::File::create(path)
        } else {
            std::fs::File::create_new(path)
        };
        let file = file.map_err(|e| match e.kind() {
            std::io::ErrorKind::AlreadyExists => Error::Exists {
                path: path.to_path_buf(),
                cut: false,
            },
            _ => Error::io(path, e),
        })?;
        let w = BufWriter::new(file);
        // A writer thread helps only when it has a core of its own: on one
        // (as `taskset -c 0` or a one-CPU container allows) it would only
        // add switches between the two. The bytes are the same either way.
        if std::thread::available_parallelism().map_or(1, usize::from) > 1 {
            Recorder::on_thread(w, path, h, env)
        } else {
            Recorder::on(w, path, h, env)
        }
    }
}

impl<W: Write + Seek + Send + 'static> Recorder<W> {
    /// [`Recorder::on`], the trials written by a thread of the recorder's
    /// own (as [`Recorder::create`] does): the agent's next steps overlap
    /// the encoding and compressing of the trials before them, and the file
    /// is the same byte for byte. A write that fails there is the error of
    /// a later [`Recorder::reset`] or of [`Recorder::finish`].
    pub fn on_thread(w: W, path: &Path, h: RecordingHeader, env: OpenEnded) -> Result<Self> {
        let w = WriterThread::start(RecordingWriter::new(w, path, &h)?)?;
        Ok(Recorder::writing(Writing::Thread(Some(w)), path, env))
    }
}

impl<W: Write + Seek> Recorder<W> {
    /// Record on `w` (named `path` in errors) with header `h` (from
    /// [`header`]) in `env`, a fresh [`OpenEnded`] of the same config and seed.
    pub fn on(w: W, path: &Path, h: RecordingHeader, env: OpenEnded) -> Result<Self> {
        let w = Box::new(RecordingWriter::new(w, path, &h)?);
        Ok(Recorder::writing(
            Writing::Here(std::sync::Mutex::new(Some(w))),
            path,
            env,
        ))
    }

    /// A recorder of `env` whose trials go to `writer`, none yet.
    fn writing(writer: Writing<W>, path: &Path, env: OpenEnded) -> Self {
        Recorder {
            writer,
            written: 0,
            finished: false,
            env,
            path: path.to_path_buf(),
            current: None,
            log: Vec::new(),
            fields: Vec::new(),
            declared: [false; N_SPHERES],
        }
    }

    /// The world being recorded.
    pub fn env(&self) -> &OpenEnded {
        &self.env
    }

    /// Start the next episode (the one before, ended or not, is written).
    pub fn reset(&mut self, opts: Reset) -> Result<u16> {
        self.write_current()?;
        let (draws, start_digest) = (self.env.draws(), self.env.digest());
        let context = self.env.reset(opts)?;
        let first_declared = opts
            .goal
            .is_some_and(|g| !std::mem::replace(&mut self.declared[usize::from(g)], true));
        self.current = Some(OpenTrial {
            trial: self.env.episodes() - 1,
            context,
            draw: opts.context.is_none().then_some(draws),
            start_digest,
            goal: opts.goal,
            first_declared,
            end: None,
            steps: 0,
            reward: 0.0,
            commands: CommandLog::default(),
            digest: self.env.digest(),
            fields: Vec::new(),
        });
        Ok(context)
    }

    /// One step with both arms' commands in `[-1, 1]` ([`OpenEnded::step`]).
    pub fn step(&mut self, commands: &Commands) -> Result<Step> {
        let step = self.env.step(commands)?;
        let t = self
            .current
            .as_mut()
            .expect("OpenEnded::step succeeded, so an episode is running");
        self.log.push(*commands);
        t.reward = step.reward;
        t.end = step.end.map(open_end);
        Ok(step)
    }

    /// The agent's own fields for the current episode (replacing any set
    /// before); written with it.
    pub fn set_fields(&mut self, fields: &[u8]) -> Result<()> {
        if fields.len() > MAX_FIELDS_BYTES {
            return Err(Error::Invalid(format!(
                "{} bytes of the agent's own fields: a trial holds at most {MAX_FIELDS_BYTES}",
                fields.len()
            )));
        }
        if self.current.is_none() {
            return Err(Error::Invalid(
                "no episode to attach fields to: reset first".into(),
            ));
        }
        self.fields.clear();
        self.fields.extend_from_slice(fields);
        Ok(())
    }

    /// Trials recorded so far: written, or queued to the writer thread of
    /// a recorder from [`Recorder::create`] ([`Recorder::finish`] writes
    /// every one).
    pub fn trials_written(&self) -> u64 {
        self.written
    }

    fn write_current(&mut self) -> Result<()> {
        let Some(mut t) = self.current.take() else {
            return Ok(());
        };
        // The world is still where the episode left it.
        t.steps = self.env.steps();
        t.digest = self.env.digest();
        t.fields = std::mem::take(&mut self.fields);
        t.commands = CommandLog::of_slice(&self.log);
        self.log.clear();
        let finished = || {
            Error::Invalid(format!(
                "{}: the recording is finished",
                self.path.display()
            ))
        };
        match &mut self.writer {
            Writing::Here(w) => match w.get_mut().unwrap_or_else(|p| p.into_inner()).as_mut() {
                Some(w) => w.write_open_trial(&t)?,
                None => return Err(finished()),
            },
            Writing::Thread(slot) => {
                let Some(queue) = slot.as_ref().and_then(|th| th.queue.as_ref()) else {
                    return Err(finished());
                };
                if queue.send(t).is_err() {
                    // The thread stopped on an error: that is the answer.
                    let th = slot.take().expect("checked above");
                    self.finished = true;
                    return Err(th.join().err().unwrap_or_else(finished));
                }
            }
        }
        self.written += 1;
        Ok(())
    }

    /// Write the episode under way (ended or not) and close the file
    /// (summary and footer). Returns the trials written.
    pub fn finish(&mut self) -> Result<u64> {
        let pending = self.write_current();
        let done = match &mut self.writer {
            Writing::Here(w) => match w.get_mut().unwrap_or_else(|p| p.into_inner()).take() {
                Some(w) => {
                    let n = w.trials_written();
                    Some(w.finish().map(|out| (n, out)))
                }
                None => None,
            },
            Writing::Thread(slot) => slot.take().map(WriterThread::join),
        };
        let Some(done) = done else {
            return pending.map(|()| 0);
        };
        self.finished = true;
        let (n, mut out) = done?;
        pending?;
        out.flush().map_err(|e| Error::io(&self.path, e))?;
        Ok(n)
    }

    /// Start closing the file without waiting: the episode under way is
    /// written and, for a recorder from [`Recorder::create`], its writer
    /// thread writes the summary and footer while the caller goes on (to
    /// close other recorders: a vector env closes all its worlds' files at
    /// once). [`Recorder::finish`] then waits for it; no trial can be
    /// added in between.
    pub fn begin_finish(&mut self) -> Result<()> {
        let written = self.write_current();
        if let Writing::Thread(Some(th)) = &mut self.writer {
            th.queue = None;
        }
        written
    }

    /// Is the file still open for trials?
    pub fn is_open(&self) -> bool {
        !self.finished
    }

    /// The file being written.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

/// A recorder dropped unfinished (an exception, Ctrl-C in Python) finishes
/// its file, the episode under way written as it stands: the file is
/// closed and valid. Errors are lost here: call [`Recorder::finish`] to see them.
impl<W: Write + Seek> Drop for Recorder<W> {
    fn drop(&mut self) {
        if !self.finished {
            let _ = self.finish();
        }
    }
}

/// Run `episodes` episodes of `policy` and record them to `path` as
/// outside agent `agent` (see [`crate::open::run`]).
pub fn record(
    path: &Path,
    agent: &str,
    config: &Config,
    seed: u64,
    policy: &mut dyn Policy,
    episodes: u64,
) -> Result<u64> {
    let mut r = Recorder::create(path, agent, config, seed, true)?;
    for k in 0..episodes {
        let opts = policy.begin(k);
        r.reset(opts)?;
        loop {
            let commands = policy.act(r.env().world(), r.env().steps());
            let step = r.step(&commands)?;
            policy.observe(&step);
            if step.end.is_some() {
                break;
            }
        }
    }
    r.finish()
}

/// Which arm an [`OpenEnd`] names.
pub fn arm_of(end: &OpenEnd) -> Arm {
    Arm::ALL[usize::from(end.arm.min(1))]
}

/// Re-simulate `t` in `env` (a world of the recording's config and seed)
/// from its commands: the trial the world makes of them. `declared` (the
/// goals declared before it, `None` when that is not known) says whether it
/// is the first to declare its goal.
pub fn resimulate(
    env: &mut OpenEnded,
    t: &OpenTrial,
    declared: Option<&[bool; N_SPHERES]>,
) -> Result<OpenTrial> {
    resimulate_traced(env, t, declared, None)
}

/// [`resimulate`], pushing to `trace` both arms' joints after every step
/// (two entries a step, the left arm's first).
pub fn resimulate_traced(
    env: &mut OpenEnded,
    t: &OpenTrial,
    declared: Option<&[bool; N_SPHERES]>,
    mut trace: Option<&mut Vec<TraceStep>>,
) -> Result<OpenTrial> {
    env.seek(t.trial, t.draw.unwrap_or(env.draws()), t.start_digest);
    let context = env.reset(Reset {
        context: if t.draw.is_some() {
            None
        } else {
            Some(t.context)
        },
        goal: t.goal,
    })?;
    let mut out = OpenTrial {
        trial: t.trial,
        context,
        draw: t.draw,
        start_digest: t.start_digest,
        goal: t.goal,
        first_declared: match (t.goal, declared) {
            (None, _) => false,
            (Some(g), Some(d)) => !d[usize::from(g)],
            (Some(_), None) => t.first_declared,
        },
        end: None,
        steps: 0,
        reward: 0.0,
        commands: CommandLog::default(),
        digest: env.digest(),
        fields: t.fields.clone(),
    };
    let recorded = t.commands.to_vec();
    let mut taken = Vec::with_capacity(recorded.len());
    for c in &recorded {
        if out.end.is_some() {
            break;
        }
        let step = env.step(c)?;
        if let Some(trace) = trace.as_deref_mut() {
            let m = env.world().max_delta();
            for arm in Arm::ALL {
                let i = arm.index();
                trace.push(TraceStep {
                    arm: i as u8,
                    delta: std::array::from_fn(|j| c[i][j] * m[j]),
                    joints: env.world().joints(arm),
                });
            }
        }
        taken.push(*c);
        out.steps = step.steps;
        out.reward = step.reward;
        out.end = step.end.map(open_end);
        out.digest = env.digest();
    }
    out.commands = CommandLog::of(taken);
    if out.end.is_some() && out.commands.len() < t.commands.len() {
        // The world ended the episode before the recorded commands did:
        // keep them all, so the difference shows where the ends part.
        out.commands = t.commands.clone();
    }
    Ok(out)
}

/// Re-simulate the trials `wanted` (ascending) of the outside agent's
/// recording `rec` from its file, checking each against the recording, and
/// return their step traces (two entries a step: [`resimulate_traced`]).
pub fn retrace_open(
    rec: &crate::record::Recording,
    wanted: &[u64],
    progress: &mut dyn FnMut(u64, u64),
) -> Result<Vec<(u64, Vec<TraceStep>)>> {
    let path = &rec.path;
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let index = crate::record::read_index(path, &bytes)?;
    let mut env = OpenEnded::new(&index.header.spec.config, index.header.spec.seed)?;
    let mut out = Vec::new();
    for &t in wanted {
        let Some(i) = index.chunks.iter().position(|u| u.trials.contains(&t)) else {
            return Err(Error::Invalid(format!(
                "{}: trial {t} is not in the recording (it holds trials {})",
                path.display(),
                crate::record::reader::ranges_text(&rec.intact())
            )));
        };
        let trials = index.chunk_open_trials(&bytes, i)?;
        let Some(recorded) = trials.iter().find(|r| r.trial == t) else {
            return Err(Error::Invalid(format!(
                "{}: trial {t} is not in the recording",
                path.display()
            )));
        };
        let mut trace = Vec::new();
        let again = resimulate_traced(&mut env, recorded, None, Some(&mut trace))?;
        if first_difference(recorded, &again).is_some() {
            return Err(Error::Format {
                path: path.clone(),
                message: format!(
                    "re-simulating trial {t} from its commands does not give the recorded \
                     trial: `cgrail replay {}` shows where they part",
                    path.display()
                ),
            });
        }
        out.push((t, trace));
        progress(out.len() as u64, wanted.len() as u64);
    }
    Ok(out)
}
