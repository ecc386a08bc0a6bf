//! Bindings of the physics layer: the rigid-body functions and the `Simulator` class.

use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::error::Error;
use crate::gait::pose::standing_state;
use crate::physics::contact::{contact_potential_energy, place_on_ground};
use crate::physics::dynamics::{
    bias_vector, forward_dynamics as fd, forward_kinematics, kinetic_energy, mass_matrix as mm,
    potential_energy,
};
use crate::physics::mjcf::robot_mjcf as mjcf;
use crate::physics::model::{Model, ModelParams, N_CONTACTS, N_DOF, N_JOINTS, N_LEGS};
use crate::physics::simulator::Simulator as RustSimulator;
use crate::physics::spatial::Vec3;
use crate::physics::state::{Data, State};
use crate::physics::step::check_state_bounds;
use crate::physics::urdf::robot_urdf as urdf;
use crate::python::convert::{finite_vector_arg, run_interruptible, to_py_err, vector_arg};
use crate::python::terrain::TerrainConfig;
use crate::python::walk::reading;
use crate::task::common::apply_reading;

/// The default model, built once.
fn thesis_model() -> &'static Model {
    static MODEL: std::sync::OnceLock<Model> = std::sync::OnceLock::new();
    MODEL.get_or_init(Model::thesis)
}

fn rows<'py>(py: Python<'py>, rows: &[[f64; 3]]) -> Bound<'py, PyArray2<f64>> {
    let flat: Vec<f64> = rows.iter().flatten().copied().collect();
    PyArray1::from_vec(py, flat)
        .reshape([rows.len(), 3])
        .expect("length is rows × 3")
}

fn v3(v: &Vec3) -> [f64; 3] {
    [v.x, v.y, v.z]
}

fn state_from_py(q: &Bound<'_, PyAny>, v: &Bound<'_, PyAny>) -> PyResult<State> {
    let q = finite_vector_arg(q, "q", N_DOF + 1)?;
    let v = finite_vector_arg(v, "v", N_DOF)?;
    // Finite components can still have a norm that overflows (e.g. all 1e300); normalising
    // such a quaternion would give 0 (a silently wrong orientation), so refuse it.
    let norm = q[3..7].iter().map(|x| x * x).sum::<f64>().sqrt();
    if !norm.is_finite() {
        return Err(to_py_err(Error::invalid(
            "q[3:7] (base quaternion)",
            format!("a quaternion of norm {norm}"),
            "a quaternion of finite norm >= 1e-6 (it is normalised)",
        )));
    }
    State::from_qv(&q, &v).map_err(to_py_err)
}

/// Refuses a non-finite result of a pure dynamics function (finite but huge inputs can
/// overflow), so that no NaN or inf is ever returned.
fn finite_result(function: &str, values: &[f64]) -> PyResult<()> {
    if values.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(PyRuntimeError::new_err(format!(
            "{function}: the result is not finite (the arithmetic overflowed: the velocities or \
             torques are too large)"
        )))
    }
}

fn per_kind(name: &str, obj: Option<&Bound<'_, PyAny>>, default: [f64; 4]) -> PyResult<[f64; 4]> {
    let Some(obj) = obj else { return Ok(default) };
    if let Ok(x) = obj.extract::<f64>() {
        return Ok([x; 4]);
    }
    let v = vector_arg(obj, name, 4)?;
    Ok([v[0], v[1], v[2], v[3]])
}

