//! `n` open-ended worlds stepped together: [`OpenWorlds`]
//! (`cgrail._cgrail.OpenWorlds`), under `cgrail/OpenEnded-v0`'s vector env
//! (`python/cgrail/open_ended.py`). The single world is [`crate::open`]'s.

use crate::image::{self, GoalImages, PACKED};
use crate::open::Driver;
use cgrail::open::{End, OpenEnded, Reset};
use cgrail::sim::{HEIGHT, Touch};
use numpy::ndarray::{Array1, Array2};
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

/// `n` open-ended worlds stepped in one call (GIL released, on `threads`
/// threads), under `cgrail/OpenEnded-v0`'s vector env
/// (`python/cgrail/open_ended.py`): world `i` is an [`OpenEnded`] of its own
/// seed.
///
/// - `step(commands, autoreset)`: with `autoreset` (next-step autoreset), a
///   world whose episode ended on the previous `step` starts its next
///   episode on this one (its context drawn from its stream, the task's goal
///   declared), its command ignored, its reward 0; without, stepping an
///   ended world is an error (the Python layer resets it: same-step
///   autoreset, or none).
/// - An episode ends on a touch or a time-out (terminated, or truncated with
///   `timeout_truncates`), or when `time_limit` (Gymnasium's
///   `max_episode_steps`) steps have passed (truncated).
/// - On `threads` > 1 the worlds are cut into runs of at least
///   [`crate::env::MIN_CHUNK`] (`crate::env::each_run`); a world's step
///   reads and writes only that world, so the arrays are the same bytes on
///   any number of threads.
#[pyclass(module = "cgrail._cgrail")]
pub struct OpenWorlds {
    config: cgrail::Config,
    task: OpenTask,
    slots: Vec<OpenSlot>,
    pool: Option<std::sync::Arc<rayon::ThreadPool>>,
    threads: usize,
    images: GoalImages,
}

/// What every world of an [`OpenWorlds`] shares.
#[derive(Clone, Copy, Debug)]
struct OpenTask {
    /// The goal an episode declares unless its reset gives one.
    goal: Option<u8>,
    change_map: bool,
    timeout_truncates: bool,
    time_limit: Option<u32>,
}

/// One world and whether its episode ended (as Gymnasium sees it).
struct OpenSlot {
    env: Option<Driver>,
    /// A recording asked for, to start at the world's next seed: path,
    /// system, force.
    pending: Option<(std::path::PathBuf, String, bool)>,
    ended: bool,
    /// The change map of the episode's last step, if it lit a sphere (the
    /// world's observation until its next reset, as a single env's last
    /// observation stays).
    change: Option<cgrail::percept::ChangeMap>,
}

/// What one step of one world gave, as the vector env reports it.
#[derive(Clone, Copy, Debug, Default)]
struct OpenOutcome {
    reward: f64,
    terminated: bool,
    truncated: bool,
    timeout: bool,
    arm: i64,
    sphere: i64,
    obstacle: i64,
}

impl OpenTask {
    /// One step of `slot`'s world (its change map kept in the slot).
    fn step(&self, slot: &mut OpenSlot, c: &cgrail::open::Commands) -> cgrail::Result<OpenOutcome> {
        let env = slot.env.as_mut().expect("checked seeded");
        let s = env.step(c)?;
        let mut o = OpenOutcome {
            reward: s.reward,
            arm: -1,
            sphere: -1,
            obstacle: -1,
            ..OpenOutcome::default()
        };
        match s.end {
            Some(End::Touch(a, Touch::Sphere(i))) => {
                (o.arm, o.sphere) = (a.index() as i64, i64::from(i))
            }
            Some(End::Touch(a, Touch::Obstacle(k))) => {
                (o.arm, o.obstacle) = (a.index() as i64, i64::from(k))
            }
            Some(End::Timeout) => o.timeout = true,
            None => {}
        }
        let cut = o.timeout && self.timeout_truncates;
        o.terminated = s.end.is_some() && !cut;
        o.truncated = cut || self.time_limit.is_some_and(|l| s.steps >= l);
        slot.ended = o.terminated || o.truncated;
        slot.change = s.change;
        Ok(o)
    }
}

