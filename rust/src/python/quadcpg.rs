//! pyo3 bindings of `QuadCPG-v0` ([`crate::task::quadcpg`]): the keyword table, the
//! validation and derived sizes of a configuration, the open-loop action, one environment
//! ([`QuadCpgHandle`]) and the native batch ([`QuadCpgBatchHandle`]). The Python classes
//! in `quadgait_env.envs.quadcpg` and `.quadcpg_vector` wrap them.

use std::sync::Arc;

use numpy::{
    PyArray1, PyArray2, PyArray3, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::python::convert::to_py_err;
use crate::python::env::{keyword_values, render_frame, reset_env, step_env};
use crate::python::spec::keyword_list;
use crate::render::Renderer;
use crate::task::quadcpg::batch::{new_batch, CpgBatch};
use crate::task::quadcpg::env::{CpgStep, CpgSummary, QuadCpgEnv};
use crate::task::quadcpg::{action, observation, spec, QuadCpgConfig};

/// The per-step info keys, in the order of the batch's `terms` columns (`fell` as 0/1).
pub const STEP_INFO_KEYS: [&str; 14] = [
    "reward_tracking",
    "reward_energy",
    "reward_balance",
    "reward_alive",
    "reward_fall",
    "x_position",
    "x_velocity",
    "yaw_rate",
    "tracking_velocity",
    "tracking_yaw_rate",
    "command_velocity",
    "command_yaw_rate",
    "energy",
    "fell",
];

/// The episode-summary keys added to the info of an episode's last step.
pub const SUMMARY_KEYS: [&str; 7] = [
    "episode_mean_velocity",
    "episode_velocity_error",
    "episode_speed_error",
    "episode_yaw_rate_error",
    "episode_cost_of_transport",
    "episode_energy",
    "episode_time",
];

fn config_from_dict(d: &Bound<'_, PyDict>) -> PyResult<QuadCpgConfig> {
    spec::build_config(&keyword_values(d, &spec::KEYWORDS)?).map_err(to_py_err)
}

fn terms(r: &CpgStep) -> [f64; 14] {
    [
        r.reward_tracking,
        r.reward_energy,
        r.reward_balance,
        r.reward_alive,
        r.reward_fall,
        r.x_position,
        r.x_velocity,
        r.yaw_rate,
        r.tracking_velocity,
        r.tracking_yaw_rate,
        r.command.0,
        r.command.1,
        r.energy,
        if r.fell { 1.0 } else { 0.0 },
    ]
}

fn summary_values(s: &CpgSummary) -> [f64; 7] {
    [
        s.mean_velocity,
        s.velocity_error,
        s.speed_error,
        s.yaw_rate_error,
        s.cost_of_transport,
        s.energy,
        s.time,
    ]
}

fn add_summary(d: &Bound<'_, PyDict>, s: &CpgSummary) -> PyResult<()> {
    for (key, value) in SUMMARY_KEYS.iter().zip(summary_values(s)) {
        d.set_item(*key, value)?;
    }
    Ok(())
}

/// Validates `QuadCPG-v0` keywords and returns the derived values: `control_steps`,
/// `episode_steps`, `control_interval` (s), `action_dim`, `observation_dim`,
/// `observation_layout` [(name, size)], `observation_low`, `observation_high`, and the reward
/// bounds `r_min`, `r_max` of a control step.
#[pyfunction]
fn quadcpg_check_config<'py>(
    py: Python<'py>,
    config: &Bound<'py, PyDict>,
) -> PyResult<Bound<'py, PyDict>> {
    let c = config_from_dict(config)?;
    let d = PyDict::new(py);
    d.set_item("control_steps", c.control_steps)?;
    d.set_item("episode_steps", c.episode_steps)?;
    d.set_item("control_interval", c.control_interval())?;
    d.set_item("action_dim", c.action_dim())?;
    d.set_item("observation_dim", c.observation_dim())?;
    d.set_item("observation_layout", observation::layout(&c))?;
    let (low, high) = observation::bounds(&c);
    d.set_item("observation_low", low)?;
    d.set_item("observation_high", high)?;
    let (r_min, r_max) = c.weights.bounds(c.control_interval());
    d.set_item("r_min", r_min)?;
    d.set_item("r_max", r_max)?;
    Ok(d)
}