/// Builds model parameters from the flat keyword arguments shared by every Python entry point.
#[allow(clippy::too_many_arguments)]
fn model_params(
    dt: f64,
    gravity: f64,
    contact_stiffness: f64,
    contact_damping: f64,
    friction: f64,
    friction_epsilon: f64,
    slip_stiffness: f64,
    kp: Option<&Bound<'_, PyAny>>,
    kd: Option<&Bound<'_, PyAny>>,
    torque_limit: Option<&Bound<'_, PyAny>>,
    joint_damping: f64,
    aid_stiffness: f64,
    aid_damping: f64,
    trunk_mass: f64,
) -> PyResult<ModelParams> {
    let mut p = ModelParams::default();
    p.integrator.dt = dt;
    p.integrator.gravity = gravity;
    p.contact.stiffness = contact_stiffness;
    p.contact.damping = contact_damping;
    p.contact.friction = friction;
    p.contact.friction_epsilon = friction_epsilon;
    p.contact.slip_stiffness = slip_stiffness;
    p.servo.kp = per_kind("kp", kp, p.servo.kp)?;
    p.servo.kd = per_kind("kd", kd, p.servo.kd)?;
    p.servo.torque_limit = per_kind("torque_limit", torque_limit, p.servo.torque_limit)?;
    p.servo.joint_damping = joint_damping;
    p.aid.stiffness = aid_stiffness;
    p.aid.damping = aid_damping;
    p.robot.trunk_mass = trunk_mass;
    p.validate().map_err(to_py_err)?;
    Ok(p)
}

/// Accelerations of the 22 DoF under gravity with no contact (eq. 3.16 with u_E = 0).
#[pyfunction]
fn forward_dynamics<'py>(
    py: Python<'py>,
    q: &Bound<'py, PyAny>,
    v: &Bound<'py, PyAny>,
    tau: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let state = state_from_py(q, v)?;
    let tau = finite_vector_arg(tau, "tau", N_DOF)?;
    if let Some(i) = tau[..6].iter().position(|t| *t != 0.0) {
        return Err(PyValueError::new_err(format!(
            "tau[{i}] = {} is invalid: the floating base is unactuated, so tau[0:6] must be 0",
            tau[i]
        )));
    }
    let mut joint_tau = [0.0; N_JOINTS];
    joint_tau.copy_from_slice(&tau[6..]);
    let mut data = Data::default();
    let acc = fd(thesis_model(), &state, &joint_tau, &mut data).map_err(to_py_err)?;
    finite_result("forward_dynamics", &acc)?;
    Ok(PyArray1::from_slice(py, &acc))
}

/// The 22×22 joint-space inertia matrix H(q) of eq. 3.16.
#[pyfunction]
fn mass_matrix<'py>(py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let state = state_from_py(q, &PyArray1::from_slice(py, &[0.0; N_DOF]).into_any())?;
    let h = mm(thesis_model(), &state);
    finite_result("mass_matrix", h.as_slice())?;
    let flat: Vec<f64> = (0..N_DOF)
        .flat_map(|r| (0..N_DOF).map(move |c| (r, c)))
        .map(|(r, c)| h[(r, c)])
        .collect();
    PyArray1::from_vec(py, flat).reshape([N_DOF, N_DOF])
}

/// The bias vector b(q, v) of eq. 3.16 (Coriolis, centrifugal and gravity terms).
#[pyfunction]
fn bias_forces<'py>(
    py: Python<'py>,
    q: &Bound<'py, PyAny>,
    v: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let state = state_from_py(q, v)?;
    let b = bias_vector(thesis_model(), &state);
    finite_result("bias_forces", b.as_slice())?;
    Ok(PyArray1::from_slice(py, b.as_slice()))
}

/// URDF of the default (thesis) model.
#[pyfunction]
fn robot_urdf() -> String {
    urdf(thesis_model())
}

/// MJCF (MuJoCo XML) of the default model with the `simulate` readings `foot`, `ankle` and
/// `torque_limit` (see the `.pyi` stub).
#[pyfunction]
#[pyo3(signature = (*, foot=None, ankle=None, torque_limit=None))]
fn robot_mjcf(
    foot: Option<&str>,
    ankle: Option<&str>,
    torque_limit: Option<f64>,
) -> PyResult<String> {
    let reading = reading(foot, ankle, torque_limit)?;
    let model = Model::new(apply_reading(&reading, &ModelParams::default())).map_err(to_py_err)?;
    Ok(mjcf(&model))
}

