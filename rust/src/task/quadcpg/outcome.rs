//! What a `QuadCPG-v0` episode reports: the result of one control step ([`QuadCpgStep`]) and
//! the episode's summary ([`QuadCpgSummary`]), with the keys the bindings report them under
//! ([`STEP_INFO_KEYS`], [`SUMMARY_KEYS`]).

use crate::task::common::{zmp_values, ZmpSample};

/// An episode's commands, drawn per reset.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Command {
    /// Commanded forward velocity, m/s.
    pub velocity: f64,
    /// Commanded yaw rate, rad/s.
    pub yaw_rate: f64,
}

impl Command {
    /// No command (before the first reset).
    pub const ZERO: Command = Command {
        velocity: 0.0,
        yaw_rate: 0.0,
    };
}

/// What one control step returns. `reward` is `reward_tracking + reward_energy +
/// reward_balance + reward_alive + reward_fall`, summed in that order (so the terms add up
/// to it exactly).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QuadCpgStep {
    /// The step's reward.
    pub reward: f64,
    /// Weighted velocity and yaw-rate tracking.
    pub reward_tracking: f64,
    /// Weighted (negative) energy term.
    pub reward_energy: f64,
    /// Weighted (negative) balance term.
    pub reward_balance: f64,
    /// Weighted alive term.
    pub reward_alive: f64,
    /// The fall term (0 unless the robot fell or the simulation diverged on this step).
    pub reward_fall: f64,
    /// Trunk centre x after the step, world frame, m.
    pub x_position: f64,
    /// Forward velocity over the step: displacement projected on the trunk heading at its
    /// start, over the elapsed time, m/s.
    pub x_velocity: f64,
    /// Trunk centre y after the step, world frame, m.
    pub y_position: f64,
    /// Lateral velocity over the step: displacement projected on the left of the trunk
    /// heading at its start (perpendicular to `x_velocity`'s direction), over the elapsed
    /// time, m/s.
    pub y_velocity: f64,
    /// Horizontal distance of the trunk centre from where the episode started, m (Ant-v5's
    /// `distance_from_origin`).
    pub distance_from_origin: f64,
    /// Mean yaw rate over the step, rad/s.
    pub yaw_rate: f64,
    /// `∫ Σ |τ q̇| dt` over the step, J.
    pub energy: f64,
    /// The forward velocity the tracking term scores: over the trailing `tracking_window`
    /// (this step and the ones before it in the episode), m/s.
    pub tracking_velocity: f64,
    /// The yaw rate the tracking term scores, over the same window, rad/s.
    pub tracking_yaw_rate: f64,
    /// The episode's commands.
    pub command: Command,
    /// The robot fell (or the simulation diverged) on this step.
    pub fell: bool,
    /// The simulation produced a non-finite value (the state is the last finite one).
    pub diverged: bool,
    /// The robot fell or diverged.
    pub terminated: bool,
    /// The episode reached its duration.
    pub truncated: bool,
    /// The ZMP of the state at the step's end ([`crate::task::common::zmp_sample`]): on the
    /// support plane, world frame, m, and its signed margin to the support polygon, m
    /// (positive inside); `None` when nothing pushes on the ground (NaN in `info`).
    pub zmp: Option<ZmpSample>,
}

impl QuadCpgStep {
    /// The result of a step that did nothing (an autoreset step).
    pub const ZERO: QuadCpgStep = QuadCpgStep {
        reward: 0.0,
        reward_tracking: 0.0,
        reward_energy: 0.0,
        reward_balance: 0.0,
        reward_alive: 0.0,
        reward_fall: 0.0,
        x_position: 0.0,
        x_velocity: 0.0,
        y_position: 0.0,
        y_velocity: 0.0,
        distance_from_origin: 0.0,
        yaw_rate: 0.0,
        energy: 0.0,
        tracking_velocity: 0.0,
        tracking_yaw_rate: 0.0,
        command: Command::ZERO,
        fell: false,
        diverged: false,
        terminated: false,
        truncated: false,
        zmp: None,
    };
}

