//! `QuadCPG-v0`: closed-loop control of the thesis's Kuramoto CPG at a
//! control rate (default 50 Hz). Each control step the policy sets, per leg, the oscillator
//! frequency of eq. 4.1, the stride B (eq. 5.1) and the toe lift R_z (eq. 4.2) — and, with
//! `residual_toe > 0`, a toe offset added to the CPG's target before the IK (eqs. 3.1–3.15) —
//! for `physics_steps` physics steps of the closed loop CPG → IK → servos → dynamics, as in
//! CPG-RL (Bellegarda & Ijspeert, 2022). The episode tracks a commanded forward velocity and
//! yaw rate drawn per reset, on the terrain and under the pushes and randomisation of
//! `QuadTrot-v0`'s keywords.
//!
//! The pieces: the keyword table ([`KEYWORDS`]), the configuration and its builder
//! ([`QuadCpgConfig`], [`build_config`]), the action map ([`open_loop_action`] inverts it), the
//! observation ([`write_observation`], with the height scan of [`ScanGrid`]) and the privileged
//! vector of an asymmetric critic ([`write_privileged`]), the curricula ([`Curriculum`]), the reward ([`RewardWeights`]), the episode
//! ([`QuadCpgEnv`], an [`crate::task::common::Env`]) and what a step and an episode report
//! ([`QuadCpgStep`], [`QuadCpgSummary`], with their keys).

mod action;
mod config;
mod curriculum;
mod env;
mod height_scan;
mod observation;
mod outcome;
mod reward;
mod spec;

pub use action::{decode, open_loop_action, Decoded};
pub use config::{build_config, QuadCpgConfig};
pub use curriculum::{Curriculum, BAND_WIDTH, BLEND_HALF_WIDTH, DEMOTE_SHARE, PROMOTE_SHARE};
pub use env::QuadCpgEnv;
pub use height_scan::ScanGrid;
pub use observation::{
    noisy, observation_bounds, observation_dim, observation_layout, privileged_dim,
    privileged_layout, write_observation, write_privileged,
};
pub use outcome::{Command, QuadCpgStep, QuadCpgSummary, STEP_INFO_KEYS, SUMMARY_KEYS};
pub use reward::{
    balance_integrand, terms, RewardWeights, StepMeasure, BALANCE_CAP, ENERGY_CAP, RATE_SCALE,
    SPEED_FLOOR, TILT_SCALE,
};
pub use spec::{
    keyword, COMMAND_VELOCITY_RANGE, COMMAND_YAW_RATE_RANGE, KEYWORDS, MAX_FREQUENCY, MAX_LEVELS,
    MAX_SCAN_POINTS,
};

/// A batch of `QuadCPG-v0` environments (the native vector env).
pub type QuadCpgBatch = crate::task::common::Batch<QuadCpgEnv>;
