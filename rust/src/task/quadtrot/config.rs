//! The configuration of a `QuadTrot-v0` environment ([`QuadTrotConfig`]): the model, the task
//! (command, fitness, weights, gait, action parameters), the episode timing, the fall rule and
//! the ground/perturbation settings, and [`build_config`], which validates a set of keyword
//! values once, here, and builds it.
//!
//! Besides its own range, a keyword is cross-checked against the others where the explicit
//! integration needs it, by the one derivation of [`crate::physics::stability`] (the bounds
//! of [`crate::physics::model::ModelParams::validate`], which every model passes;
//! [`crate::task::common::check_stability`] names the keyword): every value [`build_config`]
//! accepts runs.

use crate::error::{check_non_negative, check_positive, check_range, Error};
use crate::gait::cpg::{CpgParams, Gait};
use crate::physics::model::{Model, ModelParams};
use crate::physics::perturb::{PushSchedule, Randomization};
use crate::physics::terrain::{GridExtent, TerrainSpec};
use crate::task::common::{
    count_of, gait_defaults, model_keywords, perturbations, KeywordDefault, KeywordValues, Value,
};

use super::action::ActionParam;
use super::fitness::Fitness;
use super::spec::{keyword, FITNESS_CEILING, KEYWORDS};

/// Everything that defines an environment (validated by [`QuadTrotConfig::validate`]).
#[derive(Clone, Debug, PartialEq)]
pub struct QuadTrotConfig {
    /// Robot, contact, servo, aid and integrator parameters.
    pub model: ModelParams,
    /// Commanded forward velocity range (low, high), m/s; sampled uniformly at each reset
    /// (low == high for a fixed command).
    pub target_velocity: (f64, f64),
    /// The fitness scored.
    pub fitness: Fitness,
    /// w1 of eq. 7.1.
    pub balance_weight: f64,
    /// w2 of eq. 7.1.
    pub energy_weight: f64,
    /// Whether the virtual walking aid acts (the thesis tunes with it on).
    pub virtual_aid: bool,
    /// Gait of the connection matrix.
    pub gait: Gait,
    /// The CPG parameters the action sets, in action order.
    pub action_params: Vec<ActionParam>,
    /// Base CPG parameters (the ones the action does not set).
    pub cpg: CpgParams,
    /// Physics steps per decision.
    pub physics_steps: usize,
    /// Decisions per episode (the episode lasts `physics_steps × episode_steps × dt`).
    pub episode_steps: usize,
    /// Half-width of the uniform joint-angle noise at reset, rad.
    pub reset_noise: f64,
    /// The robot has fallen when |roll| or |pitch| exceeds this, rad.
    pub fall_tilt: f64,
    /// The robot has fallen when the trunk centre is lower than this above the ground under
    /// it (above z = 0 on the plane), m.
    pub fall_height: f64,
    /// An episode that falls at `t_fall` scores `fitness_ceiling + fall_penalty (1 − t_fall/T)`
    /// (module docs), in the fitness's units.
    pub fall_penalty: f64,
    /// The ceiling `C` of a complete episode's fitness, `min(f(T), C)`, and the base score of
    /// a fall (module docs), in the fitness's units (N·m, J/m or their weighted sum).
    pub fitness_ceiling: f64,
    /// The ground (default flat: the thesis's plane), on the default grid.
    pub terrain: TerrainSpec,
    /// Pushes on the trunk (default off).
    pub push: PushSchedule,
    /// Per-reset randomisation of model parameters (default off).
    pub randomization: Randomization,
    /// Standard deviation of the Gaussian noise added to the sensed observation components
    /// 1–42 (trunk angles, rates, velocities, height, joint angles and rates; their units),
    /// drawn per decision; 0 (default): none.
    pub observation_noise: f64,
    /// Whether an episode starts with the §4.5 hold: the toe references stay at the stance
    /// until the CPG's phases lock ([`crate::gait::cpg::Cpg::set_hold_until_locked`]).
    pub startup_hold: bool,
    /// The hybrid CPG–ZMP reference (`reference="cpg_zmp"`); `None`: the pure CPG.
    pub zmp_reference: Option<crate::gait::zmp_reference::ZmpReferenceParams>,
}

