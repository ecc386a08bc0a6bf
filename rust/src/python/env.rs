//! pyo3 bindings of `QuadTrot-v0` ([`crate::task::quadtrot`]) and its vector batch
//! ([`crate::task::common::Batch`]), and what the `QuadCPG-v0` handles share with them. The Python classes in `quadgait_env.envs` convert keyword
//! types (`quadgait_env.spec.forward`) and pass the keyword dict here; it is validated once,
//! by [`quadtrot::build_config`], whose errors become `ValueError`.

use std::sync::Arc;

use numpy::{
    PyArray1, PyArray2, PyArray3, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyString};

use crate::error::Error;
use crate::physics::model::Model;
use crate::physics::state::{Data, State};
use crate::python::convert::{finite_vector_arg, key_strings, to_py_err};
use crate::render::{Camera, Renderer};
use crate::task::common::{
    read_options, Batch, Env, EpisodeOptions, EpisodeRecord, Keyword, Kind, ResetOption, Units,
    Value,
};
use crate::task::quadtrot::{
    self, QuadTrotBatch, QuadTrotConfig, QuadTrotEnv, QuadTrotStep, QuadTrotSummary, STEP_INFO_KEYS,
};

/// Reads the keyword dict of `quadgait_env.spec.forward` (values already converted to their
/// Python types) into [`Value`]s, by the kind `table` (an env's keyword table, e.g.
/// [`quadtrot::KEYWORDS`]) gives each keyword.
pub(crate) fn keyword_values(
    d: &Bound<'_, PyDict>,
    table: &[Keyword],
) -> PyResult<Vec<(String, Value)>> {
    let mut out = Vec::with_capacity(d.len());
    for (key, item) in d.iter() {
        let name: String = key.extract()?;
        let Some(k) = table.iter().find(|k| k.name == name) else {
            let names: Vec<&str> = table.iter().map(|k| k.name).collect();
            return Err(to_py_err(Error::invalid(
                &name,
                "given",
                &format!("one of the keywords {}", names.join(", ")),
            )));
        };
        let bad = |what: &str| {
            PyValueError::new_err(format!("{name} = {item} is invalid: expected {what}"))
        };
        let value = match k.kind {
            Kind::Float => Value::Float(item.extract().map_err(|_| bad("a number"))?),
            Kind::Bool => Value::Bool(item.extract().map_err(|_| bad("True or False"))?),
            Kind::Choice(_) => Value::Text(item.extract().map_err(|_| bad("a name"))?),
            Kind::Range => match item.extract::<f64>() {
                Ok(x) => Value::Float(x),
                Err(_) => {
                    let (lo, hi): (f64, f64) =
                        item.extract().map_err(|_| bad("a number or (low, high)"))?;
                    Value::Pair(lo, hi)
                }
            },
            Kind::Names => Value::Names(item.extract().map_err(|_| bad("a list of names"))?),
        };
        out.push((name, value));
    }
    Ok(out)
}

/// Builds an [`QuadTrotConfig`] from a dict of environment keywords (validated once, by
/// [`quadtrot::build_config`]; missing keywords take their default).
pub fn config_from_dict(d: &Bound<'_, PyDict>) -> PyResult<QuadTrotConfig> {
    quadtrot::build_config(&keyword_values(d, &quadtrot::KEYWORDS)?).map_err(to_py_err)
}

/// A `QuadTrot-v0` step's info dict: [`STEP_INFO_KEYS`], then `diverged`.
fn step_info<'py>(py: Python<'py>, r: &QuadTrotStep) -> PyResult<Bound<'py, PyDict>> {
    static KEYS: PyOnceLock<[Py<PyString>; STEP_INFO_KEYS.len()]> = PyOnceLock::new();
    let d = PyDict::new(py);
    for (key, value) in key_strings(py, &KEYS, &STEP_INFO_KEYS)
        .iter()
        .zip(r.info_values())
    {
        d.set_item(key.bind(py), value)?;
    }
    d.set_item(pyo3::intern!(py, "diverged"), r.diverged)?;
    Ok(d)
}