/// The constant normalised action of an open-loop gait for the keywords `config`: every leg
/// at `frequency` (Hz), `step_length` (m), `step_height` (m), residual 0.
#[pyfunction]
fn quadcpg_open_loop_action(
    config: &Bound<'_, PyDict>,
    frequency: f64,
    step_length: f64,
    step_height: f64,
) -> PyResult<Vec<f64>> {
    let c = config_from_dict(config)?;
    action::open_loop_action(&c, frequency, step_length, step_height).map_err(to_py_err)
}

/// One `QuadCPG-v0` environment (see `quadgait_env.envs.quadcpg.QuadCPGEnv`).
#[pyclass(module = "quadgait_env._core")]
pub struct QuadCpgHandle {
    inner: QuadCpgEnv,
    obs: Vec<f64>,
    renderer: Option<Renderer>,
}

#[pymethods]
impl QuadCpgHandle {
    #[new]
    fn new(config: &Bound<'_, PyDict>) -> PyResult<Self> {
        let c = config_from_dict(config)?;
        let model = c.build_model().map_err(to_py_err)?;
        let n = c.observation_dim();
        let inner = QuadCpgEnv::new(Arc::new(c), Arc::new(model)).map_err(to_py_err)?;
        Ok(QuadCpgHandle {
            inner,
            obs: vec![0.0; n],
            renderer: None,
        })
    }

    /// Resets with `seed` (or continuing the generator) and returns the observation.
    #[pyo3(signature = (seed=None))]
    fn reset<'py>(&mut self, py: Python<'py>, seed: Option<u64>) -> Bound<'py, PyArray1<f64>> {
        reset_env(py, &mut self.inner, &mut self.obs, seed)
    }

    /// One control step: `(obs, reward, terminated, truncated, info)`.
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: &Bound<'py, PyAny>,
    ) -> PyResult<(
        Bound<'py, PyArray1<f64>>,
        f64,
        bool,
        bool,
        Bound<'py, PyDict>,
    )> {
        let (r, obs, ended) = step_env(py, &mut self.inner, &mut self.obs, action)?;
        let info = PyDict::new(py);
        for (key, value) in STEP_INFO_KEYS.iter().zip(terms(&r)) {
            if *key == "fell" {
                info.set_item(*key, r.fell)?;
            } else {
                info.set_item(*key, value)?;
            }
        }
        info.set_item("diverged", r.diverged)?;
        if ended {
            add_summary(&info, &self.inner.summary())?;
        }
        Ok((obs, r.reward, r.terminated, r.truncated, info))
    }

    /// The episode summary so far (the `episode_*` keys).
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        add_summary(&d, &self.inner.summary())?;
        d.set_item("fell", self.inner.summary().fell)?;
        Ok(d)
    }

    /// Whether the episode ended.
    #[getter]
    fn done(&self) -> bool {
        self.inner.is_done()
    }

    /// Simulated time of the robot state, s.
    #[getter]
    fn time(&self) -> f64 {
        self.inner.state().time
    }

    /// An RGB frame (height, width, 3) uint8 of the robot on the model's terrain from a camera
    /// following the trunk (the headless software renderer of `QuadTrot-v0`).
    fn render<'py>(
        &mut self,
        py: Python<'py>,
        width: usize,
        height: usize,
    ) -> PyResult<Bound<'py, PyArray3<u8>>> {
        let (model, data, state) = (self.inner.model(), self.inner.data(), self.inner.state());
        render_frame(py, &mut self.renderer, (width, height), model, data, state)
    }

    /// An independent copy, mid-episode included (`copy.deepcopy`).
    fn copy(&self) -> QuadCpgHandle {
        QuadCpgHandle {
            inner: self.inner.clone(),
            obs: self.obs.clone(),
            renderer: None,
        }
    }

    /// Robot state `(q, v)` (layouts of `Simulator`).
    fn qv<'py>(&self, py: Python<'py>) -> (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>) {
        let s = self.inner.state();
        (
            PyArray1::from_slice(py, &s.q()),
            PyArray1::from_slice(py, &s.v()),
        )
    }
}

/// N `QuadCPG-v0` environments stepped in parallel in Rust with the GIL released (see
/// `quadgait_env.envs.quadcpg_vector.QuadCPGVectorEnv`).
#[pyclass(module = "quadgait_env._core")]
pub struct QuadCpgBatchHandle {
    inner: CpgBatch,
}

