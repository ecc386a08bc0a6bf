//! What both environments share, knowing neither by name: the keyword table machinery
//! ([`Keyword`], `KeywordValues`) with the keywords both list (the robot and model ones,
//! the terrain and perturbation ones, the readings of the unstated physics) and the refusal
//! of unstable ones ([`check_stability`]); the robot in its closed loop ([`Robot`]); the one
//! env interface ([`Env`]); the lock-step lanes ([`step_envs`]), the vector batch ([`Batch`])
//! and the population evaluation ([`evaluate_groups`]), generic over it.

mod env;
mod evaluate;
mod keyword;
mod lanes;
mod options;
mod perturbation_keywords;
mod physics_keywords;
mod robot;
mod robot_keywords;
mod stability_refusal;
mod units;
mod vector;
mod zmp_meter;

pub use env::Env;
pub use evaluate::{evaluate_groups, evaluate_lanes, Episode, EpisodeGroup};
pub(crate) use keyword::{concat, count_of, flag, float, numeric, pair, KeywordValues};
pub use keyword::{find, Keyword, KeywordDefault, Kind, Value};
pub use lanes::{step_envs, LaneCache};
pub use options::{option_values, read_options, EpisodeOptions, OptionField, ResetOption};
pub(crate) use perturbation_keywords::perturbations;
pub use perturbation_keywords::{Perturbations, PERTURBATION_KEYWORDS, TERRAINS};
pub use physics_keywords::{
    apply_reading, Reading, ANKLES, FEET, PHYSICS_KEYWORDS, THESIS_TORQUE_LIMIT,
};
pub use robot::{check_model, check_step, draw_in, EpisodeRecord, Robot, Switches, OBS_LIMIT};
pub(crate) use robot_keywords::model_keywords;
pub use robot_keywords::{
    gait_defaults, CONTACT_DAMPING, CONTACT_STIFFNESS, CPG_COUPLING, DT, FALL_HEIGHT,
    FALL_HEIGHT_MAX, FALL_TILT, FRICTION, FRICTION_EPSILON, GAIT, GAITS, RESET_NOISE,
    SERVO_GAIN_SCALE, SLIP_STIFFNESS,
};
pub use stability_refusal::check_stability;
pub use units::{denormalize, normalize, Units};
pub use vector::{thread_pool, Batch, MAX_THREADS};
pub use zmp_meter::{zmp_sample, zmp_values, ZmpMeter, ZmpSample, ZMP_SAMPLE_PERIOD};
