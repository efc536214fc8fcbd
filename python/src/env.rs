//! The world as a reinforcement-learning environment: [`Worlds`]
//! (`cgrail._cgrail.Worlds`), `n` copies of [`cgrail::sim::World`] stepped
//! together, under `cgrail/Reach-v0` (`python/cgrail/envs.py`: the
//! Gymnasium env is `Worlds` with `n = 1`, the native vector env `Worlds`
//! with `n = num_envs`).
//!
//! An episode is one trial of the experiment as the pursued goal's expert
//! lives it (Section IV-A, Appendix "Experts"): both arms at the start
//! posture, the spheres unlit, the context drawn as the experiment draws it;
//! then one [`World::step`] of the chosen arm per action until the sensor
//! touches a present object or `world.max_steps` steps have passed.
//!
//! - **Action**: 4 numbers in `[-1, 1]` (float32), joint `j` moving by
//!   `a_j * max_delta_j` radians, which [`World::step`] clamps to
//!   `±max_delta_j` (so beyond `±1` acts as `±1`; NaN acts as 0) and then
//!   to the joint limits. `a = 2 o - 1` for an expert's command `o` in
//!   `[0, 1]` (the agent's `to_delta`).
//! - **Reward** (`agent.reward_*` of the config, the Appendix by default):
//!   `reward_goal` (+1) for touching the pursued sphere, `reward_other_sphere`
//!   (0) another sphere, `reward_obstacle` (-1) an obstacle, all ending the
//!   episode (terminated); `reward_timeout` (-0.5) at the last step without
//!   a touch, reported as terminated (the paper's reading: the trial ends
//!   and the expert's critic does not bootstrap) or, with `timeout_truncates`,
//!   as truncated.
//! - **Contexts**: a fixed context, or with none a new one per episode from
//!   the contexts stream of a seed (`Stream::new(seed, StreamId::Contexts)`
//!   and `draw_context_as(world.context_draw)`, as [`cgrail::experiment`]
//!   draws them), so the contexts of the episodes after `reset(seed=s)` are
//!   those of the trials of `cgrail record --seed s`. A reset may fix its
//!   episode's context and goal (`reset(options=...)`); autoresets keep the
//!   task's.
//! - **Change map**: packed, uint8 (60, 10) per world ([`crate::image`]).
//!
//! # Design
//!
//! - One call steps every world with the GIL released and returns new numpy
//!   arrays; nothing a caller holds is written again.
//! - With `autoreset` (the vector env), a world whose episode ended is reset
//!   by the next `step`, whose action for it is ignored (Gymnasium's
//!   next-step autoreset, as `SyncVectorEnv` does): its observation is the
//!   new episode's first, its reward 0.
//! - Every world has its own contexts stream; vector env `i` after
//!   `reset(seed=s)` is seeded with `s + i`, as `SyncVectorEnv` seeds its
//!   envs, so it equals a single env reset with `seed=s + i`.
//! - On `threads` > 1 ([`Worlds::threads`]; one by default) the worlds are
//!   cut into runs of at least [`MIN_CHUNK`], the first stepped on the
//!   calling thread and the others on a pool's, and each run fills a batch
//!   of its own, joined in order. A world's step reads and writes only that
//!   world, so the arrays are the same bytes on any number of threads.
//! - A [`Worlds`] pickles (`__reduce__`, for subprocess vector envs) and
//!   copies: its state ([`State`], JSON) is the config's TOML, the task and,
//!   per world, the seed and position of its contexts stream, the context,
//!   both arms' joints, the lit spheres and the episode's step count.

use crate::image::{self, GoalImages, PACKED};
use cgrail::percept::ChangeMap;
use cgrail::rng::{Stream, StreamId, StreamState};
use cgrail::sim::{
    Arm, ContextDraw, Frame, HEIGHT, N_CONTEXTS, N_OBSTACLES, N_SPHERES, PixelClass, Touch, WIDTH,
    World, draw_context_as,
};
use numpy::ndarray::{Array1, Array2, Array3, Array4};
use numpy::{PyArray1, PyArray2, PyArray3, PyArray4, PyReadonlyArray2};
use pyo3::exceptions::{PyImportError, PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyTuple};
use serde::{Deserialize, Serialize};

/// The fewest worlds one thread steps at a time: below it handing a run to
/// a thread costs more than its steps (a step is about 0.2 µs).
pub const MIN_CHUNK: usize = 64;

/// Worlds per thread before `threads=None` uses another core: a call's
/// steps (about 200 µs for 1,024) then outweigh handing a run to a free
/// core. (Where no core is free, more threads only cost: docs/performance.md.)
pub const AUTO_CHUNK: usize = 1024;

