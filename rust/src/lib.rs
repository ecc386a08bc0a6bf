//! # quadgait
//!
//! A full 3D Newton–Euler simulator of the 16-DoF, 100 kg quadruped of the thesis
//! (Chapter 3), with penalty ground contact (eqs. 3.17–3.19), PD joint servos and the virtual
//! walking aid of §5.4.1.
//!
//! The layout follows Pinocchio's split: an immutable [`physics::model::Model`], a cheap
//! `Copy` [`physics::state::State`], and scratch [`physics::state::Data`] sized once. Frames,
//! leg and joint order are documented once, in [`physics::model`]. The folders are layers;
//! each uses only the ones above it in this list:
//!
//! * [`physics`]: model, spatial algebra, dynamics (ABA, RNEA, eq. 3.16), contact
//!   (eqs. 3.17–3.19), servos, aid (eq. 5.3), one integration step, URDF export;
//! * [`gait`]: CPG (eqs. 4.1–4.3), leg IK (eqs. 3.1–3.15), poses, the closed loop
//!   CPG → IK → servos → dynamics;
//! * [`task`]: fitness (eqs. 5.4, 6.1, 7.1), the `QuadTrot-v0` episode, the rayon batch;
//! * [`render`]: the headless software renderer;
//! * `python`: pyo3 bindings behind the `python` feature.

pub mod error;
pub mod gait;
pub mod math;
pub mod physics;
#[cfg(feature = "python")]
pub mod python;
pub mod render;
pub mod task;

pub use error::Error;
pub use physics::model::{Model, ModelParams};
pub use physics::simulator::Simulator;
pub use physics::state::{Data, State};
pub use physics::step::{step, Controls};
