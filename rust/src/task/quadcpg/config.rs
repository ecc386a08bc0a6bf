//! The configuration of a `QuadCPG-v0` environment ([`QuadCpgConfig`]) and [`build_config`],
//! which validates keyword values once against [`KEYWORDS`] and builds it.

use crate::error::{check_range, Error};
use crate::gait::cpg::{CpgParams, Gait};
use crate::physics::model::{Model, ModelParams};
use crate::physics::perturb::{PushSchedule, Randomization};
use crate::physics::terrain::{GridExtent, TerrainSpec};
use crate::task::common::{
    count_of, gait_defaults, model_keywords, perturbations, KeywordValues, Value,
};

use super::curriculum::Curriculum;
use super::height_scan::ScanGrid;
use super::reward::RewardWeights;
use super::spec::{keyword, KEYWORDS, MAX_FREQUENCY};

/// Everything that defines a `QuadCPG-v0` environment, as [`build_config`] builds it from the
/// keywords (see [`KEYWORDS`] for each one's meaning and range).
#[derive(Clone, Debug, PartialEq)]
pub struct QuadCpgConfig {
    /// Robot, contact, servo, aid and integrator parameters.
    pub model: ModelParams,
    /// The ground (default flat).
    pub terrain: TerrainSpec,
    /// Pushes on the trunk (default off).
    pub push: PushSchedule,
    /// Per-reset randomisation of model parameters (default off).
    pub randomization: Randomization,
    /// Standard deviation of the noise on the sensed observation blocks (their units).
    pub observation_noise: f64,
    /// Connection matrix of eq. 4.1.
    pub gait: Gait,
    /// Base CPG parameters of the gait (§4.2: stance height, duty factor, spread) with the
    /// coupling λ; frequency, stride and lift are set per leg by the action.
    pub cpg: CpgParams,
    /// Physics steps per control step.
    pub physics_steps: usize,
    /// Control steps per episode, N.
    pub episode_steps: usize,
    /// Commanded forward velocity range, m/s, drawn uniformly per reset.
    pub command_velocity: (f64, f64),
    /// Commanded yaw rate range, rad/s, drawn uniformly per reset.
    pub command_yaw_rate: (f64, f64),
    /// Per-leg oscillator frequency range (base − offset, base + offset), Hz.
    pub frequency: (f64, f64),
    /// Per-leg stride range, m.
    pub step_length: (f64, f64),
    /// Per-leg toe lift range, m.
    pub step_height: (f64, f64),
    /// Half-width of the residual toe offsets, m (0: no residual actions).
    pub residual_toe: f64,
    /// Reward weights and kernel widths.
    pub weights: RewardWeights,
    /// Length of the trailing window whose mean velocity and yaw rate the tracking term
    /// scores, s (rounded to whole control steps, at least one).
    pub tracking_window: f64,
    /// Whether the virtual walking aid acts.
    pub virtual_aid: bool,
    /// Whether the observation ends with base linear velocity and trunk height.
    pub privileged_observation: bool,
    /// Whether the observation ends with the height scan of `scan`.
    pub height_scan: bool,
    /// The height scan's grid (of the observation's and the privileged vector's scans).
    pub scan: ScanGrid,
    /// Whether the env produces the privileged vector for an asymmetric critic
    /// ([`crate::task::quadcpg::privileged_layout`]).
    pub privileged_obs: bool,
    /// The curricula (`None`: both off).
    pub curriculum: Option<Curriculum>,
    /// Half-width of the uniform joint-angle noise at reset, rad.
    pub reset_noise: f64,
    /// Fallen when |roll| or |pitch| exceeds this, rad.
    pub fall_tilt: f64,
    /// Fallen when the trunk centre is lower than this above the ground under it, m.
    pub fall_height: f64,
    /// Whether an episode starts with the §4.5 hold: the toe references stay at the stance
    /// until the CPG's phases lock ([`crate::gait::cpg::Cpg::set_hold_until_locked`]).
    pub startup_hold: bool,
    /// The hybrid CPG–ZMP reference (`reference="cpg_zmp"`); `None`: the pure CPG.
    pub zmp_reference: Option<crate::gait::zmp_reference::ZmpReferenceParams>,
}