#[pymethods]
impl QuadCpgBatchHandle {
    #[new]
    fn new(config: &Bound<'_, PyDict>, num_envs: usize, num_threads: usize) -> PyResult<Self> {
        let c = config_from_dict(config)?;
        let inner = new_batch(c, num_envs, num_threads).map_err(to_py_err)?;
        Ok(QuadCpgBatchHandle { inner })
    }

    /// Resets every sub-env (seeds: one per sub-env, or None) and returns the observations.
    #[pyo3(signature = (seeds=None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seeds: Option<Vec<u64>>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let inner = &mut self.inner;
        py.detach(|| inner.reset(seeds.as_deref()))
            .map_err(to_py_err)?;
        let (n, d) = (self.inner.len(), self.inner.observation_dim());
        PyArray1::from_slice(py, &self.inner.observations).reshape([n, d])
    }

    /// Steps every sub-env with its row of `actions` (C-contiguous float64 (n, k)); returns
    /// `(obs, rewards, terminated, truncated, terms, was_reset)`, where the rows of `terms`
    /// (n, 15) are `QUADCPG_STEP_INFO_KEYS` in order (`fell` as 0/1), then `diverged` as 0/1.
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<(
        Bound<'py, PyArray2<f64>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray2<f64>>,
        Bound<'py, PyArray1<bool>>,
    )> {
        let (n, k) = (self.inner.len(), self.inner.action_dim());
        if actions.shape() != [n, k] {
            return Err(PyValueError::new_err(format!(
                "actions must have shape ({n}, {k}), got {:?}",
                actions.shape()
            )));
        }
        let slice = actions
            .as_slice()
            .map_err(|_| PyValueError::new_err("actions must be C-contiguous float64"))?;
        let inner = &mut self.inner;
        py.detach(|| inner.step(slice)).map_err(to_py_err)?;
        let r = &self.inner.results;
        let rewards: Vec<f64> = r.iter().map(|x| x.reward).collect();
        let terminated: Vec<bool> = r.iter().map(|x| x.terminated).collect();
        let truncated: Vec<bool> = r.iter().map(|x| x.truncated).collect();
        let width = STEP_INFO_KEYS.len() + 1;
        let columns: Vec<f64> = r
            .iter()
            .flat_map(|x| {
                terms(x)
                    .into_iter()
                    .chain([if x.diverged { 1.0 } else { 0.0 }])
            })
            .collect();
        let d = self.inner.observation_dim();
        Ok((
            PyArray1::from_slice(py, &self.inner.observations).reshape([n, d])?,
            PyArray1::from_vec(py, rewards),
            PyArray1::from_vec(py, terminated),
            PyArray1::from_vec(py, truncated),
            PyArray1::from_vec(py, columns).reshape([n, width])?,
            PyArray1::from_slice(py, &self.inner.was_reset),
        ))
    }

    /// Same-step reset of the sub-envs whose episode just ended: `(obs, reset_mask)`.
    #[allow(clippy::type_complexity)]
    fn reset_finished<'py>(
        &mut self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyArray1<bool>>)> {
        let mask = self.inner.reset_finished();
        let (n, d) = (self.inner.len(), self.inner.observation_dim());
        Ok((
            PyArray1::from_slice(py, &self.inner.observations).reshape([n, d])?,
            PyArray1::from_vec(py, mask),
        ))
    }

    /// The episode summary of sub-env `i` (valid right after its episode ended): the
    /// `episode_*` keys.
    fn summary<'py>(&self, py: Python<'py>, i: usize) -> PyResult<Bound<'py, PyDict>> {
        let s = self.inner.summaries.get(i).ok_or_else(|| {
            PyValueError::new_err(format!(
                "i = {i} is invalid: expected 0..{}",
                self.inner.len()
            ))
        })?;
        let d = PyDict::new(py);
        add_summary(&d, s)?;
        Ok(d)
    }
}

/// Registers the `QuadCPG-v0` classes, functions and tables in the native module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<QuadCpgHandle>()?;
    m.add_class::<QuadCpgBatchHandle>()?;
    m.add_function(wrap_pyfunction!(quadcpg_check_config, m)?)?;
    m.add_function(wrap_pyfunction!(quadcpg_open_loop_action, m)?)?;
    m.add("QUADCPG_KEYWORDS", keyword_list(m.py(), &spec::KEYWORDS)?)?;
    m.add("QUADCPG_STEP_INFO_KEYS", STEP_INFO_KEYS.to_vec())?;
    m.add("QUADCPG_SUMMARY_KEYS", SUMMARY_KEYS.to_vec())?;
    Ok(())
}