/// The observations, rewards, flags and infos of a batch, filled without the GIL.
#[derive(Default)]
struct OpenBatch {
    n: usize,
    joints: Vec<f64>,
    lit: Vec<i8>,
    obstacles: Vec<i8>,
    /// Packed maps ([`crate::image`]), [`PACKED`] bytes per world.
    change: Option<Vec<u8>>,
    reward: Vec<f64>,
    terminated: Vec<bool>,
    truncated: Vec<bool>,
    context: Vec<i64>,
    steps: Vec<i64>,
    goal: Vec<i64>,
    arm: Vec<i64>,
    sphere: Vec<i64>,
    obstacle: Vec<i64>,
    digest: Vec<u64>,
}

impl OpenBatch {
    /// An empty batch with room for `n` worlds.
    fn new(n: usize, change_map: bool) -> Self {
        OpenBatch {
            n: 0,
            joints: Vec::with_capacity(n * 8),
            lit: Vec::with_capacity(n * 3),
            obstacles: Vec::with_capacity(n * 9),
            change: change_map.then(|| Vec::with_capacity(n * PACKED)),
            reward: Vec::with_capacity(n),
            terminated: Vec::with_capacity(n),
            truncated: Vec::with_capacity(n),
            context: Vec::with_capacity(n),
            steps: Vec::with_capacity(n),
            goal: Vec::with_capacity(n),
            arm: Vec::with_capacity(n),
            sphere: Vec::with_capacity(n),
            obstacle: Vec::with_capacity(n),
            digest: Vec::with_capacity(n),
        }
    }

    /// A world's observation and info, with its step's outcome and change map (if any).
    fn push(
        &mut self,
        env: &OpenEnded,
        o: Option<&OpenOutcome>,
        change: Option<&cgrail::percept::ChangeMap>,
    ) {
        let w = env.world();
        for a in cgrail::sim::Arm::ALL {
            self.joints.extend_from_slice(&w.joints(a));
        }
        self.lit.extend(w.lit().map(i8::from));
        let c = w.context();
        self.obstacles.extend((0..9).map(|k| ((c >> k) & 1) as i8));
        if let Some(ch) = self.change.as_mut() {
            let at = ch.len();
            ch.resize(at + PACKED, 0);
            if let Some(m) = change {
                image::pack_into(m, &mut ch[at..]);
            }
        }
        self.context.push(i64::from(c));
        self.steps.push(i64::from(env.steps()));
        self.goal.push(env.goal().map_or(-1, i64::from));
        self.digest.push(env.digest());
        let o = o.copied().unwrap_or(OpenOutcome {
            arm: -1,
            sphere: -1,
            obstacle: -1,
            ..OpenOutcome::default()
        });
        self.reward.push(o.reward);
        self.terminated.push(o.terminated);
        self.truncated.push(o.truncated);
        self.arm.push(o.arm);
        self.sphere.push(o.sphere);
        self.obstacle.push(o.obstacle);
        self.n += 1;
    }

    /// The batches of consecutive runs of worlds, as one.
    fn concat(mut parts: Vec<OpenBatch>) -> OpenBatch {
        if parts.len() == 1 {
            return parts.pop().expect("one part");
        }
        let total = parts.iter().map(|b| b.n).sum();
        let mut out = OpenBatch::new(total, parts[0].change.is_some());
        for b in parts {
            out.n += b.n;
            out.joints.extend(b.joints);
            out.lit.extend(b.lit);
            out.obstacles.extend(b.obstacles);
            if let (Some(o), Some(c)) = (out.change.as_mut(), b.change) {
                o.extend(c);
            }
            out.reward.extend(b.reward);
            out.terminated.extend(b.terminated);
            out.truncated.extend(b.truncated);
            out.context.extend(b.context);
            out.steps.extend(b.steps);
            out.goal.extend(b.goal);
            out.arm.extend(b.arm);
            out.sphere.extend(b.sphere);
            out.obstacle.extend(b.obstacle);
            out.digest.extend(b.digest);
        }
        out
    }