impl Default for QuadCpgConfig {
    /// The keyword defaults.
    fn default() -> Self {
        QuadCpgConfig {
            model: ModelParams::default(),
            terrain: TerrainSpec::Flat,
            push: PushSchedule::OFF,
            randomization: Randomization::default(),
            observation_noise: 0.0,
            gait: Gait::Trot,
            cpg: CpgParams::TROT,
            physics_steps: 20,
            episode_steps: 1000,
            command_velocity: (0.1, 0.5),
            command_yaw_rate: (-0.2, 0.2),
            // base_frequency ± frequency_offset, as the keywords compute it.
            frequency: (1.2 - 1.0, 1.2 + 1.0),
            step_length: (0.0, 0.4),
            step_height: (0.0, 0.1),
            residual_toe: 0.0,
            weights: RewardWeights::DEFAULT,
            tracking_window: 1.0,
            virtual_aid: false,
            privileged_observation: false,
            height_scan: false,
            scan: ScanGrid::DEFAULT,
            privileged_obs: false,
            curriculum: None,
            reset_noise: 0.01,
            fall_tilt: 0.5,
            fall_height: 0.25,
            startup_hold: false,
            zmp_reference: None,
        }
    }
}

impl QuadCpgConfig {
    /// Number of action dimensions: 12, or 24 with residual toe offsets.
    pub fn action_dim(&self) -> usize {
        if self.residual_toe > 0.0 {
            24
        } else {
            12
        }
    }

    /// The control interval Δt = `physics_steps · dt`, s.
    pub fn control_interval(&self) -> f64 {
        self.physics_steps as f64 * self.model.integrator.dt
    }

    /// Control steps of the tracking window (at least 1).
    pub fn tracking_steps(&self) -> usize {
        ((self.tracking_window / self.control_interval()).round() as usize).max(1)
    }

    /// Episode duration T = N Δt, s.
    pub fn episode_duration(&self) -> f64 {
        self.episode_steps as f64 * self.control_interval()
    }

    /// Checks every field (the keyword parser's checks, for configurations built in Rust).
    pub fn validate(&self) -> Result<(), Error> {
        self.model.validate()?;
        self.cpg
            .validate()
            .map_err(|e| Error::invalid(e.parameter, e.value, &e.to_string()))?;
        if self.physics_steps == 0 || self.physics_steps > 100_000 {
            return Err(Error::invalid(
                "control_frequency",
                1.0 / self.control_interval(),
                "1 to 100000 physics steps per control step",
            ));
        }
        if self.episode_steps == 0 {
            return Err(Error::invalid(
                "episode_duration",
                0,
                "at least one control step",
            ));
        }
        // The ranges of the keywords' table (a configuration built in Rust gets the keyword
        // parser's checks).
        let range_of = |name: &str| {
            let k = keyword(name).expect("a listed keyword");
            (k.low, k.high)
        };
        let pairs = [
            ("command_velocity", self.command_velocity),
            ("command_yaw_rate", self.command_yaw_rate),
            ("step_length", self.step_length),
            ("step_height", self.step_height),
        ];
        for (name, (lo, hi)) in pairs {
            let (low, high) = range_of(name);
            check_range(name, lo, low, high)?;
            check_range(name, hi, lo, high)?;
        }
        let (f_lo, f_hi) = self.frequency;
        if !(f_lo > 0.0 && f_lo <= f_hi && f_hi <= MAX_FREQUENCY) {
            return Err(Error::invalid(
                "frequency_offset",
                format!("a frequency range ({f_lo}, {f_hi}) Hz"),
                "base_frequency ± frequency_offset within (0, 5] Hz",
            ));
        }
        let (low, high) = range_of("residual_toe");
        check_range("residual_toe", self.residual_toe, low, high)?;
        self.weights.validate()?;
        for (name, value) in [
            ("tracking_window", self.tracking_window),
            ("reset_noise", self.reset_noise),
            ("fall_tilt", self.fall_tilt),
            ("fall_height", self.fall_height),
        ] {
            let (low, high) = range_of(name);
            check_range(name, value, low, high)?;
        }
        self.terrain.validate(&GridExtent::default())?;
        let ScanGrid { nx, ny, spacing } = self.scan;
        for (name, n) in [("height_scan_nx", nx), ("height_scan_ny", ny)] {
            let (low, high) = range_of(name);
            check_range(name, n as f64, low, high)?;
        }
        let (low, high) = range_of("height_scan_spacing");
        check_range("height_scan_spacing", spacing, low, high)?;
        if let Some(c) = &self.curriculum {
            let (low, high) = range_of("curriculum_levels");
            check_range("curriculum_levels", c.levels as f64, low, high)?;
            if c.terrain && self.terrain == TerrainSpec::Flat {
                return Err(Error::invalid(
                    "terrain_curriculum",
                    true,
                    "terrain rough, slope or steps with it (the kind and the top level's \
                     magnitude: terrain_rms, terrain_angle or terrain_step_height)",
                ));
            }
            let ((lo, hi), (f_lo, f_hi)) = (c.command_start, self.command_velocity);
            if c.command && !(f_lo <= lo && lo <= hi && hi <= f_hi) {
                return Err(Error::invalid(
                    "command_curriculum_start",
                    format!("({lo}, {hi})"),
                    &format!("a range (low <= high) within command_velocity ({f_lo}, {f_hi}) m/s"),
                ));
            }
        }
        self.push.validate()?;
        self.randomization.validate(&self.model)?;
        let (low, high) = range_of("observation_noise");
        check_range("observation_noise", self.observation_noise, low, high)?;
        Ok(())
    }

