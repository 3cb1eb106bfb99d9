//! `piper_rl._native`: PIPER's Fetch environments for Python.
//!
//! The Python package (`python/piper_rl`) wraps these classes as Gymnasium
//! environments; this module only moves data between NumPy and the Rust
//! environments and turns their errors into Python exceptions:
//!
//! - [`Env`]: one [`FetchEnv`] (reset with a seed, step with an action,
//!   the step's annotation);
//! - [`VecEnv`]: N environments stepped together, on every core the
//!   machine has, without the GIL;
//! - [`compute_reward`]: the tasks' reward over a batch of goal pairs (what
//!   HER calls on relabelled minibatches).

use numpy::ndarray::{Array1, Array2};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use piper_actor::env::control::ControlMode;
use piper_actor::env::fetch::{EnvConfig, EnvError, FetchEnv, Observation, Preset, ResetOverrides};
use piper_actor::env::reward::reward_single;
use piper_actor::env::task::{RewardType, TaskId};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

fn env_error(e: EnvError) -> PyErr {
    match e {
        EnvError::Input(m) => PyValueError::new_err(m),
        other => PyRuntimeError::new_err(other.to_string()),
    }
}

/// The environment configuration of the Python arguments.
fn config(task: &str, reward: Option<&str>, control: &str, preset: &str) -> PyResult<EnvConfig> {
    let mut task: TaskId = task
        .parse()
        .map_err(|_| value_error(format!("unknown task '{task}' (e.g. FetchPush-v4)")))?;
    if let Some(r) = reward {
        task.reward = r.parse().map_err(value_error)?;
    }
    let control: ControlMode = control.parse().map_err(value_error)?;
    let preset: Preset = preset.parse().map_err(value_error)?;
    Ok(EnvConfig {
        task,
        control,
        preset,
    })
}

/// An observation as NumPy arrays: (observation, achieved_goal, desired_goal).
type ObsArrays<'py> = (
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
);

fn obs_arrays<'py>(py: Python<'py>, o: &Observation) -> ObsArrays<'py> {
    (
        PyArray1::from_slice(py, &o.observation),
        PyArray1::from_slice(py, &o.achieved_goal),
        PyArray1::from_slice(py, &o.desired_goal),
    )
}

/// A batch of observations: (observation, achieved_goal, desired_goal), N rows each.
type BatchObs<'py> = (
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<f64>>,
);

/// One Fetch environment.
#[pyclass(module = "piper_rl._native")]
pub struct Env {
    env: FetchEnv,
    config: EnvConfig,
}

#[pymethods]
impl Env {
    /// `Env(task, reward=None, control="cartesian", preset="gymnasium",
    /// annotate=True)`; without `annotate` the steps skip what only the
    /// annotation needs and `annotation()` gives zeros (the trajectory is
    /// the same bit for bit).
    #[new]
    #[pyo3(signature = (task, reward=None, control="cartesian", preset="gymnasium", annotate=true))]
    fn new(
        task: &str,
        reward: Option<&str>,
        control: &str,
        preset: &str,
        annotate: bool,
    ) -> PyResult<Env> {
        let config = config(task, reward, control, preset)?;
        let mut env = FetchEnv::new(&config).map_err(env_error)?;
        env.set_annotate(annotate);
        Ok(Env { env, config })
    }

    /// The task id (with the reward variant), e.g. `FetchPushDense-v4`.
    #[getter]
    fn task(&self) -> String {
        self.config.task.to_string()
    }

    /// Length of the `observation` vector.
    #[getter]
    fn obs_dim(&self) -> usize {
        self.env.params().obs_dim
    }

    /// Length of an action (4 in Cartesian control).
    #[getter]
    fn action_dim(&self) -> usize {
        self.env.action_dim()
    }

    /// Steps per episode (the time limit).
    #[getter]
    fn max_episode_steps(&self) -> usize {
        self.env.params().max_episode_steps
    }

    /// Goal distance below which an episode step is a success (m).
    #[getter]
    fn distance_threshold(&self) -> f64 {
        self.env.params().distance_threshold
    }