/// Adds the episode summary to `d` (the keys [`quadtrot::SUMMARY_KEYS`] lists).
pub fn add_summary(d: &Bound<'_, PyDict>, s: &QuadTrotSummary) -> PyResult<()> {
    d.set_item("fitness", s.fitness)?;
    d.set_item("fitness_balance", s.fitness_balance)?;
    d.set_item("fitness_energy", s.fitness_energy)?;
    d.set_item("fitness_weighted", s.fitness_weighted)?;
    d.set_item("mean_velocity", s.mean_velocity)?;
    d.set_item("velocity_error", s.velocity_error)?;
    d.set_item("cost_of_transport", s.cost_of_transport)?;
    d.set_item("mean_power", s.mean_power)?;
    d.set_item("target_velocity", s.target_velocity)?;
    d.set_item("simulated_time", s.simulated_time)?;
    d.set_item(
        "min_support_margin",
        s.min_support_margin.unwrap_or(f64::NAN),
    )?;
    d.set_item(
        "mean_support_margin",
        s.mean_support_margin.unwrap_or(f64::NAN),
    )?;
    d.set_item("fell", s.fell)?;
    d.set_item("diverged", s.diverged)?;
    Ok(())
}

/// The options dict of Gymnasium's `reset(options=...)` as `(name, value)` pairs, read
/// against `table` (the env's [`Env::reset_options`]): `ValueError` for a key that is not a
/// string or not in `table` (listing the allowed ones), a value that is not a real number
/// (booleans included), or one [`read_options`] refuses.
pub(crate) fn episode_options(
    options: Option<&Bound<'_, PyDict>>,
    table: &[ResetOption],
) -> PyResult<EpisodeOptions> {
    let mut given = Vec::new();
    for (key, item) in options.into_iter().flat_map(|d| d.iter()) {
        let name: String = key.extract().map_err(|_| {
            PyValueError::new_err(format!("options key {key} is invalid: expected a string"))
        })?;
        if !table.iter().any(|o| o.name == name) {
            // read_options names the allowed keys.
            given.push((name, f64::NAN));
            break;
        }
        let bad = || {
            PyValueError::new_err(format!(
                "options[{name:?}] = {item} is invalid: expected a real number"
            ))
        };
        if item.is_instance_of::<pyo3::types::PyBool>() {
            return Err(bad());
        }
        let value: f64 = item.extract().map_err(|_| bad())?;
        given.push((name, value));
    }
    read_options(table, &given).map_err(to_py_err)
}

/// A handle's `reset`: the `options` checked ([`episode_options`]; on error nothing changes),
/// then the env reset with `seed` (or continuing its generator) taking them, its observation
/// written into `obs` and returned. Shared by the `QuadTrot-v0` and `QuadCPG-v0` handles.
pub(crate) fn reset_env<'py, E: Env>(
    py: Python<'py>,
    env: &mut E,
    obs: &mut [f64],
    seed: Option<u64>,
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    env.robot_mut().next_options = episode_options(options, &env.reset_options())?;
    match seed {
        Some(s) => env.reset(s),
        None => env.reset_with_rng(),
    }
    env.observation(obs);
    Ok(PyArray1::from_slice(py, obs))
}

/// The core of a handle's `step`: `action` read as [`Env::action_dim`] finite numbers
/// (`ValueError` naming `action` otherwise, nothing simulated), the step run with the GIL
/// released, the new observation written into `obs`. Returns the step's result, the
/// observation as an array, and whether the step ended the episode.
pub(crate) fn step_env<'py, E: Env>(
    py: Python<'py>,
    env: &mut E,
    obs: &mut [f64],
    action: &Bound<'py, PyAny>,
) -> PyResult<(E::Step, Bound<'py, PyArray1<f64>>, bool)> {
    let a = finite_vector_arg(action, "action", env.action_dim())?;
    let r = py.detach(|| env.step(&a)).map_err(to_py_err)?;
    env.observation(obs);
    Ok((r, PyArray1::from_slice(py, obs), E::ended(&r)))
}

