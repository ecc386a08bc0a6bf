//! pyo3 bindings of the closed-loop walk ([`crate::gait::closed_loop`]): `quadgait_env._core.simulate` and
//! its `Rollout` record. Every argument is validated before anything is simulated; errors
//! name the parameter and its allowed range (`ValueError`). The run itself releases the GIL.

use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::gait::closed_loop::{
    simulate as run, thesis_params, FallCriterion, ParamChange, Rollout as RustRollout, WalkConfig,
};
use crate::gait::cpg::CpgParams;
use crate::gait::cpg::Gait;
use crate::physics::model::{Model, ModelParams};
use crate::python::convert::to_py_err;

/// CPG parameters settable by name (keyword arguments and `changes` entries).
const CPG_FIELDS: [&str; 8] = [
    "step_height",
    "step_size",
    "step_frequency",
    "duty_factor",
    "stance_height",
    "foot_spread",
    "coupling",
    "amplitude_gain",
];

/// The field of `params` called `name` (one of [`CPG_FIELDS`]).
fn field<'a>(params: &'a mut CpgParams, name: &str) -> Option<&'a mut f64> {
    Some(match name {
        "step_height" => &mut params.step_height,
        "step_size" => &mut params.step_size,
        "step_frequency" => &mut params.step_frequency,
        "duty_factor" => &mut params.duty_factor,
        "stance_height" => &mut params.stance_height,
        "foot_spread" => &mut params.foot_spread,
        "coupling" => &mut params.coupling,
        "amplitude_gain" => &mut params.amplitude_gain,
        _ => return None,
    })
}

/// Reads `changes`: a sequence of `(time, {name: value})` pairs, each applied on top of the
/// parameters in force before it.
fn parse_changes(obj: &Bound<'_, PyAny>, mut params: CpgParams) -> PyResult<Vec<ParamChange>> {
    let mut out = Vec::new();
    for (i, item) in obj.try_iter()?.enumerate() {
        let (time, values): (f64, Bound<'_, PyDict>) = item?.extract().map_err(|_| {
            PyValueError::new_err(format!(
                "changes[{i}] is invalid: expected a (time, dict) pair, e.g. \
                 (8.0, {{\"step_frequency\": 1.2}})"
            ))
        })?;
        for (key, value) in values.iter() {
            let key: String = key.extract()?;
            let slot = field(&mut params, &key).ok_or_else(|| {
                PyValueError::new_err(format!(
                    "changes[{i}] sets {key:?}: expected names from {}",
                    CPG_FIELDS.join(", ")
                ))
            })?;
            *slot = value.extract().map_err(|_| {
                PyValueError::new_err(format!("changes[{i}].{key} = {value} is not a number"))
            })?;
        }
        out.push(ParamChange { time, params });
    }
    Ok(out)
}

fn parse_gait(name: &str, value: &str) -> PyResult<Gait> {
    value.parse().map_err(|_| {
        PyValueError::new_err(format!(
            "{name} = {value:?} is invalid: expected 'crawl' (or 'walk'), 'trot', 'pace' or 'bound'"
        ))
    })
}

/// Flattens `rows` of `N` values each into a numpy array of shape `(len, *shape)`.
fn array<'py, T: numpy::Element + Copy, const N: usize>(
    py: Python<'py>,
    rows: &[[T; N]],
    shape: &[usize],
) -> PyResult<Py<PyAny>> {
    let flat: Vec<T> = rows.iter().flatten().copied().collect();
    let mut dims = vec![rows.len()];
    dims.extend_from_slice(shape);
    Ok(PyArray1::from_vec(py, flat)
        .reshape(dims)?
        .into_any()
        .unbind())
}

fn nested<'py, const N: usize>(py: Python<'py>, rows: &[[[f64; 3]; N]]) -> PyResult<Py<PyAny>> {
    let flat: Vec<[f64; 3]> = rows.iter().flatten().copied().collect();
    let flat: Vec<f64> = flat.iter().flatten().copied().collect();
    Ok(PyArray1::from_vec(py, flat)
        .reshape([rows.len(), N, 3])?
        .into_any()
        .unbind())
}