/// The colours of `cgrail scene`'s camera picture (`src/sim/svg.rs`): arms
/// blue, spheres red (green when lit), obstacles brown, background grey.
const ARM_RGB: [u8; 3] = [0x1f, 0x5f, 0xbf];
const SPHERE_RGB: [u8; 3] = [0xd6, 0x27, 0x28];
const LIT_RGB: [u8; 3] = [0x2c, 0xa0, 0x2c];
const OBSTACLE_RGB: [u8; 3] = [0x8c, 0x6d, 0x31];
const BACKGROUND_RGB: [u8; 3] = [0xf2, 0xf2, 0xf2];

fn rgb(c: PixelClass) -> [u8; 3] {
    match c {
        PixelClass::Background => BACKGROUND_RGB,
        PixelClass::Arm => ARM_RGB,
        PixelClass::Sphere(_) => SPHERE_RGB,
        PixelClass::LitSphere(_) => LIT_RGB,
        PixelClass::Obstacle(_) => OBSTACLE_RGB,
    }
}

/// What every world of a [`Worlds`] shares.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct Task {
    arm: Arm,
    goal: u8,
    context: Option<u16>,
    draw: ContextDraw,
    max_steps: u32,
    max_delta: [f64; 4],
    reward_goal: f64,
    reward_other_sphere: f64,
    reward_obstacle: f64,
    reward_timeout: f64,
    timeout_truncates: bool,
    /// Gymnasium's `max_episode_steps` (the vector env's `TimeLimit`): the
    /// step that reaches it is truncated.
    time_limit: Option<u32>,
    change_map: bool,
}

/// One world and its episode.
#[derive(Clone, Debug)]
struct Slot {
    world: World,
    /// The contexts stream (None until seeded), and its seed.
    stream: Option<Stream>,
    seed: u64,
    /// Steps taken in this episode.
    steps: u32,
    /// The sphere this episode pursues (the task's, unless its reset declared another).
    goal: u8,
    /// Whether an episode is running (reset called and not ended).
    running: bool,
    /// Whether the episode ended (the next autoreset step resets).
    ended: bool,
    /// The change map of the episode's last step, if it lit a sphere (the
    /// world's observation until its next reset).
    change: Option<ChangeMap>,
}

/// What one step of one world gave.
#[derive(Clone, Copy, Debug, Default)]
struct Outcome {
    reward: f64,
    terminated: bool,
    truncated: bool,
    sphere: i8,
    obstacle: i8,
}

/// What one reset of one world may fix for its episode (else the task's).
#[derive(Clone, Copy, Debug, Default)]
struct EpisodeOptions {
    context: Option<u16>,
    goal: Option<u8>,
}

impl Task {
    fn reset(&self, slot: &mut Slot, opts: EpisodeOptions) -> Result<(), &'static str> {
        let context = match (opts.context.or(self.context), slot.stream.as_mut()) {
            (Some(c), _) => c,
            (None, Some(s)) => draw_context_as(self.draw, s),
            (None, None) => return Err("not seeded"),
        };
        slot.world.reset(context);
        slot.goal = opts.goal.unwrap_or(self.goal);
        slot.change = None;
        slot.steps = 0;
        slot.running = true;
        slot.ended = false;
        Ok(())
    }

    /// One step of `slot` with action `a` (the change map, if it lit a sphere, kept in the slot).
    fn step(&self, slot: &mut Slot, a: &[f32; 4]) -> Outcome {
        let delta: [f64; 4] = std::array::from_fn(|j| f64::from(a[j]) * self.max_delta[j]);
        let r = slot.world.step(self.arm, delta);
        slot.steps += 1;
        let mut o = Outcome {
            sphere: -1,
            obstacle: -1,
            ..Outcome::default()
        };
        match r.touch {
            Some(Touch::Sphere(i)) => {
                o.sphere = i as i8;
                o.terminated = true;
                o.reward = if i == slot.goal {
                    self.reward_goal
                } else {
                    self.reward_other_sphere
                };
            }
            Some(Touch::Obstacle(i)) => {
                o.obstacle = i as i8;
                o.terminated = true;
                o.reward = self.reward_obstacle;
            }
            None if slot.steps >= self.max_steps => {
                o.reward = self.reward_timeout;
                if self.timeout_truncates {
                    o.truncated = true;
                } else {
                    o.terminated = true;
                }
            }
            None => {}
        }
        if self.time_limit.is_some_and(|l| slot.steps >= l) {
            o.truncated = true;
        }
        if o.terminated || o.truncated {
            slot.running = false;
            slot.ended = true;
        }
        slot.change = r.change;
        o
    }
}

/// The observation, reward and info fields of a batch, filled without the GIL.
struct Batch {
    n: usize,
    joints: Vec<f64>,
    obstacles: Vec<i8>,
    /// Packed maps ([`image`]), [`PACKED`] bytes per world.
    change: Option<Vec<u8>>,
    reward: Vec<f64>,
    terminated: Vec<bool>,
    truncated: Vec<bool>,
    context: Vec<i64>,
    steps: Vec<i64>,
    goal: Vec<i64>,
    sphere: Vec<i64>,
    obstacle: Vec<i64>,
}