/// An RGB frame `(height, width, 3)` uint8 of the robot of `model`/`data` on the model's
/// terrain, from a camera following the trunk of `state` (the headless software renderer);
/// `renderer` is (re)made at `size = (width, height)` pixels when it has another size. Shared
/// by the `QuadTrot-v0` and `QuadCPG-v0` handles.
pub(crate) fn render_frame<'py>(
    py: Python<'py>,
    renderer: &mut Option<Renderer>,
    (width, height): (usize, usize),
    model: &Model,
    data: &Data,
    state: &State,
) -> PyResult<Bound<'py, PyArray3<u8>>> {
    if renderer
        .as_ref()
        .is_none_or(|r| r.width() != width || r.height() != height)
    {
        *renderer =
            Some(Renderer::new(width, height).map_err(|e| PyValueError::new_err(e.to_string()))?);
    }
    let renderer = renderer.as_mut().expect("created above");
    let p = state.base_position;
    let camera = Camera::follow_robot(&model.terrain, [p.x, p.y, p.z]);
    let frame = py.detach(|| renderer.render_model(&camera, model, data).to_vec());
    PyArray1::from_vec(py, frame).reshape([height, width, 3])
}

/// The `#[pymethods]` of a single-env handle `$handle` (fields `inner: $env`, `obs`,
/// `renderer`), shared by the `QuadTrot-v0` and `QuadCPG-v0` handles, then the handle's own
/// methods `$own`. `$config` reads the keyword dict into the env's configuration; `$info`
/// builds a step's info dict from its result; `$summary` adds the episode summary to a dict
/// (the `summary()` method, and the info of an episode's last step).
macro_rules! env_handle_methods {
    ($handle:ident, $env:ident, config = $config:path, info = $info:path,
     summary = $summary:path, { $($own:tt)* }) => {
        #[pymethods]
        impl $handle {
            #[new]
            fn new(config: &Bound<'_, PyDict>) -> PyResult<Self> {
                let c = $config(config)?;
                let model = c.build_model().map_err(to_py_err)?;
                let inner = $env::new(Arc::new(c), Arc::new(model)).map_err(to_py_err)?;
                Ok($handle {
                    obs: vec![0.0; Env::observation_dim(&inner)],
                    inner,
                    renderer: None,
                })
            }

            /// Resets with `seed` (or continuing the generator), the episode taking
            /// `options` (Gymnasium's `reset(options=...)`, `reset_options` lists them), and
            /// returns the observation.
            #[pyo3(signature = (seed=None, options=None))]
            fn reset<'py>(
                &mut self,
                py: Python<'py>,
                seed: Option<u64>,
                options: Option<&Bound<'py, PyDict>>,
            ) -> PyResult<Bound<'py, PyArray1<f64>>> {
                reset_env(py, &mut self.inner, &mut self.obs, seed, options)
            }

            /// Checks `options` as `reset` would (`ValueError` if it refuses them), changing
            /// nothing.
            #[pyo3(signature = (options=None))]
            fn check_reset_options(&self, options: Option<&Bound<'_, PyDict>>) -> PyResult<()> {
                episode_options(options, &self.inner.reset_options()).map(|_| ())
            }

            /// The options `reset` takes: `[(name, low, high, unit, refused)]`, `refused`
            /// the reason this configuration refuses the option, or None.
            fn reset_options(&self) -> Vec<(&'static str, f64, f64, &'static str, Option<&'static str>)> {
                self.inner
                    .reset_options()
                    .into_iter()
                    .map(|o| (o.name, o.low, o.high, o.unit, o.refused))
                    .collect()
            }

            /// What the episode's reset took as given instead of drawing (its options and
            /// curriculum level), `{name: value}` (for pickling, with `episode_record`).
            fn episode_options(&self) -> Vec<(&'static str, f64)> {
                crate::task::common::option_values(
                    &self.inner.reset_options(),
                    &self.inner.robot().options,
                )
            }

            /// The privileged vector of the current state (`None` when the env makes none).
            fn privileged<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
                let n = self.inner.privileged_dim();
                (n > 0).then(|| {
                    let mut out = vec![0.0; n];
                    self.inner.privileged(&mut out);
                    PyArray1::from_vec(py, out)
                })
            }

            /// One env step (a decision of `QuadTrot-v0`, a control step of `QuadCPG-v0`):
            /// `(obs, reward, terminated, truncated, info)`.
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
                let info = $info(py, &r)?;
                if ended {
                    $summary(&info, &self.inner.summary())?;
                }
                Ok((obs, r.reward, r.terminated, r.truncated, info))
            }

            /// The episode summary so far.
            fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
                let d = PyDict::new(py);
                $summary(&d, &self.inner.summary())?;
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

            /// An RGB frame (height, width, 3) uint8 of the robot on the model's terrain from
            /// a camera following the trunk, drawn by the headless software renderer (no GPU,
            /// display or OpenGL).
            fn render<'py>(
                &mut self,
                py: Python<'py>,
                width: usize,
                height: usize,
            ) -> PyResult<Bound<'py, PyArray3<u8>>> {
                let inner = &self.inner;
                let (model, data, state) = (inner.model(), inner.data(), inner.state());
                render_frame(py, &mut self.renderer, (width, height), model, data, state)
            }

            /// An independent copy, mid-episode included (`copy.deepcopy`).
            fn copy(&self) -> $handle {
                $handle {
                    inner: self.inner.clone(),
                    obs: self.obs.clone(),
                    renderer: None,
                }
            }

            /// The record that rebuilds this episode (for pickling): `(seed bytes (32),
            /// stream, word position as (high, low) 64-bit halves, actions)`.
            fn episode_record(&self) -> (Vec<u8>, u64, (u64, u64), Vec<f64>) {
                record_tuple(&self.inner.episode_record())
            }

            /// Rebuilds the episode of `episode_record` and `episode_options` (a handle of
            /// the same configuration).
            #[pyo3(signature = (seed, stream, word_pos, actions, options=None))]
            fn replay(
                &mut self,
                py: Python<'_>,
                seed: Vec<u8>,
                stream: u64,
                word_pos: (u64, u64),
                actions: Vec<f64>,
                options: Option<&Bound<'_, PyDict>>,
            ) -> PyResult<()> {
                let mut record = record_from_tuple(seed, stream, word_pos, actions)?;
                record.options = episode_options(options, &self.inner.reset_options())?;
                let inner = &mut self.inner;
                py.detach(|| inner.replay(&record)).map_err(to_py_err)?;
                self.inner.observation(&mut self.obs);
                Ok(())
            }

            /// Robot state `(q, v)` (layouts of `Simulator`).
            fn qv<'py>(
                &self,
                py: Python<'py>,
            ) -> (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>) {
                let s = self.inner.state();
                (
                    PyArray1::from_slice(py, &s.q()),
                    PyArray1::from_slice(py, &s.v()),
                )
            }

            $($own)*
        }
    };
}
pub(crate) use env_handle_methods;

