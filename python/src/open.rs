//! The open-ended experiment for an agent of one's own:
//! [`OpenWorld`] (`cgrail._cgrail.OpenWorld`) is [`cgrail::open::OpenEnded`]
//! for Python, under `cgrail/OpenEnded-v0` (`python/cgrail/open_ended.py`).
//!
//! Every call returns new numpy arrays; nothing a caller holds is written
//! again. The world's rules (contexts, both arms, ends, rewards, digest) are
//! `cgrail::open`'s, documented there.

use crate::image::{self, GoalImages};
use cgrail::open::{End, OpenEnded, Reset};
use cgrail::record::outside::Recorder;
use cgrail::sim::Touch;
use numpy::ndarray::{Array1, Array2};
use numpy::{PyArray1, PyArray2, PyReadonlyArray2};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

/// What [`OpenWorld::reset`] returns: joints, context, lit spheres, digest.
type ResetOut<'py> = (
    Bound<'py, PyArray2<f64>>,
    u16,
    Bound<'py, PyArray1<i8>>,
    u64,
);

/// What [`OpenWorld::step`] returns: joints, lit spheres, reward, ended,
/// timeout, arm, sphere, obstacle, steps, the packed change map (or
/// `None`), digest.
type StepOut<'py> = (
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray1<i8>>,
    f64,
    bool,
    bool,
    i8,
    i8,
    i8,
    u32,
    Option<Bound<'py, PyArray2<u8>>>,
    u64,
);

/// One episode of [`open_reference`]: context, steps, reward of the last
/// step, arm, sphere, obstacle, digest.
type ReferenceEpisode = (u16, u32, f64, i8, i8, i8, u64);

/// One open-ended world (see the module doc), recording its episodes
/// when asked ([`OpenWorld::record_to`]).
#[pyclass(module = "cgrail._cgrail")]
pub struct OpenWorld {
    config: cgrail::Config,
    env: Option<Driver>,
    images: GoalImages,
    /// A recording asked for, to start at the next seed: path, system, force.
    pending: Option<(std::path::PathBuf, String, bool)>,
}

/// A world, bare or driven by a recorder (`cgrail.RecordTrials`).
pub(crate) enum Driver {
    Bare(Box<OpenEnded>),
    Recording(Box<Recorder>),
}

/// Can a recording of `system` in the world of `config` be written to
/// `path`? The name, the config (`world.max_steps`) and, unless `force`,
/// that `path` does not exist: checked before anything runs.
pub(crate) fn check_recording(
    config: &cgrail::Config,
    path: &std::path::Path,
    system: &str,
    force: bool,
) -> PyResult<()> {
    cgrail::record::outside::header(system, config, 0).map_err(crate::py_err)?;
    if !force && path.exists() {
        return Err(crate::py_err(cgrail::Error::Exists {
            path: path.to_path_buf(),
            cut: false,
        }));
    }
    Ok(())
}

impl Driver {
    /// A bare world of `config` for `seed`, or, with `record` (path,
    /// system, force), one whose episodes are recorded from now on.
    pub(crate) fn new(
        config: &cgrail::Config,
        seed: u64,
        record: Option<(std::path::PathBuf, String, bool)>,
    ) -> cgrail::Result<Self> {
        Ok(match record {
            None => Driver::Bare(Box::new(OpenEnded::new(config, seed)?)),
            Some((path, system, force)) => Driver::Recording(Box::new(Recorder::create(
                &path, &system, config, seed, force,
            )?)),
        })
    }

    pub(crate) fn env(&self) -> &OpenEnded {
        match self {
            Driver::Bare(e) => e,
            Driver::Recording(r) => r.env(),
        }
    }

    pub(crate) fn reset(&mut self, opts: Reset) -> cgrail::Result<u16> {
        match self {
            Driver::Bare(e) => e.reset(opts),
            Driver::Recording(r) => r.reset(opts),
        }
    }

    pub(crate) fn step(
        &mut self,
        c: &cgrail::open::Commands,
    ) -> cgrail::Result<cgrail::open::Step> {
        match self {
            Driver::Bare(e) => e.step(c),
            Driver::Recording(r) => r.step(c),
        }
    }

    /// Close the recording (if any) and go on bare; the trials written.
    pub(crate) fn finish(&mut self) -> cgrail::Result<Option<u64>> {
        let Driver::Recording(r) = self else {
            return Ok(None);
        };
        let n = r.finish()?;
        *self = Driver::Bare(Box::new(r.env().clone()));
        Ok(Some(n))
    }
}

