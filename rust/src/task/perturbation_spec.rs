//! The terrain, perturbation and randomisation keywords of the env spec (issue 11, item 2):
//! their table ([`PERTURBATION_KEYWORDS`], appended to [`crate::task::spec::KEYWORDS`]) and
//! their parsing into an [`EnvConfig`]; and the pushed walking step the episode uses. Every
//! default is off (flat plane, no cone, no pushes, no randomisation, no noise), and off draws nothing from the episode generator, so
//! `QuadTrot-v0`'s outputs at the defaults are those of the thesis model bit for bit.

use crate::error::{check_range, Error};
use crate::gait::closed_loop::Walker;
use crate::physics::model::Model;
use crate::physics::perturb::{PushSchedule, Randomization};
use crate::physics::spatial::Vec3;
use crate::physics::state::{Data, State};
use crate::physics::step::{step, Controls};
use crate::physics::terrain::TerrainSpec;
use crate::task::env::EnvConfig;
use crate::task::spec::{numeric as num, Default, Keyword, Kind, Value};

/// Names accepted by `terrain`.
pub const TERRAINS: &[&str] = &["flat", "rough", "slope", "steps"];

const F: Kind = Kind::Float;
const R: Kind = Kind::Range;
const SCALE: &str = "factor on the base value, or (low, high) drawn per reset (1: off)";

/// The keywords, in documentation order.
pub const PERTURBATION_KEYWORDS: [Keyword; 17] = [
    Keyword {
        name: "terrain",
        kind: Kind::Choice(TERRAINS),
        default: Default::Text("flat"),
        low: 0.0,
        high: 0.0,
        unit: "-",
        doc: "ground: the thesis plane, rough bumps, a slope or steps (40 m × 20 m grid, 5 cm)",
    },
    num("terrain_rms", F, 0.02, 0.0, 0.2, "m", "rough: RMS height"),
    num(
        "terrain_correlation",
        F,
        0.3,
        0.2,
        5.0,
        "m",
        "rough: correlation length ℓ, C(r) ∝ exp(−r²/ℓ²)",
    ),
    num(
        "terrain_seed",
        F,
        0.0,
        0.0,
        9007199254740992.0,
        "-",
        "rough: generator seed (integer; the ground is fixed per env)",
    ),
    num(
        "terrain_angle",
        F,
        0.1,
        -std::f64::consts::FRAC_PI_4,
        std::f64::consts::FRAC_PI_4,
        "rad",
        "slope: inclination, rising along +x",
    ),
    num(
        "terrain_step_height",
        F,
        0.05,
        -0.3,
        0.3,
        "m",
        "steps: riser height (negative: down)",
    ),
    num(
        "terrain_step_run",
        F,
        0.4,
        0.2,
        10.0,
        "m",
        "steps: tread depth",
    ),
    num(
        "terrain_start",
        F,
        1.0,
        -5.0,
        35.0,
        "m",
        "slope and steps: x where they begin",
    ),
    Keyword {
        name: "friction_cone",
        kind: Kind::Bool,
        default: Default::Bool(false),
        low: 0.0,
        high: 0.0,
        unit: "-",
        doc: "cap the tangential contact force at friction × normal force (stick–slip)",
    },
    num(
        "push_force",
        F,
        0.0,
        0.0,
        5000.0,
        "N",
        "horizontal push on the trunk, random direction (0: off)",
    ),
    num(
        "push_duration",
        F,
        0.1,
        1e-3,
        5.0,
        "s",
        "duration of each push",
    ),
    num(
        "push_interval",
        R,
        2.0,
        0.0,
        1000.0,
        "s",
        "gap before each push, or (low, high) drawn per push",
    ),
    num("randomize_trunk_mass", R, 1.0, 0.1, 10.0, "-", SCALE),
    num("randomize_friction", R, 1.0, 0.0, 10.0, "-", SCALE),
    num(
        "randomize_servo_gain",
        R,
        1.0,
        0.01,
        100.0,
        "-",
        "servo kp × s and kd × √s, s drawn per reset in (low, high) (1: off)",
    ),
    num(
        "randomize_contact_stiffness",
        R,
        1.0,
        0.01,
        100.0,
        "-",
        SCALE,
    ),
    num(
        "observation_noise",
        F,
        0.0,
        0.0,
        1.0,
        "-",
        "std of Gaussian noise on observation components 1–42 (their units)",
    ),
];