/// The record of one `simulate` run (see the `.pyi` stub for every field).
#[pyclass(frozen, module = "quadgait_env._core")]
struct Rollout {
    #[pyo3(get)]
    time: Py<PyAny>,
    #[pyo3(get)]
    base_position: Py<PyAny>,
    #[pyo3(get)]
    roll_pitch_yaw: Py<PyAny>,
    #[pyo3(get)]
    base_velocity: Py<PyAny>,
    #[pyo3(get)]
    toe_target: Py<PyAny>,
    #[pyo3(get)]
    toe_hip: Py<PyAny>,
    #[pyo3(get)]
    toe_world: Py<PyAny>,
    #[pyo3(get)]
    joint_angle: Py<PyAny>,
    #[pyo3(get)]
    joint_reference: Py<PyAny>,
    #[pyo3(get)]
    joint_torque: Py<PyAny>,
    #[pyo3(get)]
    joint_power: Py<PyAny>,
    #[pyo3(get)]
    foot_force: Py<PyAny>,
    #[pyo3(get)]
    body_contact_force: Py<PyAny>,
    #[pyo3(get)]
    aid_torque: Py<PyAny>,
    #[pyo3(get)]
    phase: Py<PyAny>,
    #[pyo3(get)]
    phase_error: Py<PyAny>,
    #[pyo3(get)]
    in_swing: Py<PyAny>,
    #[pyo3(get)]
    clamped: Py<PyAny>,
    #[pyo3(get)]
    fell: bool,
    #[pyo3(get)]
    fall_time: Option<f64>,
    #[pyo3(get)]
    diverged: bool,
    #[pyo3(get)]
    params: Py<PyDict>,
    samples: usize,
}

impl Rollout {
    fn new(py: Python<'_>, r: &RustRollout, params: Py<PyDict>) -> PyResult<Rollout> {
        Ok(Rollout {
            time: PyArray1::from_slice(py, &r.time).into_any().unbind(),
            base_position: array(py, &r.base_position, &[3])?,
            roll_pitch_yaw: array(py, &r.roll_pitch_yaw, &[3])?,
            base_velocity: array(py, &r.base_velocity, &[3])?,
            toe_target: nested(py, &r.toe_target)?,
            toe_hip: nested(py, &r.toe_hip)?,
            toe_world: nested(py, &r.toe_world)?,
            joint_angle: array(py, &r.joint_angle, &[16])?,
            joint_reference: array(py, &r.joint_reference, &[16])?,
            joint_torque: array(py, &r.joint_torque, &[16])?,
            joint_power: array(py, &r.joint_power, &[16])?,
            foot_force: nested(py, &r.foot_force)?,
            body_contact_force: array(py, &r.body_contact_force, &[3])?,
            aid_torque: array(py, &r.aid_torque, &[3])?,
            phase: array(py, &r.phase, &[4])?,
            phase_error: array(py, &r.phase_error, &[4])?,
            in_swing: array(py, &r.in_swing, &[4])?,
            clamped: array(py, &r.clamped, &[4])?,
            fell: r.fell,
            fall_time: r.fall_time,
            diverged: r.diverged,
            params,
            samples: r.len(),
        })
    }
}

#[pymethods]
impl Rollout {
    fn __len__(&self) -> usize {
        self.samples
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let p = self.params.bind(py);
        let gait = p
            .get_item("gait")?
            .map_or(Ok(String::new()), |g| g.extract())?;
        let python_bool = |b: bool| if b { "True" } else { "False" };
        let fall_time = self
            .fall_time
            .map_or("None".to_string(), |t| format!("{t}"));
        Ok(format!(
            "Rollout(gait={gait:?}, samples={}, fell={}, fall_time={fall_time}, diverged={})",
            self.samples,
            python_bool(self.fell),
            python_bool(self.diverged)
        ))
    }
}

/// Runs the closed loop CPG → IK → servos → dynamics (see the `.pyi` stub).
#[pyfunction]
#[pyo3(signature = (gait="trot", *, step_height=None, step_size=None, step_frequency=None,
    duration=20.0, virtual_aid=false, switch_to=None, switch_time=None, changes=None, seed=0,
    reset_noise=0.005, hold_until_locked=true, duty_factor=None, stance_height=None,
    foot_spread=None, coupling=None, amplitude_gain=None, record_interval=0.01, dt=1e-3,
    max_tilt=0.5, min_height=0.25))]