fn joints<'py>(py: Python<'py>, env: &OpenEnded) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let w = env.world();
    let q: Vec<f64> = cgrail::sim::Arm::ALL
        .iter()
        .flat_map(|&a| w.joints(a))
        .collect();
    let a =
        Array2::from_shape_vec((2, 4), q).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    Ok(PyArray2::from_owned_array(py, a))
}

fn lit<'py>(py: Python<'py>, env: &OpenEnded) -> Bound<'py, PyArray1<i8>> {
    let l = env.world().lit().map(i8::from);
    PyArray1::from_owned_array(py, Array1::from_vec(l.to_vec()))
}

impl OpenWorld {
    fn env(&mut self) -> PyResult<&mut Driver> {
        if self.pending.is_some() {
            return Err(PyRuntimeError::new_err(
                "the recording starts at trial 0 of a seed's run: reset(seed=...) first",
            ));
        }
        self.env
            .as_mut()
            .ok_or_else(|| PyValueError::new_err("the world is not seeded: call seed(s) first"))
    }

    fn recorder(&mut self) -> PyResult<&mut Recorder> {
        match &mut self.env {
            Some(Driver::Recording(r)) => Ok(r),
            _ => Err(PyRuntimeError::new_err(
                "this world is not recording (RecordTrials starts it at a reset with a seed)",
            )),
        }
    }
}

#[pymethods]
impl OpenWorld {
    #[new]
    #[pyo3(signature = (config_file=None, config_json=None))]
    fn new(config_file: Option<std::path::PathBuf>, config_json: Option<String>) -> PyResult<Self> {
        let config = crate::config(config_file, config_json).map_err(crate::py_err)?;
        // Validate the world now, not at the first seed.
        let probe = OpenEnded::new(&config, 0).map_err(crate::py_err)?;
        Ok(OpenWorld {
            images: GoalImages::new(probe.world()),
            config,
            env: None,
            pending: None,
        })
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

    /// Start over with `seed`'s contexts stream (episode 0 next, digest 0);
    /// a recording asked for ([`OpenWorld::record_to`]) starts here.
    fn seed(&mut self, seed: u64) -> PyResult<()> {
        if let Some(Driver::Recording(r)) = &self.env {
            return Err(PyRuntimeError::new_err(format!(
                "{} holds one seed's run: close the recording (env.close()) before a reset with \
                 another seed",
                r.path().display()
            )));
        }
        self.env =
            Some(Driver::new(&self.config, seed, self.pending.take()).map_err(crate::py_err)?);
        Ok(())
    }

    /// Has `seed` been called?
    fn seeded(&self) -> bool {
        self.env.is_some() && self.pending.is_none()
    }

    /// Record every episode from the next seed on to `path` as outside
    /// agent `system` (`cgrail.RecordTrials`); checked now: the name, the
    /// config, and that `path` does not exist (unless `force`).
    #[pyo3(signature = (path, system, force=false))]
    fn record_to(&mut self, path: std::path::PathBuf, system: String, force: bool) -> PyResult<()> {
        if self.pending.is_some() || matches!(self.env, Some(Driver::Recording(_))) {
            return Err(PyRuntimeError::new_err("this world is recording already"));
        }
        crate::open::check_recording(&self.config, &path, &system, force)?;
        self.pending = Some((path, system, force));
        Ok(())
    }

    /// The agent's own fields (bytes, at most 4096) for the episode under
    /// way, written with it.
    fn set_fields(&mut self, fields: &[u8]) -> PyResult<()> {
        self.recorder()?.set_fields(fields).map_err(crate::py_err)
    }

    /// Trials the recording has written so far (0 when not recording).
    #[getter]
    fn trials_recorded(&self) -> u64 {
        match &self.env {
            Some(Driver::Recording(r)) => r.trials_written(),
            _ => 0,
        }
    }

    /// Write the episode under way and close the recording (summary,
    /// indexes, footer); the world goes on unrecorded. Returns the trials
    /// written (None when it was not recording).
    fn finish_recording(&mut self) -> PyResult<Option<u64>> {
        self.pending = None;
        match &mut self.env {
            // The world goes on where it is, unrecorded.
            Some(d) => d.finish().map_err(crate::py_err),
            None => Ok(None),
        }
    }

    /// Steps after which an episode ends without a touch.
    #[getter]
    fn max_steps(&self) -> u32 {
        self.config.world.max_steps
    }

    /// The largest joint step per joint, radians (what a command of 1 moves).
    #[getter]
    fn max_delta(&self) -> [f64; 4] {
        std::array::from_fn(|j| {
            (self.config.world.max_delta_deg * self.config.world.joint_delta_scale[j]).to_radians()
        })
    }

    /// `(low, high)` joint limits, radians, the same for both arms.
    #[getter]
    fn joint_limits(&self) -> ([f64; 4], [f64; 4]) {
        let w = &self.config.world;
        (
            w.joint_min_deg.map(f64::to_radians),
            w.joint_max_deg.map(f64::to_radians),
        )
    }

    /// Start the next episode: `(joints (2, 4), context, lit (3,), digest)`.
    #[pyo3(signature = (context=None, goal=None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        context: Option<u16>,
        goal: Option<u8>,
    ) -> PyResult<ResetOut<'py>> {
        let d = self.env()?;
        let c = d
            .reset(Reset { context, goal })
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        let env = d.env();
        Ok((joints(py, env)?, c, lit(py, env), env.digest()))
    }

    /// One step with both arms' commands (float32 (2, 4), in [-1, 1]):
    /// `(joints, lit, reward, ended, timeout, arm, sphere, obstacle, steps,
    /// change or None, digest)`; `arm`, `sphere`, `obstacle` are -1 when
    /// nothing was touched; `change` is the camera's change map, packed
    /// (uint8 (60, 10), `crate::image`), on the step that lights a sphere.
    /// A step after the episode ended is a `RuntimeError`.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        commands: PyReadonlyArray2<'py, f32>,
    ) -> PyResult<StepOut<'py>> {
        let a = commands.as_array();
        if a.shape() != [2, 4] {
            return Err(PyValueError::new_err(format!(
                "commands of shape {:?}: give (2, 4), one row of 4 joint commands per arm (left, right)",
                a.shape()
            )));
        }
        let c: [[f64; 4]; 2] =
            std::array::from_fn(|i| std::array::from_fn(|j| f64::from(a[[i, j]])));
        let d = self.env()?;
        if !d.env().running() {
            return Err(PyRuntimeError::new_err(
                "step(): the episode ended (terminated or truncated) or none was started; call reset() first",
            ));
        }
        let s = py
            .detach(|| d.step(&c))
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        let env = d.env();
        let (mut arm, mut sphere, mut obstacle, mut timeout) = (-1i8, -1i8, -1i8, false);
        match s.end {
            Some(End::Touch(a, t)) => {
                arm = a.index() as i8;
                match t {
                    Touch::Sphere(i) => sphere = i as i8,
                    Touch::Obstacle(k) => obstacle = k as i8,
                }
            }
            Some(End::Timeout) => timeout = true,
            None => {}
        }
        let change = s.change.as_ref().map(|m| image::packed(py, m));
        Ok((
            joints(py, env)?,
            lit(py, env),
            s.reward,
            s.end.is_some(),
            timeout,
            arm,
            sphere,
            obstacle,
            s.steps,
            change,
            env.digest(),
        ))
    }
}