/// Sets the terrain, cone, push, randomisation and noise fields of `c` from the keyword
/// values (`get` returns a given value, `num` a validated number or its default). Call after
/// the model parameters are final: the randomisation ranges scale them.
pub fn apply(
    c: &mut EnvConfig,
    get: &dyn Fn(&str) -> Option<Value>,
    num: &dyn Fn(&str) -> Result<f64, Error>,
) -> Result<(), Error> {
    // Every given number is checked against its range, also those the chosen terrain does
    // not read.
    for k in PERTURBATION_KEYWORDS
        .iter()
        .filter(|k| k.kind == Kind::Float)
    {
        num(k.name)?;
    }
    let kind = match get("terrain") {
        None => "flat".to_string(),
        Some(Value::Text(s)) if TERRAINS.contains(&s.as_str()) => s,
        Some(v) => {
            return Err(Error::invalid(
                "terrain",
                format!("{v:?}"),
                &format!("one of {}", TERRAINS.join(", ")),
            ))
        }
    };
    let seed = num("terrain_seed")?;
    if seed.fract() != 0.0 {
        return Err(Error::invalid(
            "terrain_seed",
            seed,
            "an integer in [0, 2**53]",
        ));
    }
    c.terrain = match kind.as_str() {
        "rough" => TerrainSpec::Rough {
            rms: num("terrain_rms")?,
            correlation: num("terrain_correlation")?,
            seed: seed as u64,
        },
        "slope" => TerrainSpec::Slope {
            angle: num("terrain_angle")?,
            start: num("terrain_start")?,
        },
        "steps" => TerrainSpec::Steps {
            height: num("terrain_step_height")?,
            run: num("terrain_step_run")?,
            start: num("terrain_start")?,
        },
        _ => TerrainSpec::Flat,
    };
    c.model.contact.friction_cone = match get("friction_cone") {
        None => false,
        Some(Value::Bool(b)) => b,
        Some(v) => {
            return Err(Error::invalid(
                "friction_cone",
                format!("{v:?}"),
                "True or False",
            ))
        }
    };
    let range = |name: &str| -> Result<[f64; 2], Error> {
        let k = crate::task::spec::keyword(name).expect("listed");
        match get(name) {
            Some(Value::Pair(lo, hi)) => {
                check_range(&format!("{name}[0]"), lo, k.low, k.high)?;
                check_range(&format!("{name}[1]"), hi, lo, k.high)?;
                Ok([lo, hi])
            }
            _ => {
                let x = num(name)?;
                Ok([x, x])
            }
        }
    };
    c.push = PushSchedule {
        force: num("push_force")?,
        duration: num("push_duration")?,
        interval: range("push_interval")?,
    };
    let scaled = |name: &str, base: f64| -> Result<Option<[f64; 2]>, Error> {
        let [lo, hi] = range(name)?;
        Ok((lo != 1.0 || hi != 1.0).then_some([lo * base, hi * base]))
    };
    c.randomization = Randomization {
        trunk_mass: scaled("randomize_trunk_mass", c.model.robot.trunk_mass)?,
        friction: scaled("randomize_friction", c.model.contact.friction)?,
        gain_scale: scaled("randomize_servo_gain", 1.0)?,
        contact_stiffness: scaled("randomize_contact_stiffness", c.model.contact.stiffness)?,
    };
    c.observation_noise = num("observation_noise")?;
    Ok(())
}

/// [`crate::gait::closed_loop::walk_step`] with a push force on the trunk (world frame, N) during the step.
pub fn pushed_walk_step(
    model: &Model,
    state: &mut State,
    data: &mut Data,
    walker: &mut Walker,
    aid: bool,
    push: Vec3,
) -> Result<(), Error> {
    let mut controls = Controls::holding(walker.joint_reference(), aid);
    controls.push_force = push;
    step(model, state, data, &controls)?;
    walker.cpg.step(model.dt());
    walker.update_references(model);
    Ok(())
}
