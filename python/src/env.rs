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
//!   those of the trials of `cgrail record --seed s`.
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

use cgrail::percept::ChangeMap;
use cgrail::rng::{Stream, StreamId};
use cgrail::sim::{
    Arm, ContextDraw, Frame, HEIGHT, N_CONTEXTS, N_OBSTACLES, N_SPHERES, PIXELS, PixelClass, Touch,
    WIDTH, World, draw_context_as,
};
use numpy::ndarray::{Array1, Array2, Array3, Array4};
use numpy::{PyArray1, PyArray2, PyArray3, PyArray4, PyReadonlyArray2};
use pyo3::exceptions::{PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;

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
#[derive(Clone, Debug)]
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
    change_map: bool,
}

/// One world and its episode.
#[derive(Clone, Debug)]
struct Slot {
    world: World,
    /// The contexts stream (None until seeded).
    stream: Option<Stream>,
    /// Steps taken in this episode.
    steps: u32,
    /// Whether an episode is running (reset called and not ended).
    running: bool,
    /// Whether the episode ended (the next autoreset step resets).
    ended: bool,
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

impl Task {
    fn reset(&self, slot: &mut Slot) -> Result<(), &'static str> {
        let context = match (self.context, slot.stream.as_mut()) {
            (Some(c), _) => c,
            (None, Some(s)) => draw_context_as(self.draw, s),
            (None, None) => return Err("not seeded"),
        };
        slot.world.reset(context);
        slot.steps = 0;
        slot.running = true;
        slot.ended = false;
        Ok(())
    }

    /// One step of `slot` with action `a`; the change map if the step lit a sphere.
    fn step(&self, slot: &mut Slot, a: &[f32; 4]) -> (Outcome, Option<ChangeMap>) {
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
                o.reward = if i == self.goal {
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
        if o.terminated || o.truncated {
            slot.running = false;
            slot.ended = true;
        }
        (o, r.change)
    }
}

/// The observation, reward and info fields of a batch, filled without the GIL.
struct Batch {
    n: usize,
    joints: Vec<f64>,
    obstacles: Vec<i8>,
    change: Option<Vec<f64>>,
    reward: Vec<f64>,
    terminated: Vec<bool>,
    truncated: Vec<bool>,
    context: Vec<i64>,
    steps: Vec<i64>,
    sphere: Vec<i64>,
    obstacle: Vec<i64>,
}

impl Batch {
    fn new(n: usize, change_map: bool) -> Self {
        Batch {
            n,
            joints: vec![0.0; n * 4],
            obstacles: vec![0; n * N_OBSTACLES],
            change: change_map.then(|| vec![0.0; n * PIXELS]),
            reward: vec![0.0; n],
            terminated: vec![false; n],
            truncated: vec![false; n],
            context: vec![0; n],
            steps: vec![0; n],
            sphere: vec![-1; n],
            obstacle: vec![-1; n],
        }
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
            let v = map.value();
            for p in map.active() {
                ch[PIXELS * i + p] = v;
            }
        }
    }

    /// `(joints, obstacles, change or None, reward, terminated, truncated,
    /// context, steps, sphere, obstacle)` as numpy arrays.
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
                Array3::from_shape_vec((n, HEIGHT, WIDTH), v).map_err(shape)?,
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
/// int8, change (n, 60, 80) float64 or None, reward (n,) float64,
/// terminated (n,) bool, truncated (n,) bool, context, steps, sphere,
/// obstacle (n,) int64)`; `sphere` and `obstacle` are the touched object's
/// index, -1 for none.
#[pyclass(module = "cgrail._cgrail")]
pub struct Worlds {
    task: Task,
    slots: Vec<Slot>,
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

fn parse_goal(goal: &Bound<'_, PyAny>) -> PyResult<u8> {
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

impl Worlds {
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
                        config_json=None, change_map=false, timeout_truncates=false))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        n: usize,
        goal: Option<&Bound<'_, PyAny>>,
        arm: &str,
        context: Option<&Bound<'_, PyAny>>,
        config_file: Option<std::path::PathBuf>,
        config_json: Option<String>,
        change_map: bool,
        timeout_truncates: bool,
    ) -> PyResult<Self> {
        if n == 0 {
            return Err(PyValueError::new_err(
                "num_envs=0: give at least one environment",
            ));
        }
        let goal = match goal {
            Some(g) => parse_goal(g)?,
            None => 0,
        };
        let arm = parse_arm(arm)?;
        let context = parse_context(context)?;
        let cfg = crate::config(config_file, config_json).map_err(crate::py_err)?;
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
            change_map,
        };
        let slot = Slot {
            world,
            stream: None,
            steps: 0,
            running: false,
            ended: false,
        };
        Ok(Worlds {
            task,
            slots: vec![slot; n],
        })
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
        Ok(())
    }

    /// Start a new episode in every world where `mask` (default: all) is
    /// true; the batch holds every world's current observation.
    #[pyo3(signature = (mask=None))]
    fn reset(&mut self, py: Python<'_>, mask: Option<Vec<bool>>) -> PyResult<Py<PyAny>> {
        let n = self.slots.len();
        if let Some(m) = &mask
            && m.len() != n
        {
            return Err(PyValueError::new_err(format!(
                "reset_mask of {} values for {n} environments: give one bool per environment",
                m.len()
            )));
        }
        let task = &self.task;
        let slots = &mut self.slots;
        let batch = py.detach(|| {
            let mut b = Batch::new(n, task.change_map);
            for (i, slot) in slots.iter_mut().enumerate() {
                if mask.as_ref().is_none_or(|m| m[i]) {
                    task.reset(slot).map_err(|_| i)?;
                }
                b.fill(i, task, slot, None);
            }
            Ok::<Batch, usize>(b)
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
        let n = self.slots.len();
        let task = &self.task;
        let slots = &mut self.slots;
        let batch = py.detach(|| {
            let mut b = Batch::new(n, task.change_map);
            for (i, (slot, a)) in slots.iter_mut().zip(&acts).enumerate() {
                if !slot.running {
                    // autoreset: the next step after an ended episode resets it.
                    task.reset(slot).map_err(|_| i)?;
                    b.fill(i, task, slot, None);
                    continue;
                }
                let (o, change) = task.step(slot, a);
                b.fill(i, task, slot, Some(&o));
                if let Some(m) = change {
                    b.set_change(i, &m);
                }
            }
            Ok::<Batch, usize>(b)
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

/// The error for world `i` stepped or reset before it had a contexts stream.
fn no_stream(i: usize) -> PyErr {
    PyRuntimeError::new_err(format!(
        "world {i} has no contexts stream: reset it with a seed first"
    ))
}