/// The keys of the per-step info, in the order of the batch's `terms` columns: the fields of
/// [`QuadCpgStep`] of the same names (`command_velocity`, `command_yaw_rate`: its `command`;
/// `fell` as 0/1 in the batch; `zmp_x`, `zmp_y`, `zmp_z`, `support_margin`: its `zmp`, NaN
/// when `None`).
pub const STEP_INFO_KEYS: [&str; 21] = [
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
    "y_position",
    "y_velocity",
    "distance_from_origin",
    "fell",
    "zmp_x",
    "zmp_y",
    "zmp_z",
    "support_margin",
];

impl QuadCpgStep {
    /// The values of [`STEP_INFO_KEYS`], in order (`fell` as 0/1).
    pub fn info_values(&self) -> [f64; STEP_INFO_KEYS.len()] {
        let [zx, zy, zz, margin] = zmp_values(self.zmp);
        [
            self.reward_tracking,
            self.reward_energy,
            self.reward_balance,
            self.reward_alive,
            self.reward_fall,
            self.x_position,
            self.x_velocity,
            self.yaw_rate,
            self.tracking_velocity,
            self.tracking_yaw_rate,
            self.command.velocity,
            self.command.yaw_rate,
            self.energy,
            self.y_position,
            self.y_velocity,
            self.distance_from_origin,
            if self.fell { 1.0 } else { 0.0 },
            zx,
            zy,
            zz,
            margin,
        ]
    }
}

/// An episode's summary.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QuadCpgSummary {
    /// Forward distance (the steps' heading-projected displacements) over time, m/s.
    pub mean_velocity: f64,
    /// Mean over control steps of |x_velocity − command_velocity|, m/s.
    pub velocity_error: f64,
    /// Mean over control steps of |yaw_rate − command_yaw_rate|, rad/s.
    pub yaw_rate_error: f64,
    /// |mean_velocity − command_velocity|, m/s: the error of the episode's mean speed, free
    /// of the within-stride fluctuation that dominates `velocity_error`.
    pub speed_error: f64,
    /// `E / (m g d)` with d the forward distance; inf if d ≤ 0.
    pub cost_of_transport: f64,
    /// Actuator energy E, J.
    pub energy: f64,
    /// Simulated time, s.
    pub time: f64,
    /// The smallest support margin of the episode's ZMP samples
    /// ([`crate::task::common::ZmpMeter`]: every 10 ms), m, positive inside; `None` (NaN in
    /// the bindings) before the first sample with a ground reaction.
    pub min_support_margin: Option<f64>,
    /// The mean support margin of the same samples, m.
    pub mean_support_margin: Option<f64>,
    /// Whether the robot fell (or the simulation diverged).
    pub fell: bool,
}

/// The episode-summary keys added to the info of an episode's last step: the fields of
/// [`QuadCpgSummary`] (`episode_` and the field's name) but `fell`.
pub const SUMMARY_KEYS: [&str; 9] = [
    "episode_mean_velocity",
    "episode_velocity_error",
    "episode_speed_error",
    "episode_yaw_rate_error",
    "episode_cost_of_transport",
    "episode_energy",
    "episode_time",
    "episode_min_support_margin",
    "episode_mean_support_margin",
];

impl QuadCpgSummary {
    /// The values of [`SUMMARY_KEYS`], in order.
    pub fn values(&self) -> [f64; SUMMARY_KEYS.len()] {
        [
            self.mean_velocity,
            self.velocity_error,
            self.speed_error,
            self.yaw_rate_error,
            self.cost_of_transport,
            self.energy,
            self.time,
            self.min_support_margin.unwrap_or(f64::NAN),
            self.mean_support_margin.unwrap_or(f64::NAN),
        ]
    }
}