    /// `"sparse"` or `"dense"`.
    #[getter]
    fn reward_type(&self) -> &'static str {
        self.env.params().reward_type.name()
    }

    /// Control period (s).
    #[getter]
    fn dt(&self) -> f64 {
        self.env.params().dt()
    }

    /// Starts an episode drawn from `seed`; `goal` and `object` (x, y)
    /// override the drawn ones. Returns (observation, achieved_goal,
    /// desired_goal).
    #[pyo3(signature = (seed, goal=None, object=None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: u64,
        goal: Option<[f64; 3]>,
        object: Option<[f64; 2]>,
    ) -> PyResult<ObsArrays<'py>> {
        let o = self
            .env
            .reset(
                seed,
                &ResetOverrides {
                    goal,
                    object,
                    ..ResetOverrides::default()
                },
            )
            .map_err(env_error)?;
        Ok(obs_arrays(py, &o))
    }

    /// One control step. Returns (observation, achieved_goal, desired_goal,
    /// reward, terminated, truncated, is_success).
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<(
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<f64>>,
        f64,
        bool,
        bool,
        bool,
    )> {
        let a = action.as_slice().map_err(value_error)?;
        let s = self.env.step(a).map_err(env_error)?;
        let (o, ag, dg) = obs_arrays(py, &s.obs);
        Ok((o, ag, dg, s.reward, s.terminated, s.truncated, s.is_success))
    }

    /// The last step's annotation as NumPy arrays: `M` (9×9, incl.
    /// armature), `b` (9), `A` (9×action_dim) and `c` (9) of τ = A·a + c,
    /// `tau` (9, the applied mean torque), `qdd_obs` (9), `q`, `qd`,
    /// `grip_jacobian` (3×9) and `free_dofs` (a 9-long bool mask). Rows and
    /// columns of locked joints are 0.
    fn annotation<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let a = self.env.annotation();
        let n = a.q.len();
        let d = PyDict::new(py);
        let mat = |m: &[f64], rows: usize, cols: usize| {
            // nalgebra is column-major.
            Array2::from_shape_fn((rows, cols), |(i, j)| m[i + rows * j])
        };
        d.set_item("M", mat(a.mass.as_slice(), n, n).into_pyarray(py))?;
        d.set_item("b", PyArray1::from_slice(py, a.bias.as_slice()))?;
        let am = mat(a.a.as_slice(), n, n);
        let am = am.slice(numpy::ndarray::s![.., ..a.action_dim]).to_owned();
        d.set_item("A", am.into_pyarray(py))?;
        d.set_item("c", PyArray1::from_slice(py, a.c.as_slice()))?;
        d.set_item("tau", PyArray1::from_slice(py, a.tau.as_slice()))?;
        d.set_item("qdd_obs", PyArray1::from_slice(py, a.qdd_obs.as_slice()))?;
        d.set_item("q", PyArray1::from_slice(py, a.q.as_slice()))?;
        d.set_item("qd", PyArray1::from_slice(py, a.qd.as_slice()))?;
        d.set_item(
            "grip_jacobian",
            mat(a.grip_jac.as_slice(), 3, n).into_pyarray(py),
        )?;
        let mask: Array1<bool> = (0..n).map(|i| i < a.free_dofs).collect();
        d.set_item("free_dofs", mask.into_pyarray(py))?;
        Ok(d)
    }
}

/// N environments of one configuration, stepped together. Stepping
/// releases the GIL and spreads the environments over the machine's cores.
#[pyclass(module = "piper_rl._native")]
pub struct VecEnv {
    envs: Vec<FetchEnv>,
    pool: rayon::ThreadPool,
}

/// The batched results of a [`VecEnv`] step.
struct Batch {
    obs: Array2<f64>,
    achieved: Array2<f64>,
    desired: Array2<f64>,
    reward: Array1<f64>,
    terminated: Array1<bool>,
    truncated: Array1<bool>,
    success: Array1<bool>,
}

impl Batch {
    fn new(n: usize, obs_dim: usize) -> Batch {
        Batch {
            obs: Array2::zeros((n, obs_dim)),
            achieved: Array2::zeros((n, 3)),
            desired: Array2::zeros((n, 3)),
            reward: Array1::zeros(n),
            terminated: Array1::from_elem(n, false),
            truncated: Array1::from_elem(n, false),
            success: Array1::from_elem(n, false),
        }
    }

