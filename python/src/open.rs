//! The open-ended experiment for an agent of one's own:
//! [`OpenWorld`] (`cgrail._cgrail.OpenWorld`) is [`cgrail::open::OpenEnded`]
//! for Python, under `cgrail/OpenEnded-v0` (`python/cgrail/open_ended.py`).
//!
//! Every call returns new numpy arrays; nothing a caller holds is written
//! again. The world's rules (contexts, both arms, ends, rewards, digest) are
//! `cgrail::open`'s, documented there.

use cgrail::open::{End, OpenEnded, Reset};
use cgrail::sim::{PIXELS, Touch};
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

/// One open-ended world (see the module doc).
#[pyclass(module = "cgrail._cgrail")]
pub struct OpenWorld {
    config: cgrail::Config,
    env: Option<OpenEnded>,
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
    fn env(&mut self) -> PyResult<&mut OpenEnded> {
        self.env
            .as_mut()
            .ok_or_else(|| PyValueError::new_err("the world is not seeded: call seed(s) first"))
    }
}

#[pymethods]
impl OpenWorld {
    #[new]
    #[pyo3(signature = (config_file=None, config_json=None))]
    fn new(config_file: Option<std::path::PathBuf>, config_json: Option<String>) -> PyResult<Self> {
        let config = crate::config(config_file, config_json).map_err(crate::py_err)?;
        // Validate the world now, not at the first seed.
        OpenEnded::new(&config, 0).map_err(crate::py_err)?;
        Ok(OpenWorld { config, env: None })
    }

    /// Start over with `seed`'s contexts stream (episode 0 next, digest 0).
    fn seed(&mut self, seed: u64) -> PyResult<()> {
        self.env = Some(OpenEnded::new(&self.config, seed).map_err(crate::py_err)?);
        Ok(())
    }

    /// Has `seed` been called?
    fn seeded(&self) -> bool {
        self.env.is_some()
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
        let env = self.env()?;
        let c = env
            .reset(Reset { context, goal })
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok((joints(py, env)?, c, lit(py, env), env.digest()))
    }