impl Batch {
    fn new(n: usize, change_map: bool) -> Self {
        Batch {
            n,
            joints: vec![0.0; n * 4],
            obstacles: vec![0; n * N_OBSTACLES],
            change: change_map.then(|| vec![0; n * PACKED]),
            reward: vec![0.0; n],
            terminated: vec![false; n],
            truncated: vec![false; n],
            context: vec![0; n],
            steps: vec![0; n],
            goal: vec![0; n],
            sphere: vec![-1; n],
            obstacle: vec![-1; n],
        }
    }

    /// The batches of consecutive runs of worlds, as one.
    fn concat(mut parts: Vec<Batch>) -> Batch {
        if parts.len() == 1 {
            return parts.pop().expect("one part");
        }
        let n = parts.iter().map(|b| b.n).sum();
        let change = parts[0].change.is_some();
        let mut out = Batch {
            n,
            joints: Vec::with_capacity(n * 4),
            obstacles: Vec::with_capacity(n * N_OBSTACLES),
            change: change.then(|| Vec::with_capacity(n * PACKED)),
            reward: Vec::with_capacity(n),
            terminated: Vec::with_capacity(n),
            truncated: Vec::with_capacity(n),
            context: Vec::with_capacity(n),
            steps: Vec::with_capacity(n),
            goal: Vec::with_capacity(n),
            sphere: Vec::with_capacity(n),
            obstacle: Vec::with_capacity(n),
        };
        for b in parts {
            out.joints.extend(b.joints);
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
            out.sphere.extend(b.sphere);
            out.obstacle.extend(b.obstacle);
        }
        out
    }

    /// Row `i`'s observation and info of `slot`, and outcome `o` of its step (if any).
    fn fill(&mut self, i: usize, task: &Task, slot: &Slot, o: Option<&Outcome>) {
        let q = slot.world.joints(task.arm);
        self.joints[4 * i..4 * i + 4].copy_from_slice(&q);
        let c = slot.world.context();
        for k in 0..N_OBSTACLES {
            self.obstacles[N_OBSTACLES * i + k] = ((c >> k) & 1) as i8;
        }
        self.context[i] = i64::from(c);
        self.steps[i] = i64::from(slot.steps);
        self.goal[i] = i64::from(slot.goal);
        if let Some(o) = o {
            self.reward[i] = o.reward;
            self.terminated[i] = o.terminated;
            self.truncated[i] = o.truncated;
            self.sphere[i] = i64::from(o.sphere);
            self.obstacle[i] = i64::from(o.obstacle);
        }
    }

    fn set_change(&mut self, i: usize, map: &ChangeMap) {
        if let Some(ch) = self.change.as_mut() {
            image::pack_into(map, &mut ch[PACKED * i..PACKED * (i + 1)]);
        }
    }

    /// `(joints, obstacles, change or None, reward, terminated, truncated,
    /// context, steps, goal, sphere, obstacle)` as numpy arrays.
    fn into_py(self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let n = self.n;
        let shape = |e: numpy::ndarray::ShapeError| PyRuntimeError::new_err(e.to_string());
        let joints = PyArray2::from_owned_array(
            py,
            Array2::from_shape_vec((n, 4), self.joints).map_err(shape)?,
        );
        let obstacles = PyArray2::from_owned_array(
            py,
            Array2::from_shape_vec((n, N_OBSTACLES), self.obstacles).map_err(shape)?,
        );
        let change = match self.change {
            Some(v) => Some(PyArray3::from_owned_array(
                py,
                Array3::from_shape_vec((n, HEIGHT, image::ROW_BYTES), v).map_err(shape)?,
            )),
            None => None,
        };
        let out = (
            joints,
            obstacles,
            change,
            PyArray1::from_owned_array(py, Array1::from_vec(self.reward)),
            PyArray1::from_owned_array(py, Array1::from_vec(self.terminated)),
            PyArray1::from_owned_array(py, Array1::from_vec(self.truncated)),
            PyArray1::from_owned_array(py, Array1::from_vec(self.context)),
            PyArray1::from_owned_array(py, Array1::from_vec(self.steps)),
            PyArray1::from_owned_array(py, Array1::from_vec(self.goal)),
            PyArray1::from_owned_array(py, Array1::from_vec(self.sphere)),
            PyArray1::from_owned_array(py, Array1::from_vec(self.obstacle)),
        );
        Ok(out.into_pyobject(py)?.into_any().unbind())
    }
}