    /// `(joints (n, 2, 4), obstacles (n, 9), lit (n, 3), change (n, 60, 10)
    /// or None, reward, terminated, truncated, context, steps, goal, arm,
    /// sphere, obstacle, digest)` as numpy arrays.
    fn into_py(self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        use numpy::PyArray3;
        use numpy::ndarray::Array3;
        let n = self.n;
        let shape = |e: numpy::ndarray::ShapeError| PyRuntimeError::new_err(e.to_string());
        let joints = PyArray3::from_owned_array(
            py,
            Array3::from_shape_vec((n, 2, 4), self.joints).map_err(shape)?,
        );
        let obstacles = PyArray2::from_owned_array(
            py,
            Array2::from_shape_vec((n, 9), self.obstacles).map_err(shape)?,
        );
        let lit = PyArray2::from_owned_array(
            py,
            Array2::from_shape_vec((n, 3), self.lit).map_err(shape)?,
        );
        let change = match self.change {
            Some(v) => Some(PyArray3::from_owned_array(
                py,
                Array3::from_shape_vec((n, HEIGHT, image::ROW_BYTES), v).map_err(shape)?,
            )),
            None => None,
        };
        let v1 = |v: Vec<i64>| PyArray1::from_owned_array(py, Array1::from_vec(v)).into_any();
        // 14 fields: more than pyo3 turns a Rust tuple into.
        let items = [
            joints.into_any(),
            obstacles.into_any(),
            lit.into_any(),
            change.map_or_else(|| py.None().into_bound(py), Bound::into_any),
            PyArray1::from_owned_array(py, Array1::from_vec(self.reward)).into_any(),
            PyArray1::from_owned_array(py, Array1::from_vec(self.terminated)).into_any(),
            PyArray1::from_owned_array(py, Array1::from_vec(self.truncated)).into_any(),
            v1(self.context),
            v1(self.steps),
            v1(self.goal),
            v1(self.arm),
            v1(self.sphere),
            v1(self.obstacle),
            PyArray1::from_owned_array(py, Array1::from_vec(self.digest)).into_any(),
        ];
        Ok(pyo3::types::PyTuple::new(py, items)?.into_any().unbind())
    }
}

impl OpenWorlds {
    fn slot(&mut self, i: usize) -> PyResult<&mut OpenSlot> {
        let n = self.slots.len();
        self.slots
            .get_mut(i)
            .ok_or_else(|| PyValueError::new_err(format!("world {i}: there are {n}")))
    }

    fn env(&mut self, i: usize) -> PyResult<&mut Driver> {
        let slot = self.slot(i)?;
        if slot.pending.is_some() {
            return Err(PyRuntimeError::new_err(format!(
                "world {i}'s recording starts at trial 0 of a seed's run: reset(seed=...) first"
            )));
        }
        slot.env.as_mut().ok_or_else(|| {
            PyValueError::new_err(format!("world {i} is not seeded: call seed({i}, s) first"))
        })
    }

    fn recorder(&mut self, i: usize) -> PyResult<&mut cgrail::record::outside::Recorder> {
        match &mut self.slot(i)?.env {
            Some(Driver::Recording(r)) => Ok(r),
            _ => Err(PyRuntimeError::new_err(format!(
                "world {i} is not recording (RecordTrials starts it at a reset with a seed)"
            ))),
        }
    }