/// The `#[pymethods]` of a native batch handle `$handle` (field `inner: Batch<E>`), shared
/// by the `QuadTrot-v0` and `QuadCPG-v0` batches. `$config` reads the keyword dict into the
/// configuration, `$make(config, num_envs, num_threads)` builds the batch, `$row` gives a
/// step result's `terms` row (`$width` numbers) and `$summary` adds an episode summary to a
/// dict.
macro_rules! batch_handle_methods {
    ($handle:ident, config = $config:path, make = $make:path, row = $row:path,
     width = $width:expr, summary = $summary:path) => {
        #[pymethods]
        impl $handle {
            #[new]
            fn new(
                config: &Bound<'_, PyDict>,
                num_envs: usize,
                num_threads: usize,
            ) -> PyResult<Self> {
                let c = $config(config)?;
                let inner = $make(c, num_envs, num_threads).map_err(to_py_err)?;
                Ok($handle { inner })
            }

            /// Resets every sub-env (seeds: one per sub-env, or None) and returns the
            /// observations.
            #[pyo3(signature = (seeds=None))]
            fn reset<'py>(
                &mut self,
                py: Python<'py>,
                seeds: Option<Vec<u64>>,
            ) -> PyResult<Bound<'py, PyArray2<f64>>> {
                let inner = &mut self.inner;
                py.detach(|| inner.reset(seeds.as_deref()))
                    .map_err(to_py_err)?;
                observations(py, &self.inner)
            }

            /// Steps every sub-env with its row of `actions` (C-contiguous float64 (n, k),
            /// read without copying); returns `(obs (n, observation_dim), rewards,
            /// terminated, truncated, terms, was_reset)`, where the rows of `terms` are the
            /// env's step info keys in order (flags as 0/1), then `diverged` as 0/1.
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
                let slice = batch_actions(&self.inner, &actions)?;
                let inner = &mut self.inner;
                py.detach(|| inner.step(slice)).map_err(to_py_err)?;
                let r = &self.inner.results;
                let rewards: Vec<f64> = r.iter().map(|x| x.reward).collect();
                let terminated: Vec<bool> = r.iter().map(|x| x.terminated).collect();
                let truncated: Vec<bool> = r.iter().map(|x| x.truncated).collect();
                let terms: Vec<f64> = r.iter().flat_map($row).collect();
                Ok((
                    observations(py, &self.inner)?,
                    PyArray1::from_vec(py, rewards),
                    PyArray1::from_vec(py, terminated),
                    PyArray1::from_vec(py, truncated),
                    PyArray1::from_vec(py, terms).reshape([r.len(), $width])?,
                    PyArray1::from_slice(py, &self.inner.was_reset),
                ))
            }

            /// The privileged vectors of the last reset or step, `(n, privileged_dim)` (no
            /// columns when the env makes none).
            fn privileged<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
                let (n, p) = (self.inner.len(), self.inner.privileged_dim());
                PyArray1::from_slice(py, &self.inner.privileged).reshape([n, p])
            }

            /// Same-step reset of the sub-envs whose episode just ended: `(obs,
            /// reset_mask)`.
            #[allow(clippy::type_complexity)]
            fn reset_finished<'py>(
                &mut self,
                py: Python<'py>,
            ) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyArray1<bool>>)> {
                let mask = self.inner.reset_finished();
                Ok((observations(py, &self.inner)?, PyArray1::from_vec(py, mask)))
            }

            /// The episode summary of sub-env `i` (valid right after its episode ended).
            fn summary<'py>(&self, py: Python<'py>, i: usize) -> PyResult<Bound<'py, PyDict>> {
                let s = self.inner.summaries.get(i).ok_or_else(|| {
                    PyValueError::new_err(format!(
                        "i = {i} is invalid: expected 0..{}",
                        self.inner.len()
                    ))
                })?;
                let d = PyDict::new(py);
                $summary(&d, s)?;
                Ok(d)
            }
        }
    };
}
pub(crate) use batch_handle_methods;

