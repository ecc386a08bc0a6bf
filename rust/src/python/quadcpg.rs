//! pyo3 bindings of `QuadCPG-v0` ([`crate::task::quadcpg`]): the keyword table, the
//! validation and derived sizes of a configuration, the open-loop action, one environment
//! ([`QuadCpgHandle`]) and the native batch ([`QuadCpgBatchHandle`]). The Python classes
//! in `quadgait_env.envs.quadcpg` and `.quadcpg_vector` wrap them.

use std::sync::Arc;

use numpy::{PyArray1, PyArray2, PyArray3, PyArrayMethods, PyReadonlyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyString};

use crate::python::convert::{key_strings, to_py_err};
use crate::python::env::{
    batch_actions, batch_handle_methods, env_handle_methods, episode_options, keyword_values,
    observations, record_from_tuple, record_tuple, render_frame, reset_env, step_env,
};
use crate::python::spec::keyword_list;
use crate::render::Renderer;
use crate::task::common::Env;
use crate::task::quadcpg::{
    self, QuadCpgBatch, QuadCpgConfig, QuadCpgEnv, QuadCpgStep, QuadCpgSummary, STEP_INFO_KEYS,
    SUMMARY_KEYS,
};

/// Builds a [`QuadCpgConfig`] from a dict of `QuadCPG-v0` keywords (validated once, by
/// [`quadcpg::build_config`]; missing keywords take their default).
pub(crate) fn config_from_dict(d: &Bound<'_, PyDict>) -> PyResult<QuadCpgConfig> {
    quadcpg::build_config(&keyword_values(d, &quadcpg::KEYWORDS)?).map_err(to_py_err)
}

fn add_summary(d: &Bound<'_, PyDict>, s: &QuadCpgSummary) -> PyResult<()> {
    for (key, value) in SUMMARY_KEYS.iter().zip(s.values()) {
        d.set_item(*key, value)?;
    }
    Ok(())
}

/// Validates `QuadCPG-v0` keywords and returns the derived values: `control_steps`,
/// `episode_steps`, `control_interval` (s), `action_dim`, `observation_dim`,
/// `observation_layout` [(name, size)], `observation_low`, `observation_high`,
/// `privileged_dim` and `privileged_layout` [(name, size)] (0 and empty without
/// `privileged_obs`), and the reward bounds `r_min`, `r_max` of a control step.
#[pyfunction]
fn quadcpg_check_config<'py>(
    py: Python<'py>,
    config: &Bound<'py, PyDict>,
) -> PyResult<Bound<'py, PyDict>> {
    let c = config_from_dict(config)?;
    let d = PyDict::new(py);
    d.set_item("control_steps", c.physics_steps)?;
    d.set_item("episode_steps", c.episode_steps)?;
    d.set_item("control_interval", c.control_interval())?;
    d.set_item("action_dim", c.action_dim())?;
    d.set_item("observation_dim", quadcpg::observation_dim(&c))?;
    d.set_item("observation_layout", quadcpg::observation_layout(&c))?;
    let (low, high) = quadcpg::observation_bounds(&c);
    d.set_item("observation_low", low)?;
    d.set_item("observation_high", high)?;
    d.set_item("privileged_dim", quadcpg::privileged_dim(&c))?;
    d.set_item("privileged_layout", quadcpg::privileged_layout(&c))?;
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
    quadcpg::open_loop_action(&c, frequency, step_length, step_height).map_err(to_py_err)
}

/// A step's info dict: [`STEP_INFO_KEYS`] (`fell` as a flag), then `diverged`.
fn step_info<'py>(py: Python<'py>, r: &QuadCpgStep) -> PyResult<Bound<'py, PyDict>> {
    static KEYS: PyOnceLock<[Py<PyString>; STEP_INFO_KEYS.len()]> = PyOnceLock::new();
    let info = PyDict::new(py);
    let keys = key_strings(py, &KEYS, &STEP_INFO_KEYS);
    for ((name, key), value) in STEP_INFO_KEYS.iter().zip(keys).zip(r.info_values()) {
        if *name == "fell" {
            info.set_item(key.bind(py), r.fell)?;
        } else {
            info.set_item(key.bind(py), value)?;
        }
    }
    info.set_item(pyo3::intern!(py, "diverged"), r.diverged)?;
    Ok(info)
}

/// A single env's summary: [`SUMMARY_KEYS`], then `fell`.
fn add_summary_and_fell(d: &Bound<'_, PyDict>, s: &QuadCpgSummary) -> PyResult<()> {
    add_summary(d, s)?;
    d.set_item("fell", s.fell)
}

/// A batch step's `terms` row: [`STEP_INFO_KEYS`] in order (`fell` as 0/1), then `diverged`
/// as 0/1.
fn terms_row(r: &QuadCpgStep) -> [f64; STEP_INFO_KEYS.len() + 1] {
    let mut row = [0.0; STEP_INFO_KEYS.len() + 1];
    row[..STEP_INFO_KEYS.len()].copy_from_slice(&r.info_values());
    row[STEP_INFO_KEYS.len()] = if r.diverged { 1.0 } else { 0.0 };
    row
}

/// One `QuadCPG-v0` environment (see `quadgait_env.envs.quadcpg.QuadCPGEnv`).
#[pyclass(module = "quadgait_env._core")]
pub struct QuadCpgHandle {
    inner: QuadCpgEnv,
    obs: Vec<f64>,
    renderer: Option<Renderer>,
}

env_handle_methods!(
    QuadCpgHandle,
    QuadCpgEnv,
    config = config_from_dict,
    info = step_info,
    summary = add_summary_and_fell,
    {
        /// The episode's curriculum level (0 without a curriculum).
        #[getter]
        fn level(&self) -> usize {
            self.inner.level()
        }
    }
);

/// N `QuadCPG-v0` environments stepped in parallel in Rust with the GIL released (see
/// `quadgait_env.envs.quadcpg_vector.QuadCPGVectorEnv`); the rows of `step`'s `terms` (n, 18)
/// are `QUADCPG_STEP_INFO_KEYS` in order (`fell` as 0/1), then `diverged` as 0/1.
#[pyclass(module = "quadgait_env._core")]
pub struct QuadCpgBatchHandle {
    inner: QuadCpgBatch,
}

batch_handle_methods!(
    QuadCpgBatchHandle,
    config = config_from_dict,
    make = QuadCpgBatch::new,
    row = terms_row,
    width = STEP_INFO_KEYS.len() + 1,
    summary = add_summary
);

/// Registers the `QuadCPG-v0` classes, functions and tables in the native module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<QuadCpgHandle>()?;
    m.add_class::<QuadCpgBatchHandle>()?;
    m.add_function(wrap_pyfunction!(quadcpg_check_config, m)?)?;
    m.add_function(wrap_pyfunction!(quadcpg_open_loop_action, m)?)?;
    m.add(
        "QUADCPG_KEYWORDS",
        keyword_list(m.py(), &quadcpg::KEYWORDS)?,
    )?;
    m.add("QUADCPG_STEP_INFO_KEYS", STEP_INFO_KEYS.to_vec())?;
    m.add("QUADCPG_SUMMARY_KEYS", SUMMARY_KEYS.to_vec())?;
    Ok(())
}