    /// Run `f` on each run of consecutive worlds (see [`crate::env::each_run`]), joined.
    fn each_run<F>(
        &mut self,
        acts: Option<&[cgrail::open::Commands]>,
        f: F,
    ) -> Result<OpenBatch, (usize, cgrail::Error)>
    where
        F: Fn(
                usize,
                &OpenTask,
                &mut [OpenSlot],
                Option<&[cgrail::open::Commands]>,
            ) -> Result<OpenBatch, (usize, cgrail::Error)>
            + Sync,
    {
        let task = &self.task;
        let parts = crate::env::each_run(
            self.pool.as_deref(),
            self.threads,
            &mut self.slots,
            acts,
            |first, run, acts| f(first, task, run, acts),
        )?;
        Ok(OpenBatch::concat(parts))
    }
}

/// World `i`'s error, for Python.
fn world_err((i, e): (usize, cgrail::Error)) -> PyErr {
    PyValueError::new_err(format!("world {i}: {e}"))
}

#[pymethods]
impl OpenWorlds {
    /// `n` worlds of the config; an episode declares `goal` unless its reset
    /// gives one; `change_map` adds the packed change maps to every batch;
    /// `time_limit` truncates an episode after that many steps.
    #[new]
    #[pyo3(signature = (n, config_file=None, config_json=None, goal=None, change_map=false,
                        timeout_truncates=false, threads=Some(1), time_limit=None))]
    #[allow(
        clippy::too_many_arguments,
        reason = "one parameter per argument of its Python signature (`#[pyo3(signature)]` above)"
    )]
    fn new(
        n: usize,
        config_file: Option<std::path::PathBuf>,
        config_json: Option<String>,
        goal: Option<&Bound<'_, PyAny>>,
        change_map: bool,
        timeout_truncates: bool,
        threads: Option<usize>,
        time_limit: Option<u32>,
    ) -> PyResult<Self> {
        if n == 0 {
            return Err(PyValueError::new_err("num_envs=0: give at least one world"));
        }
        if threads == Some(0) {
            return Err(PyValueError::new_err(
                "threads=0: give None (every core, for many worlds) or a positive number",
            ));
        }
        let config = crate::config(config_file, config_json).map_err(crate::py_err)?;
        let probe = OpenEnded::new(&config, 0).map_err(crate::py_err)?;
        let goal = goal
            .filter(|g| !g.is_none())
            .map(crate::env::parse_goal)
            .transpose()?;
        let threads = threads.unwrap_or_else(|| crate::env::auto_threads(n));
        Ok(OpenWorlds {
            task: OpenTask {
                goal,
                change_map,
                timeout_truncates,
                time_limit,
            },
            images: GoalImages::new(probe.world()),
            config,
            slots: (0..n)
                .map(|_| OpenSlot {
                    env: None,
                    pending: None,
                    ended: false,
                    change: None,
                })
                .collect(),
            pool: crate::env::pool(threads)?,
            threads,
        })
    }

    fn __len__(&self) -> usize {
        self.slots.len()
    }

    /// The threads that step the worlds.
    #[getter]
    fn threads(&self) -> usize {
        self.threads
    }

    /// Every sphere's change image, packed: uint8 (3, 60, 10) (`crate::image`).
    #[getter]
    fn goal_images<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray3<u8>> {
        self.images.packed(py)
    }

    /// The sphere (0, 1, 2) whose change image the packed map `packed`
    /// (600 bytes) is; a `ValueError` saying why when it is none's.
    fn goal_of_image(&self, packed: &[u8]) -> PyResult<u8> {
        crate::env::goal_of_image(&self.images, packed)
    }

    /// Start world `i` over with `seed`'s contexts stream; a recording
    /// asked for ([`OpenWorlds::record_to`]) starts here.
    fn seed(&mut self, i: usize, seed: u64) -> PyResult<()> {
        let config = self.config.clone();
        let slot = self.slot(i)?;
        if let Some(Driver::Recording(r)) = &slot.env {
            return Err(PyRuntimeError::new_err(format!(
                "world {i}: {} holds one seed's run: close the recording (env.close()) before a \
                 reset with another seed",
                r.path().display()
            )));
        }
        slot.env = Some(Driver::new(&config, seed, slot.pending.take()).map_err(crate::py_err)?);
        slot.ended = false;
        slot.change = None;
        Ok(())
    }

    /// Is world `i` seeded?
    fn seeded(&self, i: usize) -> bool {
        self.slots
            .get(i)
            .is_some_and(|s| s.env.is_some() && s.pending.is_none())
    }

    /// Record world `i`'s episodes from its next seed on to `path` as
    /// outside agent `system` (`cgrail.RecordTrials` of the vector env);
    /// checked now: the name, the config, that `path` does not exist
    /// (unless `force`).
    #[pyo3(signature = (i, path, system, force=false))]
    fn record_to(
        &mut self,
        i: usize,
        path: std::path::PathBuf,
        system: String,
        force: bool,
    ) -> PyResult<()> {
        crate::open::check_recording(&self.config, &path, &system, force)?;
        let slot = self.slot(i)?;
        if slot.pending.is_some() || matches!(slot.env, Some(Driver::Recording(_))) {
            return Err(PyRuntimeError::new_err(format!(
                "world {i} is recording already"
            )));
        }
        slot.pending = Some((path, system, force));
        Ok(())
    }

    /// The agent's own fields (bytes, at most 4096) for world `i`'s episode
    /// under way.
    fn set_fields(&mut self, i: usize, fields: &[u8]) -> PyResult<()> {
        self.recorder(i)?.set_fields(fields).map_err(crate::py_err)
    }

    /// Trials world `i`'s recording has written so far (0 when not recording).
    fn trials_recorded(&self, i: usize) -> u64 {
        match self.slots.get(i).and_then(|s| s.env.as_ref()) {
            Some(Driver::Recording(r)) => r.trials_written(),
            _ => 0,
        }
    }

    /// Close world `i`'s recording (the episode under way written); the
    /// trials written, None when it was not recording.
    fn finish_recording(&mut self, i: usize) -> PyResult<Option<u64>> {
        let slot = self.slot(i)?;
        slot.pending = None;
        match &mut slot.env {
            Some(d) => d.finish().map_err(crate::py_err),
            None => Ok(None),
        }
    }

    /// Close every world's recording at once (each episode under way
    /// written; the files' ends written by their writer threads side by
    /// side); the trials each wrote, None for a world not recording.
    fn finish_recordings(&mut self, py: Python<'_>) -> PyResult<Vec<Option<u64>>> {
        for slot in &mut self.slots {
            slot.pending = None;
        }
        py.detach(|| {
            let mut first_error = None;
            for slot in &mut self.slots {
                if let Some(Driver::Recording(r)) = &mut slot.env
                    && let Err(e) = r.begin_finish()
                {
                    first_error.get_or_insert(e);
                }
            }
            let mut written = Vec::with_capacity(self.slots.len());
            for slot in &mut self.slots {
                match slot.env.as_mut().map(Driver::finish) {
                    Some(Ok(n)) => written.push(n),
                    Some(Err(e)) => {
                        first_error.get_or_insert(e);
                        written.push(None);
                    }
                    None => written.push(None),
                }
            }
            match first_error {
                Some(e) => Err(e),
                None => Ok(written),
            }
        })
        .map_err(crate::py_err)
    }

    /// Steps after which an episode ends without a touch.
    #[getter]
    fn max_steps(&self) -> u32 {
        self.config.world.max_steps
    }

    /// Reset the worlds of `mask` (all by default), with per-world contexts
    /// and goals (-1: drawn / the task's); the batch of every world.
    #[pyo3(signature = (mask=None, contexts=None, goals=None))]
    fn reset(
        &mut self,
        py: Python<'_>,
        mask: Option<Vec<bool>>,
        contexts: Option<Vec<i64>>,
        goals: Option<Vec<i64>>,
    ) -> PyResult<Py<PyAny>> {
        let n = self.slots.len();
        for (name, len) in [
            ("mask", mask.as_ref().map(Vec::len)),
            ("contexts", contexts.as_ref().map(Vec::len)),
            ("goals", goals.as_ref().map(Vec::len)),
        ] {
            if len.is_some_and(|l| l != n) {
                return Err(PyValueError::new_err(format!(
                    "{name}: give {n} values, one per world"
                )));
            }
        }
        let default = self.task.goal;
        for i in 0..n {
            if !mask.as_ref().is_none_or(|m| m[i]) {
                continue;
            }
            let context = contexts.as_ref().and_then(|c| u16::try_from(c[i]).ok());
            let goal = match goals.as_ref().map_or(-1, |g| g[i]) {
                -1 => default,
                g => Some(u8::try_from(g).unwrap_or(u8::MAX)),
            };
            self.env(i)?
                .reset(Reset { context, goal })
                .map_err(|e| PyValueError::new_err(format!("world {i}: {e}")))?;
            self.slots[i].ended = false;
            self.slots[i].change = None;
        }
        if let Some(i) = self.slots.iter().position(|s| s.env.is_none()) {
            return Err(PyValueError::new_err(format!(
                "world {i} is not seeded: call seed({i}, s) first"
            )));
        }
        let b = py.detach(|| {
            self.each_run(None, |_, task, run, _| {
                let mut b = OpenBatch::new(run.len(), task.change_map);
                for slot in run.iter() {
                    let env = slot.env.as_ref().expect("checked seeded");
                    b.push(env.env(), None, slot.change.as_ref());
                }
                Ok(b)
            })
        });
        b.map_err(world_err)?.into_py(py)
    }

    /// One step of every world with commands float32 (n, 2, 4); with
    /// `autoreset`, next-step autoreset (see the class doc).
    #[pyo3(signature = (commands, autoreset=false))]
    fn step(
        &mut self,
        py: Python<'_>,
        commands: numpy::PyReadonlyArray3<'_, f32>,
        autoreset: bool,
    ) -> PyResult<Py<PyAny>> {
        let n = self.slots.len();
        let a = commands.as_array();
        if a.shape() != [n, 2, 4] {
            return Err(PyValueError::new_err(format!(
                "actions of shape {:?}: give ({n}, 2, 4), both arms' commands per world",
                a.shape()
            )));
        }
        for (i, s) in self.slots.iter().enumerate() {
            let what = match &s.env {
                None => "it was never reset",
                Some(_) if s.ended && autoreset => continue,
                Some(_) if s.ended => "its episode ended (terminated or truncated)",
                Some(e) if !e.env().running() => "it was never reset",
                Some(_) => continue,
            };
            return Err(PyRuntimeError::new_err(format!(
                "step() in world {i}: {what}; call reset() first"
            )));
        }
        let c: Vec<cgrail::open::Commands> = (0..n)
            .map(|i| std::array::from_fn(|r| std::array::from_fn(|j| f64::from(a[[i, r, j]]))))
            .collect();
        let b = py.detach(|| {
            self.each_run(Some(&c), |first, task, run, acts| {
                let mut b = OpenBatch::new(run.len(), task.change_map);
                let acts = acts.unwrap_or_default();
                for (k, (slot, c)) in run.iter_mut().zip(acts).enumerate() {
                    if slot.ended {
                        // autoreset: the step after an ended episode starts the next.
                        let env = slot.env.as_mut().expect("checked seeded");
                        env.reset(Reset {
                            context: None,
                            goal: task.goal,
                        })
                        .map_err(|e| (first + k, e))?;
                        slot.ended = false;
                        slot.change = None;
                        b.push(env.env(), None, None);
                        continue;
                    }
                    let o = task.step(slot, c).map_err(|e| (first + k, e))?;
                    let env = slot.env.as_ref().expect("checked seeded");
                    b.push(env.env(), Some(&o), slot.change.as_ref());
                }
                Ok(b)
            })
        });
        b.map_err(world_err)?.into_py(py)
    }
}