/// A batch's observations as an `(n, observation_dim)` array.
pub(crate) fn observations<'py, E: Env>(
    py: Python<'py>,
    batch: &Batch<E>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let (n, d) = (batch.len(), batch.observation_dim());
    PyArray1::from_slice(py, &batch.observations).reshape([n, d])
}

/// `actions` as the batch's row-major `(n, action_dim)` slice (`ValueError` for another
/// shape or a non-contiguous array).
pub(crate) fn batch_actions<'a, E: Env>(
    batch: &Batch<E>,
    actions: &'a PyReadonlyArray2<'_, f64>,
) -> PyResult<&'a [f64]> {
    let (n, k) = (batch.len(), batch.action_dim());
    if actions.shape() != [n, k] {
        return Err(PyValueError::new_err(format!(
            "actions must have shape ({n}, {k}), got {:?}",
            actions.shape()
        )));
    }
    actions
        .as_slice()
        .map_err(|_| PyValueError::new_err("actions must be C-contiguous float64"))
}

/// An episode record as the handles' `episode_record` returns it.
pub(crate) fn record_tuple(r: &EpisodeRecord) -> (Vec<u8>, u64, (u64, u64), Vec<f64>) {
    (
        r.seed.to_vec(),
        r.stream,
        ((r.word_pos >> 64) as u64, r.word_pos as u64),
        r.actions.clone(),
    )
}