impl Default for QuadTrotConfig {
    fn default() -> Self {
        QuadTrotConfig {
            model: ModelParams::default(),
            target_velocity: (0.2, 0.2),
            fitness: Fitness::Balance,
            balance_weight: 1.0,
            energy_weight: 1.0,
            virtual_aid: true,
            gait: Gait::Trot,
            action_params: vec![ActionParam::StepHeight, ActionParam::StepFrequency],
            cpg: CpgParams::TROT,
            physics_steps: 250,
            episode_steps: 30,
            reset_noise: 0.01,
            fall_tilt: 0.5,
            fall_height: 0.25,
            fall_penalty: 100.0,
            fitness_ceiling: FITNESS_CEILING,
            terrain: TerrainSpec::Flat,
            push: PushSchedule::OFF,
            randomization: Randomization::default(),
            observation_noise: 0.0,
            startup_hold: false,
            zmp_reference: None,
        }
    }
}

impl QuadTrotConfig {
    /// Number of action dimensions.
    pub fn action_dim(&self) -> usize {
        self.action_params.iter().map(|p| p.dims()).sum()
    }

    /// Checks every field; the error names the parameter and its allowed range.
    pub fn validate(&self) -> Result<(), Error> {
        self.model.validate()?;
        let (lo, hi) = self.target_velocity;
        let k = keyword("target_velocity").expect("a listed keyword");
        check_range("target_velocity", lo, k.low, k.high)?;
        check_range("target_velocity", hi, lo, k.high)?;
        check_non_negative("balance_weight", self.balance_weight)?;
        check_non_negative("energy_weight", self.energy_weight)?;
        if self.action_params.is_empty() {
            return Err(Error::invalid(
                "action_params",
                "()",
                "at least one CPG parameter",
            ));
        }
        for (i, p) in self.action_params.iter().enumerate() {
            if self.action_params[..i].contains(p) {
                return Err(Error::invalid(
                    "action_params",
                    format!("{p:?} twice"),
                    "distinct names",
                ));
            }
        }
        if self.zmp_reference.is_none() {
            if let Some(p) = self.action_params.iter().find(|p| p.is_hybrid()) {
                return Err(Error::invalid(
                    "action_params",
                    format!("{:?} with reference=\"cpg\"", p.name()),
                    "hybrid parameters only with reference=\"cpg_zmp\"",
                ));
            }
        }
        self.cpg
            .validate()
            .map_err(|e| Error::invalid(e.parameter, e.value, &e.to_string()))?;
        if self.physics_steps == 0 || self.physics_steps > 100_000 {
            return Err(Error::invalid(
                "decision_interval",
                self.physics_steps,
                "1 to 100000 physics steps",
            ));
        }
        if self.episode_steps == 0 {
            return Err(Error::invalid(
                "episode_duration",
                0,
                "at least one decision interval",
            ));
        }
        for (name, value) in [
            ("reset_noise", self.reset_noise),
            ("fall_tilt", self.fall_tilt),
            ("fall_height", self.fall_height),
        ] {
            let k = keyword(name).expect("a listed keyword");
            check_range(name, value, k.low, k.high)?;
        }
        check_non_negative("fall_penalty", self.fall_penalty)?;
        let k = keyword("fitness_ceiling").expect("a listed keyword");
        check_range("fitness_ceiling", self.fitness_ceiling, k.low, k.high)?;
        check_positive("dt", self.model.integrator.dt)?;
        self.terrain.validate(&GridExtent::default())?;
        self.push.validate()?;
        self.randomization.validate(&self.model)?;
        let k = keyword("observation_noise").expect("a listed keyword");
        check_range("observation_noise", self.observation_noise, k.low, k.high)?;
        Ok(())
    }

    /// The model of `model` on the configured terrain.
    pub fn build_model(&self) -> Result<Model, Error> {
        Ok(Model::new(self.model)?.with_terrain(self.terrain.build(&GridExtent::default())?))
    }

    /// Episode duration T, s.
    pub fn episode_duration(&self) -> f64 {
        (self.physics_steps * self.episode_steps) as f64 * self.model.integrator.dt
    }
}