/// The commands of [`open_reference`]'s program at step `k` of episode
/// `e`: time-varying, in f32 arithmetic only (the same bits in numpy).
fn reference_commands(e: u32, k: u32) -> [[f32; 4]; 2] {
    const BIAS: [f32; 4] = [0.6, 0.3, -0.2, 0.5];
    std::array::from_fn(|arm| {
        std::array::from_fn(|j| {
            let n = (k * 7 + j as u32 * 13 + arm as u32 * 5 + e * 3) % 41;
            (n as f32 / 20.0 - 1.0) * 0.5 + BIAS[j]
        })
    })
}

/// The Rust reference of `cgrail/OpenEnded-v0`'s tests: `episodes`
/// episodes of `cgrail::open::OpenEnded` for `seed`, driven from Rust by a
/// fixed time-varying program (episode `e` declares goal `e % 4` when it is
/// below 3); per episode `(context, steps, reward of the last step, arm,
/// sphere, obstacle, digest)`.
#[pyfunction]
#[pyo3(signature = (seed, episodes, config_file=None, config_json=None))]
pub fn open_reference(
    seed: u64,
    episodes: u32,
    config_file: Option<std::path::PathBuf>,
    config_json: Option<String>,
) -> PyResult<Vec<ReferenceEpisode>> {
    let config = crate::config(config_file, config_json).map_err(crate::py_err)?;
    let mut env = OpenEnded::new(&config, seed).map_err(crate::py_err)?;
    let mut out = Vec::new();
    for e in 0..episodes {
        let goal = (e % 4 < 3).then_some((e % 4) as u8);
        let context = env
            .reset(Reset {
                context: None,
                goal,
            })
            .map_err(crate::py_err)?;
        let mut k = 0;
        loop {
            let c = reference_commands(e, k).map(|a| a.map(f64::from));
            let s = env.step(&c).map_err(crate::py_err)?;
            k += 1;
            if let Some(end) = s.end {
                let (arm, sphere, obstacle) = match end {
                    End::Touch(a, Touch::Sphere(i)) => (a.index() as i8, i as i8, -1),
                    End::Touch(a, Touch::Obstacle(o)) => (a.index() as i8, -1, o as i8),
                    End::Timeout => (-1, -1, -1),
                };
                out.push((
                    context,
                    s.steps,
                    s.reward,
                    arm,
                    sphere,
                    obstacle,
                    env.digest(),
                ));
                break;
            }
        }
    }
    Ok(out)
}