/// The record of the handles' `replay` arguments (normalised actions; `ValueError` for a
/// seed of another length than 32 bytes or a non-finite action).
pub(crate) fn record_from_tuple(
    seed: Vec<u8>,
    stream: u64,
    word_pos: (u64, u64),
    actions: Vec<f64>,
) -> PyResult<EpisodeRecord> {
    let seed: [u8; 32] = seed
        .try_into()
        .map_err(|_| PyValueError::new_err("seed must be 32 bytes"))?;
    crate::error::check_finite("actions", &actions).map_err(to_py_err)?;
    Ok(EpisodeRecord {
        seed,
        stream,
        word_pos: ((word_pos.0 as u128) << 64) | word_pos.1 as u128,
        actions,
        units: Units::Normalized,
        options: EpisodeOptions::default(),
    })
}

/// One `QuadTrot-v0` environment (see `quadgait_env.QuadTrotEnv`).
#[pyclass(module = "quadgait_env._core")]
pub struct EnvCoreHandle {
    inner: QuadTrotEnv,
    obs: Vec<f64>,
    renderer: Option<Renderer>,
}

env_handle_methods!(
    EnvCoreHandle,
    QuadTrotEnv,
    config = config_from_dict,
    info = step_info,
    summary = add_summary,
    {
        /// World placements of the 17 bodies, (17, 12): row `b` is body `b`'s 3×4 `[R | p]`
        /// (world_R_body, position in m), row-major.
        fn body_placements<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
            let data = self.inner.data();
            let mut flat = Vec::with_capacity(17 * 12);
            for p in &data.world_placement {
                for r in 0..3 {
                    flat.extend_from_slice(&[
                        p.rot[(r, 0)],
                        p.rot[(r, 1)],
                        p.rot[(r, 2)],
                        p.trans[r],
                    ]);
                }
            }
            PyArray1::from_vec(py, flat).reshape([17, 12])
        }
    }
);

/// A `QuadTrot-v0` step's `terms` row: [`STEP_INFO_KEYS`] in order, then `diverged` as 0/1.
fn terms_row(x: &QuadTrotStep) -> [f64; STEP_INFO_KEYS.len() + 1] {
    let mut row = [0.0; STEP_INFO_KEYS.len() + 1];
    row[..STEP_INFO_KEYS.len()].copy_from_slice(&x.info_values());
    row[STEP_INFO_KEYS.len()] = if x.diverged { 1.0 } else { 0.0 };
    row
}

/// N environments stepped in parallel in Rust with the GIL released (see
/// `quadgait_env.vector.QuadTrotVectorEnv`).
#[pyclass(module = "quadgait_env._core")]
pub struct BatchHandle {
    inner: QuadTrotBatch,
}

batch_handle_methods!(
    BatchHandle,
    config = config_from_dict,
    make = QuadTrotBatch::new,
    row = terms_row,
    width = STEP_INFO_KEYS.len() + 1,
    summary = add_summary
);

/// The physics backend: `"off"` (scalar) or the instruction set of the SIMD lanes
/// (`"baseline"`, `"avx2"`, `"avx512"`), from the environment variable `QUADGAIT_SIMD`
/// (`auto`, the default, picks AVX2 where the CPU has it), and the environments a batch steps
/// per lane group (1: each alone, as with `off` or `QUADGAIT_LAYOUT=legs`). Every backend and
/// layout gives the same bits.
///
/// Raises:
///     ValueError: `QUADGAIT_SIMD` names no backend, or one this CPU lacks, or
///         `QUADGAIT_LAYOUT` is not `auto`, `envs` or `legs`.
#[pyfunction]
fn simd_backend() -> PyResult<(&'static str, usize)> {
    let simd = crate::physics::lanes::simd_backend().map_err(to_py_err)?;
    let batches = crate::physics::lanes::backend().map_err(to_py_err)?;
    Ok((simd.name(), batches.width()))
}

/// Registers the env classes and functions in the native module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<EnvCoreHandle>()?;
    m.add_class::<BatchHandle>()?;
    m.add_function(wrap_pyfunction!(simd_backend, m)?)?;
    Ok(())
}