/// The quadruped simulator: model, state and controls (see the `.pyi` stub for the docs).
#[pyclass(module = "quadgait_env._core")]
#[derive(Clone)]
struct Simulator {
    inner: RustSimulator,
    stance_height: f64,
    terrain: TerrainConfig,
}

impl Simulator {
    /// Toe points of the current state. `data.world_placement` holds the kinematics at the
    /// start of the last step (one `dt` behind `q`), so the kinematics are recomputed here.
    fn toe_positions(&self) -> [[f64; 3]; N_LEGS] {
        let mut data = Data::default();
        forward_kinematics(&self.inner.model, &self.inner.state, &mut data);
        let toe = Vec3::new(self.inner.model.params.robot.foot_length, 0.0, 0.0);
        std::array::from_fn(|l| v3(&data.world_placement[4 * l + 4].point(&toe)))
    }
}

#[pymethods]
impl Simulator {
    #[new]
    #[pyo3(signature = (*, dt=1e-3, gravity=9.81, contact_stiffness=1e5, contact_damping=500.0,
        friction=0.8, friction_epsilon=0.1, slip_stiffness=5e4, kp=None, kd=None,
        torque_limit=None, joint_damping=1.0, aid_stiffness=250.0, aid_damping=1500.0,
        trunk_mass=50.0, virtual_aid=false, stance_height=0.5, terrain=None,
        friction_cone=false))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        dt: f64,
        gravity: f64,
        contact_stiffness: f64,
        contact_damping: f64,
        friction: f64,
        friction_epsilon: f64,
        slip_stiffness: f64,
        kp: Option<&Bound<'_, PyAny>>,
        kd: Option<&Bound<'_, PyAny>>,
        torque_limit: Option<&Bound<'_, PyAny>>,
        joint_damping: f64,
        aid_stiffness: f64,
        aid_damping: f64,
        trunk_mass: f64,
        virtual_aid: bool,
        stance_height: f64,
        terrain: Option<&Bound<'_, PyAny>>,
        friction_cone: bool,
    ) -> PyResult<Self> {
        let terrain = TerrainConfig::from_py(terrain)?;
        let mut p = model_params(
            dt,
            gravity,
            contact_stiffness,
            contact_damping,
            friction,
            friction_epsilon,
            slip_stiffness,
            kp,
            kd,
            torque_limit,
            joint_damping,
            aid_stiffness,
            aid_damping,
            trunk_mass,
        )?;
        p.contact.friction_cone = friction_cone;
        let model = Model::new(p)
            .map_err(to_py_err)?
            .with_terrain(terrain.build()?);
        let mut state = standing_state(&model, stance_height, 0.0).map_err(to_py_err)?;
        place_on_ground(&model, &mut state);
        let mut inner = RustSimulator::new(model, state);
        inner.layout = crate::physics::legs::layout().map_err(to_py_err)?;
        inner.controls.aid = virtual_aid;
        Ok(Simulator {
            inner,
            stance_height,
            terrain,
        })
    }

    /// Resets to the standing pose (default) or to the state `(q, v)`; servos then hold the
    /// new joint angles. Contact memory and time are cleared.
    #[pyo3(signature = (q=None, v=None, *, stance_height=None))]
    fn reset(
        &mut self,
        q: Option<&Bound<'_, PyAny>>,
        v: Option<&Bound<'_, PyAny>>,
        stance_height: Option<f64>,
    ) -> PyResult<()> {
        let state = match (q, v) {
            (None, None) => {
                let h = stance_height.unwrap_or(self.stance_height);
                let mut s = standing_state(&self.inner.model, h, 0.0).map_err(to_py_err)?;
                place_on_ground(&self.inner.model, &mut s);
                self.stance_height = h;
                s
            }
            (Some(q), None) => {
                let zeros = PyArray1::from_slice(q.py(), &[0.0; N_DOF]).into_any();
                state_from_py(q, &zeros)?
            }
            (Some(q), Some(v)) => state_from_py(q, v)?,
            (None, Some(_)) => return Err(PyValueError::new_err("v was given without q")),
        };
        check_state_bounds(&state).map_err(to_py_err)?;
        self.inner.state = state;
        self.inner.controls.joint_reference = state.joint_positions;
        self.inner.refresh();
        Ok(())
    }

    /// Sets the 16 servo reference angles (rad, simulator joint order).
    fn set_joint_references(&mut self, reference: &Bound<'_, PyAny>) -> PyResult<()> {
        let r = finite_vector_arg(reference, "reference", N_JOINTS)?;
        self.inner.controls.joint_reference.copy_from_slice(&r);
        Ok(())
    }

    /// Runs `n` physics steps with the GIL released. On divergence raises `RuntimeError` and
    /// leaves the state as it was before the failing step. Ctrl-C raises `KeyboardInterrupt`
    /// within 0.2 s, the state being the one after the last completed step.
    #[pyo3(signature = (n=1))]
    fn step(&mut self, py: Python<'_>, n: i64) -> PyResult<()> {
        let n = usize::try_from(n)
            .map_err(|_| to_py_err(Error::invalid("n", n, "an integer >= 0 (number of steps)")))?;
        let inner = &mut self.inner;
        // 1000 steps take ~10 ms; run_interruptible adapts the chunk to the measured speed.
        run_interruptible(py, n, 1000, |k| inner.step_n(k).map_err(to_py_err))
    }

    /// Ground height at world `(x, y)`, m (0 on the flat plane).
    fn ground_height(&self, x: f64, y: f64) -> PyResult<f64> {
        crate::error::check_finite("(x, y)", &[x, y]).map_err(to_py_err)?;
        Ok(self.inner.model.terrain.height(x, y))
    }
    #[getter]
    fn terrain<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.terrain.to_py(py)
    }
    #[getter]
    fn friction_cone(&self) -> bool {
        self.inner.model.params.contact.friction_cone
    }
    #[getter]
    fn push_force<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &v3(&self.inner.controls.push_force))
    }
    #[setter]
    fn set_push_force(&mut self, force: &Bound<'_, PyAny>) -> PyResult<()> {
        let f = finite_vector_arg(force, "push_force", 3)?;
        if let Some(i) = (0..3).find(|&i| f[i].abs() > 1e5) {
            return Err(to_py_err(Error::invalid(
                &format!("push_force[{i}]"),
                f[i],
                "|push_force[i]| <= 1e5 N",
            )));
        }
        self.inner.controls.push_force = Vec3::new(f[0], f[1], f[2]);
        Ok(())
    }
    #[getter]
    fn servos_enabled(&self) -> bool {
        self.inner.controls.servos
    }
    #[setter]
    fn set_servos_enabled(&mut self, on: bool) {
        self.inner.controls.servos = on;
    }
    #[getter]
    fn virtual_aid(&self) -> bool {
        self.inner.controls.aid
    }
    #[setter]
    fn set_virtual_aid(&mut self, on: bool) {
        self.inner.controls.aid = on;
    }
    #[getter]
    fn dt(&self) -> f64 {
        self.inner.model.dt()
    }
    #[getter]
    fn time(&self) -> f64 {
        self.inner.state.time
    }
    #[getter]
    fn total_mass(&self) -> f64 {
        self.inner.model.total_mass
    }
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.inner.state.q())
    }
    #[getter]
    fn v<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.inner.state.v())
    }
    #[getter]
    fn base_position<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &v3(&self.inner.state.base_position))
    }
    #[getter]
    fn base_orientation<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.inner.state.q()[3..7])
    }
    #[getter]
    fn roll_pitch_yaw<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.inner.state.roll_pitch_yaw())
    }
    #[getter]
    fn base_linear_velocity<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &v3(&self.inner.state.base_linear_velocity))
    }
    #[getter]
    fn base_angular_velocity<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &v3(&self.inner.state.base_angular_velocity))
    }
    #[getter]
    fn joint_positions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.inner.state.joint_positions)
    }
    #[getter]
    fn joint_velocities<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.inner.state.joint_velocities)
    }
    #[getter]
    fn joint_references<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.inner.controls.joint_reference)
    }
    #[getter]
    fn joint_torques<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.inner.data.joint_torque)
    }
    #[getter]
    fn joint_power<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.inner.data.joint_power)
    }
    #[getter]
    fn aid_torques<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.inner.data.aid_torque)
    }
    #[getter]
    fn contact_forces<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let f: Vec<[f64; 3]> = self.inner.data.contact_force.iter().map(v3).collect();
        rows(py, &f)
    }
    #[getter]
    fn contact_positions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let p: Vec<[f64; 3]> = self.inner.data.contact_position.iter().map(v3).collect();
        rows(py, &p)
    }
    #[getter]
    fn contact_active<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        PyArray1::from_slice(py, &self.inner.state.contact.active)
    }
    #[getter]
    fn foot_positions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        rows(py, &self.toe_positions())
    }

    /// `(kinetic, gravitational, contact_elastic)` energies, J. Always finite: the simulator
    /// only holds states within the divergence bounds (`reset` refuses faster or farther ones
    /// with `ValueError`), where no energy overflows.
    fn energy(&self) -> (f64, f64, f64) {
        let mut data = Data::default();
        let (m, s) = (&self.inner.model, &self.inner.state);
        forward_kinematics(m, s, &mut data);
        (
            kinetic_energy(m, &data),
            potential_energy(m, &data),
            contact_potential_energy(m, s, &data),
        )
    }

    /// URDF of this simulator's model.
    fn urdf(&self) -> String {
        urdf(&self.inner.model)
    }

    fn __getstate__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let p = &self.inner.model.params;
        d.set_item("dt", p.integrator.dt)?;
        d.set_item("gravity", p.integrator.gravity)?;
        d.set_item(
            "contact",
            (
                p.contact.stiffness,
                p.contact.damping,
                p.contact.friction,
                p.contact.friction_epsilon,
                p.contact.slip_stiffness,
            ),
        )?;
        d.set_item(
            "servo",
            (
                p.servo.kp.to_vec(),
                p.servo.kd.to_vec(),
                p.servo.torque_limit.to_vec(),
                p.servo.joint_damping,
            ),
        )?;
        d.set_item("aid", (p.aid.stiffness, p.aid.damping))?;
        d.set_item("trunk_mass", p.robot.trunk_mass)?;
        let s = &self.inner.state;
        d.set_item("q", s.q().to_vec())?;
        d.set_item("v", s.v().to_vec())?;
        d.set_item("time", s.time)?;
        d.set_item("contact_active", s.contact.active.to_vec())?;
        d.set_item(
            "contact_anchor",
            s.contact
                .anchor
                .iter()
                .flatten()
                .copied()
                .collect::<Vec<f64>>(),
        )?;
        d.set_item("contact_anchor_height", s.contact.anchor_height.to_vec())?;
        let c = &self.inner.controls;
        d.set_item("controls", (c.joint_reference.to_vec(), c.servos, c.aid))?;
        d.set_item("push_force", v3(&c.push_force).to_vec())?;
        d.set_item("terrain", self.terrain.to_py(py)?)?;
        d.set_item("friction_cone", p.contact.friction_cone)?;
        d.set_item("stance_height", self.stance_height)?;
        Ok(d)
    }

    fn __setstate__(&mut self, d: &Bound<'_, PyDict>) -> PyResult<()> {
        let get = |k: &str| -> PyResult<Bound<'_, PyAny>> {
            d.get_item(k)?
                .ok_or_else(|| PyValueError::new_err(format!("state is missing {k}")))
        };
        let mut p = ModelParams::default();
        p.integrator.dt = get("dt")?.extract()?;
        p.integrator.gravity = get("gravity")?.extract()?;
        let c: (f64, f64, f64, f64, f64) = get("contact")?.extract()?;
        p.contact.stiffness = c.0;
        p.contact.damping = c.1;
        p.contact.friction = c.2;
        p.contact.friction_epsilon = c.3;
        p.contact.slip_stiffness = c.4;
        let s: ([f64; 4], [f64; 4], [f64; 4], f64) = get("servo")?.extract()?;
        (
            p.servo.kp,
            p.servo.kd,
            p.servo.torque_limit,
            p.servo.joint_damping,
        ) = s;
        let a: (f64, f64) = get("aid")?.extract()?;
        (p.aid.stiffness, p.aid.damping) = a;
        p.robot.trunk_mass = get("trunk_mass")?.extract()?;
        p.contact.friction_cone = get("friction_cone")?.extract()?;
        let terrain = TerrainConfig::from_py(Some(&get("terrain")?))?;
        let model = Model::new(p)
            .map_err(to_py_err)?
            .with_terrain(terrain.build()?);
        let q: Vec<f64> = get("q")?.extract()?;
        let v: Vec<f64> = get("v")?.extract()?;
        let mut state = State::from_qv(&q, &v).map_err(to_py_err)?;
        // `from_qv` renormalises the quaternion, which can flip its last bits; keep the stored
        // (already unit) quaternion as it is so that a copy continues bit-identically.
        let quat = nalgebra::Quaternion::new(q[6], q[3], q[4], q[5]);
        if (quat.norm() - 1.0).abs() <= 1e-12 {
            state.base_orientation = nalgebra::UnitQuaternion::new_unchecked(quat);
        }
        check_state_bounds(&state).map_err(to_py_err)?;
        state.time = get("time")?.extract()?;
        let active: Vec<bool> = get("contact_active")?.extract()?;
        let anchor: Vec<f64> = get("contact_anchor")?.extract()?;
        if active.len() != N_CONTACTS || anchor.len() != 2 * N_CONTACTS {
            return Err(PyValueError::new_err("contact memory has the wrong size"));
        }
        state.contact.active.copy_from_slice(&active);
        for i in 0..N_CONTACTS {
            state.contact.anchor[i] = [anchor[2 * i], anchor[2 * i + 1]];
        }
        let anchor_height: Vec<f64> = get("contact_anchor_height")?.extract()?;
        if anchor_height.len() != N_CONTACTS {
            return Err(PyValueError::new_err("contact memory has the wrong size"));
        }
        crate::error::check_finite("state contact_anchor_height", &anchor_height)
            .map_err(to_py_err)?;
        state.contact.anchor_height.copy_from_slice(&anchor_height);
        let push: [f64; 3] = get("push_force")?.extract()?;
        crate::error::check_finite("state push_force", &push).map_err(to_py_err)?;
        let (reference, servos, aid): ([f64; N_JOINTS], bool, bool) = get("controls")?.extract()?;
        crate::error::check_finite("state time", &[state.time]).map_err(to_py_err)?;
        crate::error::check_finite("state contact_anchor", &anchor).map_err(to_py_err)?;
        crate::error::check_finite("state controls reference", &reference).map_err(to_py_err)?;
        let stance_height: f64 = get("stance_height")?.extract()?;
        crate::error::check_range("stance_height", stance_height, 0.3, 0.56).map_err(to_py_err)?;
        let mut inner = RustSimulator::new(model, state);
        inner.layout = crate::physics::legs::layout().map_err(to_py_err)?;
        inner.controls.joint_reference = reference;
        inner.controls.servos = servos;
        inner.controls.aid = aid;
        inner.controls.push_force = Vec3::from(push);
        self.inner = inner;
        self.stance_height = stance_height;
        self.terrain = terrain;
        Ok(())
    }
}

/// Adds the physics functions and the `Simulator` class to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(forward_dynamics, m)?)?;
    m.add_function(wrap_pyfunction!(mass_matrix, m)?)?;
    m.add_function(wrap_pyfunction!(bias_forces, m)?)?;
    m.add_function(wrap_pyfunction!(robot_urdf, m)?)?;
    m.add_function(wrap_pyfunction!(robot_mjcf, m)?)?;
    m.add_class::<Simulator>()?;
    Ok(())
}