    /// The model of `model` on the configured terrain (with the terrain curriculum, every
    /// level's band of it: [`Curriculum::grade`]).
    pub fn build_model(&self) -> Result<Model, Error> {
        let terrain = match self.curriculum.filter(|c| c.terrain) {
            Some(c) => self.terrain.build_graded(&c.extent(), |y| c.grade(y))?,
            None => self.terrain.build(&GridExtent::default())?,
        };
        Ok(Model::new(self.model)?.with_terrain(terrain))
    }
}

/// Validates keyword values (missing ones take their default) and builds the configuration.
/// Errors name the keyword, its value and the allowed range.
pub fn build_config(values: &[(String, Value)]) -> Result<QuadCpgConfig, Error> {
    let g = KeywordValues::new(&KEYWORDS, "QuadCPG-v0 keywords", values)?;
    let num = |name: &str| g.num(name);
    let range = |name: &str| g.range(name);
    let boolean = |name: &str| g.boolean(name);
    let gait: Gait = g.text("gait")?.parse().expect("listed gait");
    let mut cpg = gait_defaults(gait);
    cpg.coupling = num("cpg_coupling")?;

    let dt = num("dt")?;
    let f = num("control_frequency")?;
    check_range("control_frequency", f, 1.0 / (100_000.0 * dt), 1.0 / dt)?;
    let steps = (1.0 / (f * dt)).round();
    if (steps * f * dt - 1.0).abs() > 1e-9 {
        return Err(Error::invalid(
            "control_frequency",
            f,
            &format!("1 / (k dt) Hz for an integer k (dt = {dt} s)"),
        ));
    }
    let interval = steps * dt;
    let duration = num("episode_duration")?;
    check_range("episode_duration", duration, interval, 600.0)?;
    let episode_steps = count_of(
        "episode_duration",
        duration,
        interval,
        &format!("the control interval 1 / control_frequency = {interval} s"),
    )?;

    let base = num("base_frequency")?;
    let offset = num("frequency_offset")?;
    if base - offset <= 0.0 || base + offset > MAX_FREQUENCY {
        return Err(Error::invalid(
            "frequency_offset",
            offset,
            &format!(
                "base_frequency ± frequency_offset within (0, {MAX_FREQUENCY}] Hz, i.e. \
                 frequency_offset < {base} and <= {} at base_frequency = {base} Hz",
                MAX_FREQUENCY - base
            ),
        ));
    }

    let integer = |name: &str| -> Result<usize, Error> {
        let x = num(name)?;
        if x.fract() != 0.0 {
            let k = keyword(name).expect("a listed keyword");
            return Err(Error::invalid(
                name,
                x,
                &format!("an integer in [{}, {}]", k.low, k.high),
            ));
        }
        Ok(x as usize)
    };
    let scan = ScanGrid {
        nx: integer("height_scan_nx")?,
        ny: integer("height_scan_ny")?,
        spacing: num("height_scan_spacing")?,
    };
    let (terrain_curriculum, command_curriculum) = (
        boolean("terrain_curriculum")?,
        boolean("command_curriculum")?,
    );
    let levels = integer("curriculum_levels")?;
    let curriculum = (terrain_curriculum || command_curriculum).then_some(Curriculum {
        levels,
        terrain: terrain_curriculum,
        command: command_curriculum,
        command_start: range("command_curriculum_start")?,
    });

    let (mut model, reading) = model_keywords(ModelParams::default(), &g)?;
    let world = perturbations(&mut model, &g)?;

    let config = QuadCpgConfig {
        model,
        terrain: world.terrain,
        push: world.push,
        randomization: world.randomization,
        observation_noise: world.observation_noise,
        gait,
        cpg,
        physics_steps: steps as usize,
        episode_steps,
        command_velocity: range("command_velocity")?,
        command_yaw_rate: range("command_yaw_rate")?,
        frequency: (base - offset, base + offset),
        step_length: range("step_length")?,
        step_height: range("step_height")?,
        residual_toe: num("residual_toe")?,
        weights: RewardWeights {
            tracking: num("tracking_weight")?,
            energy: num("energy_weight")?,
            balance: num("balance_weight")?,
            alive: num("alive_weight")?,
            fall_penalty: num("fall_penalty")?,
            velocity_sigma: num("velocity_sigma")?,
            yaw_rate_sigma: num("yaw_rate_sigma")?,
        },
        tracking_window: num("tracking_window")?,
        virtual_aid: boolean("virtual_aid")?,
        privileged_observation: boolean("privileged_observation")?,
        height_scan: boolean("height_scan")?,
        scan,
        privileged_obs: boolean("privileged_obs")?,
        curriculum,
        reset_noise: num("reset_noise")?,
        fall_tilt: num("fall_tilt")?,
        fall_height: num("fall_height")?,
        startup_hold: reading.startup_hold,
        zmp_reference: reading.zmp_reference,
    };
    config.validate()?;
    Ok(config)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::task::common::KeywordDefault;
    use crate::task::quadtrot;

    #[test]
    fn shared_entries_are_quadtrot_s_and_every_keyword_is_listed_once() {
        for (i, k) in KEYWORDS.iter().enumerate() {
            assert!(KEYWORDS[..i].iter().all(|o| o.name != k.name), "{}", k.name);
            if let Some(other) = quadtrot::keyword(k.name) {
                let own = [
                    "episode_duration",
                    "energy_weight",
                    "balance_weight",
                    "fall_penalty",
                    "virtual_aid",
                ];
                if !own.contains(&k.name) {
                    assert_eq!(other, k, "{}", k.name);
                }
            }
            match k.default {
                KeywordDefault::Float(x) => assert!((k.low..=k.high).contains(&x), "{}", k.name),
                KeywordDefault::Pair(lo, hi) => {
                    assert!(k.low <= lo && lo <= hi && hi <= k.high, "{}", k.name)
                }
                _ => {}
            }
        }
        assert_eq!(build_config(&[]).unwrap(), QuadCpgConfig::default());
    }

    #[test]
    fn timing_and_frequency_range_are_refused_by_name() {
        let one = |name: &str, x: f64| build_config(&[(name.to_string(), Value::Float(x))]);
        let err = one("control_frequency", 30.0).unwrap_err().to_string();
        assert!(err.starts_with("control_frequency = 30"), "{err}");
        let err = one("episode_duration", 20.01).unwrap_err().to_string();
        assert!(err.starts_with("episode_duration = 20.01"), "{err}");
        let err = one("frequency_offset", 1.2).unwrap_err().to_string();
        assert!(err.starts_with("frequency_offset = 1.2"), "{err}");
        let err = one("base_frequency", 4.5).unwrap_err().to_string();
        assert!(err.starts_with("frequency_offset = 1"), "{err}");
        let c = one("control_frequency", 100.0).unwrap();
        assert_eq!((c.physics_steps, c.episode_steps), (10, 2000));
    }
}