/// `n` worlds of one reaching task (`cgrail/Reach-v0`), stepped together.
///
/// Python builds it through `cgrail.envs`; every method returns numpy
/// arrays with one row per world: `(joints (n, 4) float64, obstacles (n, 9)
/// int8, change (n, 60, 10) uint8 (the packed map of [`image`]) or None,
/// reward (n,) float64, terminated (n,) bool, truncated (n,) bool, context,
/// steps, goal, sphere, obstacle (n,) int64)`; `sphere` and `obstacle` are
/// the touched object's index, -1 for none.
#[pyclass(module = "cgrail._cgrail")]
pub struct Worlds {
    task: Task,
    slots: Vec<Slot>,
    /// The config the worlds were built from, as TOML (for pickling).
    config: String,
    /// The threads that step the worlds (None: one).
    pool: Option<std::sync::Arc<rayon::ThreadPool>>,
    threads: usize,
    images: GoalImages,
}

/// One world's state in [`State`].
#[derive(Serialize, Deserialize)]
struct SlotState {
    seed: Option<u64>,
    stream: Option<StreamState>,
    context: u16,
    joints: [[f64; 4]; 2],
    lit: [bool; N_SPHERES],
    steps: u32,
    goal: u8,
    running: bool,
    ended: bool,
    change: Option<ChangeMap>,
}

/// What [`Worlds::get_state`] saves: everything that decides what comes next.
#[derive(Serialize, Deserialize)]
struct State {
    config: String,
    task: Task,
    slots: Vec<SlotState>,
}

/// The thread pool for `threads` (None for one thread): `threads - 1`
/// workers, the calling thread being the other.
pub(crate) fn pool(threads: usize) -> PyResult<Option<std::sync::Arc<rayon::ThreadPool>>> {
    if threads <= 1 {
        return Ok(None);
    }
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads - 1)
        .build()
        .map(|p| Some(std::sync::Arc::new(p)))
        .map_err(|e| PyRuntimeError::new_err(format!("cannot start {threads} threads: {e}")))
}

/// The threads to use when `threads=None`: a core per [`AUTO_CHUNK`] worlds,
/// at most every core.
pub(crate) fn auto_threads(n: usize) -> usize {
    let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
    cores.min(n / AUTO_CHUNK).max(1)
}

fn parse_arm(arm: &str) -> PyResult<Arm> {
    match arm {
        "left" => Ok(Arm::Left),
        "right" => Ok(Arm::Right),
        _ => Err(PyValueError::new_err(format!(
            "arm={arm:?}: give \"left\" or \"right\""
        ))),
    }
}

pub(crate) fn parse_goal(goal: &Bound<'_, PyAny>) -> PyResult<u8> {
    if let Ok(s) = goal.extract::<String>() {
        return match s.as_str() {
            "left" => Ok(0),
            "centre" | "center" => Ok(1),
            "right" => Ok(2),
            _ => Err(PyValueError::new_err(format!(
                "goal={s:?}: give \"left\", \"centre\" or \"right\" (or the sphere's index 0, 1, 2)"
            ))),
        };
    }
    match goal.extract::<i64>() {
        Ok(i) if (0..N_SPHERES as i64).contains(&i) => Ok(i as u8),
        Ok(i) => Err(PyValueError::new_err(format!(
            "goal={i}: give \"left\", \"centre\" or \"right\" (or the sphere's index 0, 1, 2)"
        ))),
        Err(_) => Err(PyTypeError::new_err(format!(
            "goal={}: give \"left\", \"centre\" or \"right\"",
            goal.repr()?
        ))),
    }
}

fn parse_context(context: Option<&Bound<'_, PyAny>>) -> PyResult<Option<u16>> {
    let Some(c) = context.filter(|c| !c.is_none()) else {
        return Ok(None);
    };
    let max = N_CONTEXTS - 1;
    if let Ok(s) = c.extract::<String>() {
        return cgrail::sim::parse_context(&s)
            .map(Some)
            .map_err(|e| PyValueError::new_err(format!("context={s:?}: {e}")));
    }
    match c.extract::<i64>() {
        Ok(i) if (0..=max as i64).contains(&i) => Ok(Some(i as u16)),
        Ok(i) => Err(PyValueError::new_err(format!(
            "context={i}: give None (a new context every episode) or 0..={max} (bit i = obstacle i present)"
        ))),
        Err(_) => Err(PyTypeError::new_err(format!(
            "context={}: give None, an int in 0..={max} or a string such as \"0b000000111\"",
            c.repr()?
        ))),
    }
}