/// `cgrail.evaluate`'s engine: [`cgrail::eval::policy::evaluate`] with a Python
/// policy, called with a dict of numpy arrays per batch (`joints` (B, 2, 4),
/// `obstacles` (B, 9), `lit` (B, 3), `goal`, `context`, `steps` (B,)) and
/// returning float64 (B, 2, 4) (`python/cgrail/__init__.py` makes sure of
/// the type and shape); the `cgrail-eval/1` document as JSON text.
#[pyfunction]
#[pyo3(signature = (policy, episodes, batch, trials, name, config_file=None, config_json=None))]
#[allow(
    clippy::too_many_arguments,
    reason = "one parameter per argument of its Python signature (`#[pyo3(signature)]` above)"
)]
pub fn evaluate_policy(
    py: Python<'_>,
    policy: Bound<'_, PyAny>,
    episodes: u32,
    batch: usize,
    trials: u64,
    name: String,
    config_file: Option<std::path::PathBuf>,
    config_json: Option<String>,
) -> PyResult<String> {
    use numpy::ndarray::Array3;
    use numpy::{PyArray3, PyReadonlyArray3};
    use pyo3::types::PyDict;
    let config = crate::config(config_file, config_json).map_err(crate::py_err)?;
    let mut raised: Option<PyErr> = None;
    let mut call =
        |b: &cgrail::eval::policy::Batch| -> cgrail::Result<Vec<cgrail::open::Commands>> {
            let n = b.goal.len();
            let result = (|| -> PyResult<Vec<cgrail::open::Commands>> {
                let q: Vec<f64> = b.joints.iter().flatten().flatten().copied().collect();
                let joints = Array3::from_shape_vec((n, 2, 4), q)
                    .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
                let mut obstacles = Array2::<i8>::zeros((n, 9));
                let mut lit = Array2::<i8>::zeros((n, 3));
                for i in 0..n {
                    for k in 0..9 {
                        obstacles[[i, k]] = ((b.context[i] >> k) & 1) as i8;
                    }
                    for s in 0..3 {
                        lit[[i, s]] = i8::from(b.lit[i][s]);
                    }
                }
                let d = PyDict::new(py);
                d.set_item("joints", PyArray3::from_owned_array(py, joints))?;
                d.set_item("obstacles", PyArray2::from_owned_array(py, obstacles))?;
                d.set_item("lit", PyArray2::from_owned_array(py, lit))?;
                let col = |v: Vec<i64>| PyArray1::from_owned_array(py, Array1::from_vec(v));
                d.set_item("goal", col(b.goal.iter().map(|&g| i64::from(g)).collect()))?;
                d.set_item(
                    "context",
                    col(b.context.iter().map(|&c| i64::from(c)).collect()),
                )?;
                d.set_item(
                    "steps",
                    col(b.steps.iter().map(|&s| i64::from(s)).collect()),
                )?;
                let out = policy.call1((d,))?;
                let a: PyReadonlyArray3<'_, f64> = out.extract()?;
                let a = a.as_array();
                if a.shape() != [n, 2, 4] {
                    return Err(PyValueError::new_err(format!(
                        "the policy returned shape {:?} for {n} episodes: give ({n}, 2, 4)",
                        a.shape()
                    )));
                }
                Ok((0..n)
                    .map(|i| std::array::from_fn(|r| std::array::from_fn(|j| a[[i, r, j]])))
                    .collect())
            })();
            result.map_err(|e| {
                raised = Some(e);
                cgrail::Error::Invalid("the policy raised".into())
            })
        };
    let ev = cgrail::eval::policy::evaluate(&config, episodes, batch, trials, &mut call);
    if let Some(e) = raised {
        return Err(e);
    }
    let ev = ev.map_err(|e| PyValueError::new_err(e.to_string()))?;
    let report = cgrail::eval::EvalReport {
        format: cgrail::eval::FORMAT,
        file: name.clone(),
        system: name,
        seed: 0,
        options: cgrail::eval::EvalOptions {
            episodes,
            noise: cgrail::eval::EvalNoise::Agent,
        },
        partial: None,
        evaluations: vec![ev],
    };
    serde_json::to_string(&report).map_err(|e| PyRuntimeError::new_err(e.to_string()))
}