    /// One step with both arms' commands (float32 (2, 4), in [-1, 1]):
    /// `(joints, lit, reward, ended, timeout, arm, sphere, obstacle, steps,
    /// change or None, digest)`; `arm`, `sphere`, `obstacle` are -1 when
    /// nothing was touched; `change` is the camera's change map (float64
    /// (60, 80), norm 1) on the step that lights a sphere.
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        commands: PyReadonlyArray2<'py, f32>,
    ) -> PyResult<(
        Bound<'py, PyArray2<f64>>,
        Bound<'py, PyArray1<i8>>,
        f64,
        bool,
        bool,
        i8,
        i8,
        i8,
        u32,
        Option<Bound<'py, PyArray2<f64>>>,
        u64,
    )> {
        let a = commands.as_array();
        if a.shape() != [2, 4] {
            return Err(PyValueError::new_err(format!(
                "commands of shape {:?}: give (2, 4), one row of 4 joint commands per arm (left, right)",
                a.shape()
            )));
        }
        let c: [[f64; 4]; 2] =
            std::array::from_fn(|i| std::array::from_fn(|j| f64::from(a[[i, j]])));
        let env = self.env()?;
        let s = py
            .detach(|| env.step(&c))
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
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
        let change = match &s.change {
            Some(m) => {
                let mut dense = vec![0.0; PIXELS];
                let v = m.value();
                for p in m.active() {
                    dense[p] = v;
                }
                let a = Array2::from_shape_vec((cgrail::sim::HEIGHT, cgrail::sim::WIDTH), dense)
                    .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
                Some(PyArray2::from_owned_array(py, a))
            }
            None => None,
        };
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
#[allow(clippy::type_complexity)]
pub fn open_reference(
    seed: u64,
    episodes: u32,
    config_file: Option<std::path::PathBuf>,
    config_json: Option<String>,
) -> PyResult<Vec<(u16, u32, f64, i8, i8, i8, u64)>> {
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
#[allow(clippy::too_many_arguments)]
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

/// `n` open-ended worlds stepped in one call (GIL released), under
/// `cgrail/OpenEnded-v0`'s vector env (`python/cgrail/open_ended.py`):
/// world `i` is an [`OpenEnded`] of its own seed. With next-step autoreset,
/// a world whose episode ended on the previous `step` starts its next
/// episode on this one (its context drawn from its stream, its declared
/// goal kept), its command ignored, its reward 0.
#[pyclass(module = "cgrail._cgrail")]
pub struct OpenWorlds {
    config: cgrail::Config,
    envs: Vec<Option<OpenEnded>>,
    goals: Vec<Option<u8>>,
    ended: Vec<bool>,
}

/// Per world: joints, lit, context, steps, digest, reward, ended, timeout,
/// arm, sphere, obstacle, as flat vectors.
#[derive(Default)]
struct OpenBatch {
    joints: Vec<f64>,
    lit: Vec<i8>,
    obstacles: Vec<i8>,
    context: Vec<i64>,
    steps: Vec<i64>,
    digest: Vec<u64>,
    reward: Vec<f64>,
    ended: Vec<bool>,
    timeout: Vec<bool>,
    arm: Vec<i64>,
    sphere: Vec<i64>,
    obstacle: Vec<i64>,
}

impl OpenBatch {
    fn push(&mut self, env: &OpenEnded, s: Option<&cgrail::open::Step>) {
        let w = env.world();
        for a in cgrail::sim::Arm::ALL {
            self.joints.extend_from_slice(&w.joints(a));
        }
        self.lit.extend(w.lit().map(i8::from));
        let c = w.context();
        self.obstacles.extend((0..9).map(|k| ((c >> k) & 1) as i8));
        self.context.push(i64::from(c));
        self.steps.push(i64::from(env.steps()));
        self.digest.push(env.digest());
        let (mut arm, mut sphere, mut obstacle, mut timeout) = (-1, -1, -1, false);
        if let Some(end) = s.and_then(|s| s.end) {
            match end {
                End::Touch(a, Touch::Sphere(i)) => (arm, sphere) = (a.index() as i64, i64::from(i)),
                End::Touch(a, Touch::Obstacle(k)) => {
                    (arm, obstacle) = (a.index() as i64, i64::from(k))
                }
                End::Timeout => timeout = true,
            }
        }
        self.reward.push(s.map_or(0.0, |s| s.reward));
        self.ended.push(s.is_some_and(|s| s.end.is_some()));
        self.timeout.push(timeout);
        self.arm.push(arm);
        self.sphere.push(sphere);
        self.obstacle.push(obstacle);
    }

    #[allow(clippy::type_complexity)]
    fn into_py(self, py: Python<'_>, n: usize) -> PyResult<Py<PyAny>> {
        use numpy::PyArray3;
        use numpy::ndarray::Array3;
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
        let v1 = |v: Vec<i64>| PyArray1::from_owned_array(py, Array1::from_vec(v));
        let out = (
            joints,
            obstacles,
            lit,
            PyArray1::from_owned_array(py, Array1::from_vec(self.reward)),
            PyArray1::from_owned_array(py, Array1::from_vec(self.ended)),
            PyArray1::from_owned_array(py, Array1::from_vec(self.timeout)),
            v1(self.context),
            v1(self.steps),
            v1(self.arm),
            v1(self.sphere),
            v1(self.obstacle),
            PyArray1::from_owned_array(py, Array1::from_vec(self.digest)),
        );
        Ok(out.into_pyobject(py)?.into_any().unbind())
    }
}

impl OpenWorlds {
    fn env(&mut self, i: usize) -> PyResult<&mut OpenEnded> {
        let n = self.envs.len();
        self.envs
            .get_mut(i)
            .ok_or_else(|| PyValueError::new_err(format!("world {i}: there are {n}")))?
            .as_mut()
            .ok_or_else(|| {
                PyValueError::new_err(format!("world {i} is not seeded: call seed({i}, s) first"))
            })
    }
}

#[pymethods]
impl OpenWorlds {
    #[new]
    #[pyo3(signature = (n, config_file=None, config_json=None))]
    fn new(
        n: usize,
        config_file: Option<std::path::PathBuf>,
        config_json: Option<String>,
    ) -> PyResult<Self> {
        if n == 0 {
            return Err(PyValueError::new_err("num_envs=0: give at least one world"));
        }
        let config = crate::config(config_file, config_json).map_err(crate::py_err)?;
        OpenEnded::new(&config, 0).map_err(crate::py_err)?;
        Ok(OpenWorlds {
            config,
            envs: (0..n).map(|_| None).collect(),
            goals: vec![None; n],
            ended: vec![false; n],
        })
    }

    fn __len__(&self) -> usize {
        self.envs.len()
    }

    /// Start world `i` over with `seed`'s contexts stream.
    fn seed(&mut self, i: usize, seed: u64) -> PyResult<()> {
        let n = self.envs.len();
        let slot = self
            .envs
            .get_mut(i)
            .ok_or_else(|| PyValueError::new_err(format!("world {i}: there are {n}")))?;
        *slot = Some(OpenEnded::new(&self.config, seed).map_err(crate::py_err)?);
        Ok(())
    }

    /// Is world `i` seeded?
    fn seeded(&self, i: usize) -> bool {
        self.envs.get(i).is_some_and(|e| e.is_some())
    }

    /// Steps after which an episode ends without a touch.
    #[getter]
    fn max_steps(&self) -> u32 {
        self.config.world.max_steps
    }

    /// Reset the worlds of `mask` (all by default), with per-world contexts
    /// and goals (-1: draw / none); the batch of every world.
    #[pyo3(signature = (mask=None, contexts=None, goals=None))]
    fn reset(
        &mut self,
        py: Python<'_>,
        mask: Option<Vec<bool>>,
        contexts: Option<Vec<i64>>,
        goals: Option<Vec<i64>>,
    ) -> PyResult<Py<PyAny>> {
        let n = self.envs.len();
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
        for i in 0..n {
            if !mask.as_ref().is_none_or(|m| m[i]) {
                continue;
            }
            let context = contexts.as_ref().and_then(|c| u16::try_from(c[i]).ok());
            let goal = goals.as_ref().and_then(|g| u8::try_from(g[i]).ok());
            self.goals[i] = goal;
            self.ended[i] = false;
            self.env(i)?
                .reset(Reset { context, goal })
                .map_err(|e| PyValueError::new_err(format!("world {i}: {e}")))?;
        }
        let mut b = OpenBatch::default();
        for i in 0..n {
            b.push(self.env(i)?, None);
        }
        b.into_py(py, n)
    }

    /// One step of every world with commands float32 (n, 2, 4); next-step
    /// autoreset (see the class doc).
    fn step(
        &mut self,
        py: Python<'_>,
        commands: numpy::PyReadonlyArray3<'_, f32>,
    ) -> PyResult<Py<PyAny>> {
        let n = self.envs.len();
        let a = commands.as_array();
        if a.shape() != [n, 2, 4] {
            return Err(PyValueError::new_err(format!(
                "actions of shape {:?}: give ({n}, 2, 4), both arms' commands per world",
                a.shape()
            )));
        }
        if self.envs.iter().any(Option::is_none) {
            return Err(PyValueError::new_err(
                "a world is not seeded: call reset(seed=...) first",
            ));
        }
        let c: Vec<[[f64; 4]; 2]> = (0..n)
            .map(|i| std::array::from_fn(|r| std::array::from_fn(|j| f64::from(a[[i, r, j]]))))
            .collect();
        let (envs, goals, ended) = (&mut self.envs, &self.goals, &mut self.ended);
        let b = py.detach(|| -> cgrail::Result<OpenBatch> {
            let mut b = OpenBatch::default();
            for (i, slot) in envs.iter_mut().enumerate() {
                let env = slot.as_mut().expect("checked above");
                if ended[i] || !env.running() {
                    env.reset(Reset {
                        context: None,
                        goal: goals[i],
                    })?;
                    ended[i] = false;
                    b.push(env, None);
                    continue;
                }
                let s = env.step(&c[i])?;
                ended[i] = s.end.is_some();
                b.push(env, Some(&s));
            }
            Ok(b)
        });
        b.map_err(crate::py_err)?.into_py(py, n)
    }
}