/// Run `f` on each run of consecutive `slots` (its first index, its slots,
/// their actions): with a `pool`, in runs of at least [`MIN_CHUNK`] over
/// `threads` threads, the first run on the calling thread and the others on
/// the pool's; the runs' results in order (one without a pool).
pub(crate) fn each_run<S, A, B, E, F>(
    pool: Option<&rayon::ThreadPool>,
    threads: usize,
    slots: &mut [S],
    acts: Option<&[A]>,
    f: F,
) -> Result<Vec<B>, E>
where
    S: Send,
    A: Sync,
    B: Send,
    E: Send,
    F: Fn(usize, &mut [S], Option<&[A]>) -> Result<B, E> + Sync,
{
    let n = slots.len();
    let Some(pool) = pool else {
        return Ok(vec![f(0, slots, acts)?]);
    };
    let chunk = n.div_ceil(threads).max(MIN_CHUNK);
    let mut parts: Vec<Option<Result<B, E>>> = Vec::new();
    parts.resize_with(n.div_ceil(chunk), || None);
    let f = &f;
    pool.in_place_scope(|s| {
        let mut runs = slots.chunks_mut(chunk).zip(parts.iter_mut()).enumerate();
        let mine = runs.next();
        for (k, (run, out)) in runs {
            let first = k * chunk;
            let a = acts.map(|a| &a[first..first + run.len()]);
            s.spawn(move |_| *out = Some(f(first, run, a)));
        }
        if let Some((_, (run, out))) = mine {
            *out = Some(f(0, run, acts.map(|a| &a[..run.len()])));
        }
    });
    parts
        .into_iter()
        .map(|p| p.expect("every run was stepped"))
        .collect()
}

impl Worlds {
    /// Run `f` on each run of consecutive worlds (its first index, its
    /// slots, their actions): the first run on the calling thread, the
    /// others on the pool's, and join the batches in order.
    fn each_run<F>(&mut self, acts: Option<&[[f32; 4]]>, f: F) -> Result<Batch, usize>
    where
        F: Fn(usize, &Task, &mut [Slot], Option<&[[f32; 4]]>) -> Result<Batch, usize> + Sync,
    {
        let task = &self.task;
        let parts = each_run(
            self.pool.as_deref(),
            self.threads,
            &mut self.slots,
            acts,
            |first, run, acts| f(first, task, run, acts),
        )?;
        Ok(Batch::concat(parts))
    }

    fn check_index(&self, i: usize) -> PyResult<()> {
        if i >= self.slots.len() {
            return Err(PyValueError::new_err(format!(
                "world {i} of {}: no such world",
                self.slots.len()
            )));
        }
        Ok(())
    }

    /// The actions as `n` rows of 4 float32.
    fn actions(&self, actions: &Bound<'_, PyAny>) -> PyResult<Vec<[f32; 4]>> {
        let n = self.slots.len();
        let bad = |shape: String| {
            PyValueError::new_err(format!(
                "actions of shape {shape}: give one action of 4 numbers in [-1, 1] per world, shape ({n}, 4)"
            ))
        };
        let arr: PyReadonlyArray2<'_, f32> = match actions.extract() {
            Ok(a) => a,
            Err(_) => {
                let np = actions.py().import("numpy")?;
                let a = np
                    .call_method1("asarray", (actions, np.getattr("float32")?))
                    .map_err(|e| {
                        PyTypeError::new_err(format!(
                            "actions: not an array of numbers ({e}); give shape ({n}, 4), float32"
                        ))
                    })?;
                match a.extract() {
                    Ok(a) => a,
                    Err(_) => return Err(bad(a.getattr("shape")?.repr()?.to_string())),
                }
            }
        };
        let view = arr.as_array();
        if view.shape() != [n, 4] {
            return Err(bad(format!("{:?}", view.shape())));
        }
        Ok(view
            .rows()
            .into_iter()
            .map(|r| [r[0], r[1], r[2], r[3]])
            .collect())
    }
}

