//! What an episode reports: the result of one decision ([`QuadTrotStep`]) and the episode's
//! fitness values when it ends ([`QuadTrotSummary`]), with the keys the bindings report them
//! under ([`STEP_INFO_KEYS`], [`SUMMARY_KEYS`]); see [`crate::task::quadtrot::QuadTrotEnv`]
//! for how they are computed.

use crate::task::common::{zmp_values, ZmpSample};

/// What one decision step returns.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QuadTrotStep {
    /// `reward_balance + reward_energy + reward_fall`, summed in that order (so the three
    /// terms add up to it exactly, bit for bit).
    pub reward: f64,
    /// `w_B r_B` with `r_B = −ΔF_B` (weighted, as Gymnasium's Ant-v5 reports its terms).
    pub reward_balance: f64,
    /// `w_E r_E` with `r_E = −ΔF_E` (weighted).
    pub reward_energy: f64,
    /// The ordering term ([`crate::task::quadtrot::QuadTrotEnv`]): on the step an episode falls or diverges
    /// at `t_fall`, `−(fitness_ceiling + fall_penalty (1 − t_fall/T) − F(t_fall))`; on the last
    /// step of a complete episode whose fitness exceeds `fitness_ceiling`, the excess; else 0.
    pub reward_fall: f64,
    /// Trunk centre x after the step, world frame, m.
    pub x_position: f64,
    /// Mean forward velocity over the step, `Δx / Δt`, m/s (0 for a step that did nothing).
    pub x_velocity: f64,
    /// Trunk centre y after the step, world frame, m.
    pub y_position: f64,
    /// Mean lateral velocity over the step, `Δy / Δt`, world frame, m/s (0 for a step that
    /// did nothing).
    pub y_velocity: f64,
    /// Horizontal distance of the trunk centre from where the episode started, m (Ant-v5's
    /// `distance_from_origin`).
    pub distance_from_origin: f64,
    /// The robot fell or the simulation diverged.
    pub terminated: bool,
    /// The episode reached its duration.
    pub truncated: bool,
    /// The simulation produced a non-finite value (the state is the last finite one).
    pub diverged: bool,
    /// The step size in use, m (eq. 5.1 when not an action).
    pub step_size: f64,
    /// The ZMP of the state at the step's end ([`crate::task::common::zmp_sample`]): on the
    /// support plane, world frame, m, and its signed margin to the support polygon, m
    /// (positive inside); `None` when nothing pushes on the ground (NaN in `info`).
    pub zmp: Option<ZmpSample>,
}

/// The keys of the per-step info, in every front (single env, native vector env, SB3): the
/// fields of [`QuadTrotStep`] of the same names (the batch's `terms` columns, in this order).
/// `zmp_x`, `zmp_y`, `zmp_z` and `support_margin` are [`QuadTrotStep::zmp`]'s (NaN when
/// `None`).
pub const STEP_INFO_KEYS: [&str; 13] = [
    "reward_balance",
    "reward_energy",
    "reward_fall",
    "x_position",
    "x_velocity",
    "step_size",
    "y_position",
    "y_velocity",
    "distance_from_origin",
    "zmp_x",
    "zmp_y",
    "zmp_z",
    "support_margin",
];

impl QuadTrotStep {
    /// The values of [`STEP_INFO_KEYS`], in order.
    pub fn info_values(&self) -> [f64; STEP_INFO_KEYS.len()] {
        let [zx, zy, zz, margin] = zmp_values(self.zmp);
        [
            self.reward_balance,
            self.reward_energy,
            self.reward_fall,
            self.x_position,
            self.x_velocity,
            self.step_size,
            self.y_position,
            self.y_velocity,
            self.distance_from_origin,
            zx,
            zy,
            zz,
            margin,
        ]
    }

    /// The result of a step that did nothing (an autoreset step).
    pub const ZERO: QuadTrotStep = QuadTrotStep {
        reward: 0.0,
        reward_balance: 0.0,
        reward_energy: 0.0,
        reward_fall: 0.0,
        x_position: 0.0,
        x_velocity: 0.0,
        y_position: 0.0,
        y_velocity: 0.0,
        distance_from_origin: 0.0,
        terminated: false,
        truncated: false,
        diverged: false,
        step_size: 0.0,
        zmp: None,
    };
}

/// The episode's fitness values, reported when it ends.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QuadTrotSummary {
    /// The selected fitness of the episode, `−return`: for a complete episode the thesis
    /// fitness `min(f(T), fitness_ceiling)` (exactly f(T) below the ceiling); for one that fell
    /// or diverged at `t_fall`, `fitness_ceiling + fall_penalty (1 − t_fall / T)`, worse than
    /// every complete episode; for one still running, `(t / T) f(t)`.
    pub fitness: f64,
    /// f_B (eq. 5.4) over the simulated time, N·m.
    pub fitness_balance: f64,
    /// f_E (eq. 6.1) over the simulated time, J/m.
    pub fitness_energy: f64,
    /// w1 f_B + w2 f_E (eq. 7.1).
    pub fitness_weighted: f64,
    /// Mean forward velocity V̄, m/s.
    pub mean_velocity: f64,
    /// V̄ − commanded velocity, m/s.
    pub velocity_error: f64,
    /// Dimensionless cost of transport P̄ / (m g V̄).
    pub cost_of_transport: f64,
    /// Mean actuator power P̄, W.
    pub mean_power: f64,
    /// Commanded velocity, m/s.
    pub target_velocity: f64,
    /// Simulated time, s.
    pub simulated_time: f64,
    /// The smallest support margin of the episode's ZMP samples
    /// ([`crate::task::common::ZmpMeter`]: every 10 ms), m, positive inside; `None` (NaN
    /// in the bindings) before the first sample with a ground reaction.
    pub min_support_margin: Option<f64>,
    /// The mean support margin of the same samples, m.
    pub mean_support_margin: Option<f64>,
    /// Whether the robot fell.
    pub fell: bool,
    /// Whether the simulation diverged.
    pub diverged: bool,
}

/// The episode-summary keys, in the order the bindings write them: the fields of
/// [`QuadTrotSummary`] of the same names.
pub const SUMMARY_KEYS: [&str; 14] = [
    "fitness",
    "fitness_balance",
    "fitness_energy",
    "fitness_weighted",
    "mean_velocity",
    "velocity_error",
    "cost_of_transport",
    "mean_power",
    "target_velocity",
    "simulated_time",
    "min_support_margin",
    "mean_support_margin",
    "fell",
    "diverged",
];