    fn put(&mut self, i: usize, o: &Observation) {
        for (dst, src) in self.obs.row_mut(i).iter_mut().zip(&o.observation) {
            *dst = *src;
        }
        for k in 0..3 {
            self.achieved[[i, k]] = o.achieved_goal[k];
            self.desired[[i, k]] = o.desired_goal[k];
        }
    }
}

/// Runs `f(index, env)` for every environment on `pool` (inline with one
/// thread). The pool's threads live as long as the vector env, and they
/// take environments one at a time, so a slow step (a contact) holds back
/// only its own thread's next environment, not a fixed share of them.
fn for_each_env<T: Send>(
    envs: &mut [FetchEnv],
    pool: &rayon::ThreadPool,
    f: impl Fn(usize, &mut FetchEnv) -> Result<T, EnvError> + Sync,
) -> Result<Vec<T>, EnvError> {
    use rayon::prelude::*;
    if pool.current_num_threads() <= 1 {
        return envs.iter_mut().enumerate().map(|(i, e)| f(i, e)).collect();
    }
    pool.install(|| {
        envs.par_iter_mut()
            .with_max_len(1)
            .enumerate()
            .map(|(i, e)| f(i, e))
            .collect()
    })
}

#[pymethods]
impl VecEnv {
    /// `VecEnv(task, n, reward=None, control="cartesian", preset="gymnasium",
    /// threads=None)` (threads: default the machine's cores).
    #[new]
    #[pyo3(signature = (task, n, reward=None, control="cartesian", preset="gymnasium", threads=None))]
    fn new(
        task: &str,
        n: usize,
        reward: Option<&str>,
        control: &str,
        preset: &str,
        threads: Option<usize>,
    ) -> PyResult<VecEnv> {
        if n == 0 {
            return Err(value_error("n: at least one environment"));
        }
        let config = config(task, reward, control, preset)?;
        // The vector env returns no annotation: its steps skip computing it.
        let envs = (0..n)
            .map(|_| {
                FetchEnv::new(&config).map(|mut e| {
                    e.set_annotate(false);
                    e
                })
            })
            .collect::<Result<Vec<_>, _>>()
            .map_err(env_error)?;
        let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
        let threads = threads.unwrap_or(cores).clamp(1, n);
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .thread_name(|i| format!("piper-vec-env-{i}"))
            .build()
            .map_err(|e| PyRuntimeError::new_err(format!("VecEnv: {threads} threads: {e}")))?;
        Ok(VecEnv { envs, pool })
    }

    /// Number of environments.
    fn __len__(&self) -> usize {
        self.envs.len()
    }