#[pymethods]
impl Worlds {
    /// `n` worlds of the task: reach sphere `goal` with `arm`, in `context`
    /// (None: a new one every episode from the seeded stream), with the
    /// world and rewards of the config (a TOML file or a JSON text of its tables).
    #[new]
    #[pyo3(signature = (n, goal=None, arm="left", context=None, config_file=None,
                        config_json=None, change_map=false, timeout_truncates=false,
                        threads=Some(1), time_limit=None, config_toml=None))]
    #[allow(
        clippy::too_many_arguments,
        reason = "one parameter per argument of its Python signature (`#[pyo3(signature)]` above)"
    )]
    fn new(
        py: Python<'_>,
        n: usize,
        goal: Option<&Bound<'_, PyAny>>,
        arm: &str,
        context: Option<&Bound<'_, PyAny>>,
        config_file: Option<std::path::PathBuf>,
        config_json: Option<String>,
        change_map: bool,
        timeout_truncates: bool,
        threads: Option<usize>,
        time_limit: Option<u32>,
        config_toml: Option<String>,
    ) -> PyResult<Self> {
        // Every method returns numpy arrays: without numpy, say so here
        // rather than fail (rust-numpy panics) at the first one.
        if py.import("numpy").is_err() {
            return Err(PyImportError::new_err(
                "cgrail's environments need numpy: pip install numpy (or pip install \"cgrail[gym]\")",
            ));
        }
        if n == 0 {
            return Err(PyValueError::new_err(
                "num_envs=0: give at least one environment",
            ));
        }
        if threads == Some(0) {
            return Err(PyValueError::new_err(
                "threads=0: give None (every core, for many worlds) or a positive number",
            ));
        }
        let goal = match goal {
            Some(g) => parse_goal(g)?,
            None => 0,
        };
        let arm = parse_arm(arm)?;
        let context = parse_context(context)?;
        let cfg = match config_toml {
            Some(text) => cgrail::Config::from_toml_str(&text, std::path::Path::new("config")),
            None => crate::config(config_file, config_json),
        }
        .map_err(crate::py_err)?;
        let world = World::new(&cfg.world).map_err(crate::py_err)?;
        let a = &cfg.agent;
        let task = Task {
            arm,
            goal,
            context,
            draw: cfg.world.context_draw,
            max_steps: cfg.world.max_steps,
            max_delta: world.max_delta(),
            reward_goal: a.reward_goal,
            reward_other_sphere: a.reward_other_sphere,
            reward_obstacle: a.reward_obstacle,
            reward_timeout: a.reward_timeout,
            timeout_truncates,
            time_limit,
            change_map,
        };
        let images = GoalImages::new(&world);
        let slot = Slot {
            world,
            stream: None,
            seed: 0,
            steps: 0,
            goal,
            running: false,
            ended: false,
            change: None,
        };
        let threads = threads.unwrap_or_else(|| auto_threads(n));
        Ok(Worlds {
            task,
            slots: vec![slot; n],
            config: cfg.to_toml(),
            pool: pool(threads)?,
            threads,
            images,
        })
    }

    /// The threads that step the worlds.
    #[getter]
    fn threads(&self) -> usize {
        self.threads
    }

    /// Everything that decides what comes next, as bytes (JSON):
    /// `set_state` of them continues bit for bit.
    fn get_state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyBytes>> {
        let slots = self
            .slots
            .iter()
            .map(|s| SlotState {
                seed: s.stream.as_ref().map(|_| s.seed),
                stream: s.stream.as_ref().map(Stream::state),
                context: s.world.context(),
                joints: [s.world.joints(Arm::Left), s.world.joints(Arm::Right)],
                lit: s.world.lit(),
                steps: s.steps,
                goal: s.goal,
                running: s.running,
                ended: s.ended,
                change: s.change.clone(),
            })
            .collect();
        let state = State {
            config: self.config.clone(),
            task: self.task.clone(),
            slots,
        };
        let bytes = serde_json::to_vec(&state)
            .map_err(|e| PyRuntimeError::new_err(format!("cannot save the worlds: {e}")))?;
        Ok(PyBytes::new(py, &bytes))
    }

    /// Restore what `get_state` saved (of worlds of the same config and count).
    fn set_state(&mut self, state: &[u8]) -> PyResult<()> {
        let bad = |m: String| {
            PyValueError::new_err(format!("state: {m}; give what get_state() returned"))
        };
        let state: State = serde_json::from_slice(state).map_err(|e| bad(e.to_string()))?;
        if state.config != self.config || state.slots.len() != self.slots.len() {
            return Err(bad(format!(
                "it is of {} worlds of another config, these are {} worlds",
                state.slots.len(),
                self.slots.len()
            )));
        }
        if state.task != self.task {
            return Err(bad(
                "it is of another task (goal, arm, context, change map or time limit)".into(),
            ));
        }
        for (slot, s) in self.slots.iter_mut().zip(state.slots) {
            slot.world.reset(s.context);
            slot.world.set_joints(Arm::Left, s.joints[0]);
            slot.world.set_joints(Arm::Right, s.joints[1]);
            slot.world.set_lit(s.lit);
            slot.seed = s.seed.unwrap_or(0);
            slot.stream = match (s.seed, s.stream) {
                (Some(seed), Some(st)) => Some(Stream::restore(seed, StreamId::Contexts, st)),
                _ => None,
            };
            slot.steps = s.steps;
            slot.goal = s.goal;
            slot.running = s.running;
            slot.ended = s.ended;
            slot.change = s.change;
        }
        Ok(())
    }

    /// Pickling: a new `Worlds` of the same config, then [`Worlds::set_state`].
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
        let py = slf.py();
        let me = slf.borrow();
        let t = &me.task;
        let arm = match t.arm {
            Arm::Left => "left",
            Arm::Right => "right",
        };
        let args = (
            me.slots.len(),
            t.goal,
            arm,
            t.context,
            None::<String>,
            None::<String>,
            t.change_map,
            t.timeout_truncates,
            me.threads,
            t.time_limit,
            me.config.clone(),
        );
        let state = me.get_state(py)?;
        PyTuple::new(
            py,
            [
                slf.get_type().into_any(),
                args.into_pyobject(py)?.into_any(),
                state.into_any(),
            ],
        )
    }

    /// Pickling's second half: [`Worlds::set_state`].
    fn __setstate__(&mut self, state: &[u8]) -> PyResult<()> {
        self.set_state(state)
    }

    /// `copy.copy` and `copy.deepcopy`: an independent copy.
    fn __copy__(&self) -> Self {
        Worlds {
            task: self.task.clone(),
            slots: self.slots.clone(),
            config: self.config.clone(),
            pool: self.pool.clone(),
            threads: self.threads,
            images: self.images.clone(),
        }
    }

    fn __deepcopy__(&self, _memo: &Bound<'_, PyAny>) -> Self {
        self.__copy__()
    }

    /// The number of worlds.
    fn __len__(&self) -> usize {
        self.slots.len()
    }

    /// Steps after which an episode ends without a touch (`world.max_steps`).
    #[getter]
    fn max_steps(&self) -> u32 {
        self.task.max_steps
    }

    /// The largest step of each joint, radians (`world.max_delta_deg` times
    /// `world.joint_delta_scale`): what an action of 1 moves.
    #[getter]
    fn max_delta(&self) -> [f64; 4] {
        self.task.max_delta
    }

    /// The joint limits, radians: `(low, high)` lists of 4.
    #[getter]
    fn joint_limits(&self) -> ([f64; 4], [f64; 4]) {
        let l = self.slots[0].world.joint_limits();
        (l.map(|x| x.0), l.map(|x| x.1))
    }

    /// The fixed context, or None (drawn per episode).
    #[getter]
    fn context(&self) -> Option<u16> {
        self.task.context
    }

    /// The goal sphere's index (0 left, 1 centre, 2 right).
    #[getter]
    fn goal(&self) -> u8 {
        self.task.goal
    }

    /// Every sphere's change image, packed: uint8 (3, 60, 10) (`crate::image`).
    #[getter]
    fn goal_images<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray3<u8>> {
        self.images.packed(py)
    }

    /// The sphere (0, 1, 2) whose change image the packed map `packed`
    /// (600 bytes) is; a `ValueError` saying why when it is none's.
    fn goal_of_image(&self, packed: &[u8]) -> PyResult<u8> {
        goal_of_image(&self.images, packed)
    }

    /// Whether world `i` has a contexts stream.
    fn seeded(&self, i: usize) -> PyResult<bool> {
        self.check_index(i)?;
        Ok(self.slots[i].stream.is_some())
    }

    /// Seed world `i`'s contexts stream with `seed` (the experiment's
    /// contexts stream of that seed).
    fn seed(&mut self, i: usize, seed: u64) -> PyResult<()> {
        self.check_index(i)?;
        self.slots[i].stream = Some(Stream::new(seed, StreamId::Contexts));
        self.slots[i].seed = seed;
        Ok(())
    }

    /// Start a new episode in every world where `mask` (default: all) is
    /// true, in world `i`'s `contexts[i]` and pursuing `goals[i]` where
    /// given (-1: the task's); the batch holds every world's current
    /// observation.
    #[pyo3(signature = (mask=None, contexts=None, goals=None))]
    fn reset(
        &mut self,
        py: Python<'_>,
        mask: Option<Vec<bool>>,
        contexts: Option<Vec<i64>>,
        goals: Option<Vec<i64>>,
    ) -> PyResult<Py<PyAny>> {
        let n = self.slots.len();
        if let Some(m) = &mask
            && m.len() != n
        {
            return Err(PyValueError::new_err(format!(
                "reset_mask of {} values for {n} environments: give one bool per environment",
                m.len()
            )));
        }
        let opts = episode_options(n, contexts, goals)?;
        let batch = py.detach(|| {
            self.each_run(None, |first, task, run, _| {
                let mut b = Batch::new(run.len(), task.change_map);
                for (k, slot) in run.iter_mut().enumerate() {
                    let i = first + k;
                    if mask.as_ref().is_none_or(|m| m[i]) {
                        task.reset(slot, opts[i]).map_err(|_| i)?;
                    }
                    b.fill(k, task, slot, None);
                    if let Some(m) = &slot.change {
                        b.set_change(k, m);
                    }
                }
                Ok(b)
            })
        });
        let batch = batch.map_err(no_stream)?;
        batch.into_py(py)
    }

    /// One step of every world. A world never reset is an error, and so is
    /// one whose episode ended, unless `autoreset`: then it is reset
    /// instead (its action ignored, reward 0).
    #[pyo3(signature = (actions, autoreset=false))]
    fn step(
        &mut self,
        py: Python<'_>,
        actions: &Bound<'_, PyAny>,
        autoreset: bool,
    ) -> PyResult<Py<PyAny>> {
        let acts = self.actions(actions)?;
        // Not running, and not an ended episode that autoreset restarts.
        let stuck = |s: &Slot| !(s.running || autoreset && s.ended);
        if let Some(i) = self.slots.iter().position(stuck) {
            let what = if self.slots[i].ended {
                "its episode ended (terminated or truncated)"
            } else {
                "it was never reset"
            };
            return Err(PyRuntimeError::new_err(format!(
                "step() in world {i}: {what}; call reset() first"
            )));
        }
        let batch = py.detach(|| {
            self.each_run(Some(&acts), |first, task, run, acts| {
                let mut b = Batch::new(run.len(), task.change_map);
                let acts = acts.unwrap_or_default();
                for (k, (slot, a)) in run.iter_mut().zip(acts).enumerate() {
                    if !slot.running {
                        // autoreset: the next step after an ended episode resets it.
                        task.reset(slot, EpisodeOptions::default())
                            .map_err(|_| first + k)?;
                        b.fill(k, task, slot, None);
                        continue;
                    }
                    let o = task.step(slot, a);
                    b.fill(k, task, slot, Some(&o));
                    if let Some(m) = &slot.change {
                        b.set_change(k, m);
                    }
                }
                Ok(b)
            })
        });
        let batch = batch.map_err(no_stream)?;
        batch.into_py(py)
    }

    /// The camera image of world `i`: uint8 (60, 80, 3), RGB, row 0 at the top.
    fn render<'py>(&self, py: Python<'py>, i: usize) -> PyResult<Bound<'py, PyArray3<u8>>> {
        self.check_index(i)?;
        let mut img = Array3::<u8>::zeros((HEIGHT, WIDTH, 3));
        let mut frame = Frame::new();
        self.slots[i].world.render(&mut frame);
        for y in 0..HEIGHT {
            for x in 0..WIDTH {
                let c = rgb(frame.get(x, y));
                for (k, v) in c.into_iter().enumerate() {
                    img[(y, x, k)] = v;
                }
            }
        }
        Ok(PyArray3::from_owned_array(py, img))
    }

    /// The camera images of every world: uint8 (n, 60, 80, 3).
    fn render_all<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray4<u8>> {
        let n = self.slots.len();
        let mut img = Array4::<u8>::zeros((n, HEIGHT, WIDTH, 3));
        let mut frame = Frame::new();
        for (i, s) in self.slots.iter().enumerate() {
            s.world.render(&mut frame);
            for y in 0..HEIGHT {
                for x in 0..WIDTH {
                    for (k, v) in rgb(frame.get(x, y)).into_iter().enumerate() {
                        img[(i, y, x, k)] = v;
                    }
                }
            }
        }
        PyArray4::from_owned_array(py, img)
    }
}