#[allow(clippy::too_many_arguments)]
fn simulate(
    py: Python<'_>,
    gait: &str,
    step_height: Option<f64>,
    step_size: Option<f64>,
    step_frequency: Option<f64>,
    duration: f64,
    virtual_aid: bool,
    switch_to: Option<&str>,
    switch_time: Option<f64>,
    changes: Option<&Bound<'_, PyAny>>,
    seed: i128,
    reset_noise: f64,
    hold_until_locked: bool,
    duty_factor: Option<f64>,
    stance_height: Option<f64>,
    foot_spread: Option<f64>,
    coupling: Option<f64>,
    amplitude_gain: Option<f64>,
    record_interval: f64,
    dt: f64,
    max_tilt: f64,
    min_height: f64,
) -> PyResult<Rollout> {
    let initial = parse_gait("gait", gait)?;
    let seed = u64::try_from(seed).map_err(|_| {
        PyValueError::new_err(format!(
            "seed = {seed} is invalid: expected an integer in [0, 2**64)"
        ))
    })?;
    let switch = match (switch_to, switch_time) {
        (None, None) => None,
        (Some(to), time) => Some((parse_gait("switch_to", to)?, time.unwrap_or(4.0))),
        (None, Some(t)) => {
            return Err(PyValueError::new_err(format!(
                "switch_time = {t} is invalid: it needs switch_to (the gait to switch to)"
            )))
        }
    };
    let mut params = thesis_params(initial);
    let given = [
        step_height,
        step_size,
        step_frequency,
        duty_factor,
        stance_height,
        foot_spread,
        coupling,
        amplitude_gain,
    ];
    for (name, value) in CPG_FIELDS.iter().zip(given) {
        if let (Some(slot), Some(v)) = (field(&mut params, name), value) {
            *slot = v;
        }
    }
    let changes = match changes {
        Some(obj) => parse_changes(obj, params)?,
        None => Vec::new(),
    };
    let config = WalkConfig {
        gait: initial,
        params,
        duration,
        aid: virtual_aid,
        switch,
        changes,
        hold_until_locked,
        seed,
        reset_noise,
        record_interval,
        fall: FallCriterion {
            max_tilt,
            min_height,
        },
    };
    let changes: Vec<(f64, Py<PyDict>)> = config
        .changes
        .iter()
        .map(|c| {
            let d = PyDict::new(py);
            for name in CPG_FIELDS {
                let mut p = c.params;
                d.set_item(name, *field(&mut p, name).expect("a CPG field"))?;
            }
            Ok((c.time, d.unbind()))
        })
        .collect::<PyResult<_>>()?;
    let mut model_params = ModelParams::default();
    model_params.integrator.dt = dt;
    let model = Model::new(model_params).map_err(to_py_err)?;
    config.validate(dt).map_err(to_py_err)?;
    let rollout = py.detach(|| run(&model, &config)).map_err(to_py_err)?;

    let d = PyDict::new(py);
    d.set_item("gait", initial.name())?;
    d.set_item("switch_to", switch.map(|(g, _)| g.name()))?;
    d.set_item("switch_time", switch.map(|(_, t)| t))?;
    for name in CPG_FIELDS {
        d.set_item(name, *field(&mut params, name).expect("a CPG field"))?;
    }
    d.set_item("changes", changes)?;
    d.set_item("duration", duration)?;
    d.set_item("virtual_aid", virtual_aid)?;
    d.set_item("seed", seed)?;
    d.set_item("reset_noise", reset_noise)?;
    d.set_item("hold_until_locked", hold_until_locked)?;
    d.set_item("record_interval", record_interval)?;
    d.set_item("dt", dt)?;
    d.set_item("max_tilt", max_tilt)?;
    d.set_item("min_height", min_height)?;
    Rollout::new(py, &rollout, d.unbind())
}

/// Adds `simulate` and `Rollout` to the native module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Rollout>()?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    Ok(())
}