    /// Resets the environments whose `mask` entry is true (all when `mask`
    /// is None), environment i from `seeds[i]`. Returns (observation,
    /// achieved_goal, desired_goal) of every environment, each with N rows.
    #[pyo3(signature = (seeds, mask=None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seeds: Vec<u64>,
        mask: Option<Vec<bool>>,
    ) -> PyResult<BatchObs<'py>> {
        let n = self.envs.len();
        if seeds.len() != n || mask.as_ref().is_some_and(|m| m.len() != n) {
            return Err(value_error(format!(
                "reset: expected {n} seeds (and mask entries), got {}",
                seeds.len()
            )));
        }
        let (envs, pool) = (&mut self.envs, &self.pool);
        let obs = py
            .detach(|| {
                for_each_env(envs, pool, |i, e| {
                    if mask.as_ref().is_none_or(|m| m[i]) {
                        e.reset(seeds[i], &ResetOverrides::default())
                    } else {
                        Ok(e.observation().clone())
                    }
                })
            })
            .map_err(env_error)?;
        let mut b = Batch::new(n, self.envs[0].params().obs_dim);
        for (i, o) in obs.iter().enumerate() {
            b.put(i, o);
        }
        Ok((
            b.obs.into_pyarray(py),
            b.achieved.into_pyarray(py),
            b.desired.into_pyarray(py),
        ))
    }

    /// Steps environment i with `actions[i]` (an N × action_dim array),
    /// those whose `mask` entry is true (all when `mask` is None); the
    /// others keep their state and report reward 0 and no end. Returns
    /// (observation, achieved_goal, desired_goal, reward, terminated,
    /// truncated, is_success), each with N rows. Nothing is stepped if any
    /// action is invalid.
    #[allow(clippy::type_complexity)]
    #[pyo3(signature = (actions, mask=None))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: PyReadonlyArray2<'py, f64>,
        mask: Option<Vec<bool>>,
    ) -> PyResult<(
        Bound<'py, PyArray2<f64>>,
        Bound<'py, PyArray2<f64>>,
        Bound<'py, PyArray2<f64>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
    )> {
        let n = self.envs.len();
        let dim = self.envs[0].action_dim();
        let shape = actions.as_array().shape().to_vec();
        if shape != [n, dim] {
            return Err(value_error(format!(
                "actions: expected shape ({n}, {dim}), got {shape:?}"
            )));
        }
        let flat = actions
            .as_slice()
            .map_err(|_| value_error("actions: not a C-contiguous array"))?;
        if let Some((k, x)) = flat.iter().enumerate().find(|(_, x)| !x.is_finite()) {
            return Err(value_error(format!(
                "actions[{}, {}] is {x}",
                k / dim,
                k % dim
            )));
        }
        if mask.as_ref().is_some_and(|m| m.len() != n) {
            return Err(value_error(format!("step: expected {n} mask entries")));
        }
        let (envs, pool) = (&mut self.envs, &self.pool);
        let steps = py
            .detach(|| {
                for_each_env(envs, pool, |i, e| {
                    if mask.as_ref().is_none_or(|m| m[i]) {
                        e.step(&flat[i * dim..(i + 1) * dim]).map(Some)
                    } else {
                        Ok(None)
                    }
                })
            })
            .map_err(env_error)?;
        let mut b = Batch::new(n, self.envs[0].params().obs_dim);
        for (i, s) in steps.iter().enumerate() {
            match s {
                Some(s) => {
                    b.put(i, &s.obs);
                    b.reward[i] = s.reward;
                    b.terminated[i] = s.terminated;
                    b.truncated[i] = s.truncated;
                    b.success[i] = s.is_success;
                }
                None => {
                    b.put(i, self.envs[i].observation());
                    b.success[i] = self.envs[i].is_success();
                }
            }
        }
        Ok((
            b.obs.into_pyarray(py),
            b.achieved.into_pyarray(py),
            b.desired.into_pyarray(py),
            b.reward.into_pyarray(py),
            b.terminated.into_pyarray(py),
            b.truncated.into_pyarray(py),
            b.success.into_pyarray(py),
        ))
    }
}

/// The reward of each (achieved, desired) goal pair, rows of two K × 3
/// arrays: `-1` / `-0` (sparse) or `-d` (dense), as float32 — what the
/// environments return per step and Gymnasium-Robotics' `compute_reward`.
#[pyfunction]
fn compute_reward<'py>(
    py: Python<'py>,
    achieved: PyReadonlyArray2<'py, f64>,
    desired: PyReadonlyArray2<'py, f64>,
    reward_type: &str,
    distance_threshold: f64,
) -> PyResult<Bound<'py, PyArray1<f32>>> {
    let (a, d) = (achieved.as_array(), desired.as_array());
    if a.dim() != d.dim() || a.ncols() != 3 {
        return Err(value_error(format!(
            "compute_reward: achieved {:?} and desired {:?} must both be K × 3",
            a.shape(),
            d.shape()
        )));
    }
    let reward: RewardType = reward_type.parse().map_err(value_error)?;
    let out: Array1<f32> = a
        .rows()
        .into_iter()
        .zip(d.rows())
        .map(|(x, y)| {
            let x = [x[0], x[1], x[2]];
            let y = [y[0], y[1], y[2]];
            reward_single(&x, &y, reward, distance_threshold)
        })
        .collect();
    Ok(out.into_pyarray(py))
}

/// The module.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Env>()?;
    m.add_class::<VecEnv>()?;
    m.add_function(wrap_pyfunction!(compute_reward, m)?)?;
    Ok(())
}