/// Validates keyword values (missing ones take their default) and builds the configuration.
/// Errors name the keyword, its value and the allowed range.
pub fn build_config(values: &[(String, Value)]) -> Result<QuadTrotConfig, Error> {
    let g = KeywordValues::new(&KEYWORDS, "keywords", values)?;
    let num = |name: &str| g.num(name);
    let text = |name: &str| g.text(name);
    let mut c = QuadTrotConfig {
        target_velocity: g.range("target_velocity")?,
        fitness: Fitness::parse(&text("fitness")?).expect("validated name"),
        balance_weight: num("balance_weight")?,
        energy_weight: num("energy_weight")?,
        virtual_aid: g.boolean("virtual_aid")?,
        gait: text("gait")?.parse().expect("validated name"),
        ..QuadTrotConfig::default()
    };
    c.cpg = gait_defaults(c.gait);
    c.cpg.coupling = num("cpg_coupling")?;
    let default_names = match keyword("action_params").expect("listed").default {
        KeywordDefault::Names(n) => n.iter().map(|s| s.to_string()).collect(),
        _ => Vec::new(),
    };
    c.action_params = match g.get("action_params") {
        None => default_names
            .iter()
            .map(|n: &String| ActionParam::parse(n).expect("valid default"))
            .collect(),
        Some(Value::Names(names)) => names
            .iter()
            .map(|n| {
                ActionParam::parse(n).ok_or_else(|| {
                    Error::invalid(
                        "action_params",
                        format!("{n:?}"),
                        &format!("names from {}", ActionParam::ALL.map(|(n, _)| n).join(", ")),
                    )
                })
            })
            .collect::<Result<_, _>>()?,
        Some(v) => {
            return Err(Error::invalid(
                "action_params",
                format!("{v:?}"),
                "a sequence of names",
            ))
        }
    };
    let dt = num("dt")?;
    let interval = num("decision_interval")?;
    check_range("decision_interval", interval, dt, 100_000.0 * dt)?;
    c.physics_steps = count_of("decision_interval", interval, dt, &format!("dt = {dt}"))?;
    let duration = num("episode_duration")?;
    check_range("episode_duration", duration, interval, 600.0)?;
    c.episode_steps = count_of(
        "episode_duration",
        duration,
        interval,
        &format!("decision_interval = {interval}"),
    )?;
    c.reset_noise = num("reset_noise")?;
    c.fall_tilt = num("fall_tilt")?;
    c.fall_height = num("fall_height")?;
    c.fall_penalty = num("fall_penalty")?;
    c.fitness_ceiling = num("fitness_ceiling")?;
    let (model, reading) = model_keywords(c.model, &g)?;
    c.model = model;
    c.startup_hold = reading.startup_hold;
    c.zmp_reference = reading.zmp_reference;
    let p = perturbations(&mut c.model, &g)?;
    c.terrain = p.terrain;
    c.push = p.push;
    c.randomization = p.randomization;
    c.observation_noise = p.observation_noise;
    c.validate()?;
    Ok(c)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::stability::stable_limits;

    #[test]
    fn the_defaults_are_the_default_config_and_every_keyword_is_listed_once() {
        assert_eq!(build_config(&[]).unwrap(), QuadTrotConfig::default());
        for (i, k) in KEYWORDS.iter().enumerate() {
            assert!(KEYWORDS[..i].iter().all(|o| o.name != k.name), "{}", k.name);
            if let KeywordDefault::Float(x) = k.default {
                assert!((k.low..=k.high).contains(&x), "{}", k.name);
            }
        }
    }

    #[test]
    fn stability_bounds_are_the_physics_bounds_and_name_the_keyword() {
        let one = |name: &str, x: f64| build_config(&[(name.to_string(), Value::Float(x))]);
        let lim = stable_limits(&ModelParams::default()).unwrap();
        let cases = [
            ("contact_stiffness", lim.contact_stiffness),
            ("contact_damping", lim.contact_damping),
            ("slip_stiffness", lim.slip_stiffness),
            ("servo_gain_scale", lim.servo_scale),
        ];
        for (name, bound) in cases {
            // Accepted just inside, by the physics check too; refused just outside, by name.
            let config = one(name, bound * (1.0 - 1e-9)).unwrap();
            assert!(config.model.validate().is_ok(), "{name}");
            let err = one(name, bound * (1.0 + 1e-9)).unwrap_err().to_string();
            assert!(
                err.starts_with(&format!("{name} = "))
                    && err.contains(&format!("at most {bound:.4e}")),
                "{err}"
            );
        }
        // Only dt given: dt is named, with the largest dt the defaults allow.
        let err = one("dt", 5e-3).unwrap_err().to_string();
        assert!(
            err.starts_with("dt = 0.005 is invalid")
                && err.contains(&format!("at most {:.4e} s", lim.dt)),
            "{err}"
        );
        // The friction-ε bound at a longer step: 0.1 m/s · (0.8/0.8) · 1.25.
        let err = build_config(&[("dt".to_string(), Value::Float(1.25e-3))]).unwrap_err();
        assert!(
            err.to_string()
                .starts_with("friction_epsilon = 0.1 is invalid: expected at least 1.2500e-1"),
            "{err}"
        );
        let scaled = one("servo_gain_scale", 1.5).unwrap();
        let base = ModelParams::default().servo;
        assert_eq!(scaled.model.servo.kp[0], 1.5 * base.kp[0]);
        assert_eq!(scaled.model.servo.kd[0], 1.5f64.sqrt() * base.kd[0]);
    }
}