/// [`GoalImages::goal_of`] of Python's packed bytes.
pub(crate) fn goal_of_image(images: &GoalImages, packed: &[u8]) -> PyResult<u8> {
    if packed.len() != PACKED {
        return Err(PyValueError::new_err(format!(
            "a packed change image is {PACKED} bytes, not {}",
            packed.len()
        )));
    }
    images
        .goal_of(packed)
        .map_err(|e| PyValueError::new_err(format!("options[\"goal\"]: {e}")))
}

/// Per world, the context and goal its reset fixes (`-1`: none; the
/// Python layer has checked the ranges).
fn episode_options(
    n: usize,
    contexts: Option<Vec<i64>>,
    goals: Option<Vec<i64>>,
) -> PyResult<Vec<EpisodeOptions>> {
    for (name, len) in [
        ("contexts", contexts.as_ref().map(Vec::len)),
        ("goals", goals.as_ref().map(Vec::len)),
    ] {
        if len.is_some_and(|l| l != n) {
            return Err(PyValueError::new_err(format!(
                "{name}: give {n} values, one per world"
            )));
        }
    }
    let max = N_CONTEXTS as i64 - 1;
    (0..n)
        .map(|i| {
            let context = match contexts.as_ref().map_or(-1, |c| c[i]) {
                -1 => None,
                c @ 0.. if c <= max => Some(c as u16),
                c => {
                    return Err(PyValueError::new_err(format!(
                        "context {c} of world {i}: contexts are 0..={max}"
                    )));
                }
            };
            let goal = match goals.as_ref().map_or(-1, |g| g[i]) {
                -1 => None,
                g @ 0.. if g < N_SPHERES as i64 => Some(g as u8),
                g => {
                    return Err(PyValueError::new_err(format!(
                        "goal {g} of world {i}: the goals are 0 (left), 1 (centre), 2 (right)"
                    )));
                }
            };
            Ok(EpisodeOptions { context, goal })
        })
        .collect()
}

/// The error for world `i` stepped or reset before it had a contexts stream.
fn no_stream(i: usize) -> PyErr {
    PyRuntimeError::new_err(format!(
        "world {i} has no contexts stream: reset it with a seed first"
    ))
}
