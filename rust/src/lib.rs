//! # quadgait
//!
//! A full 3D Newton–Euler simulator of the 16-DoF, 100 kg quadruped of the thesis
//! (Chapter 3), with penalty ground contact (eqs. 3.17–3.19), PD joint servos and the virtual
//! walking aid of §5.4.1.
//!
//! The layout follows Pinocchio's split: an immutable [`model::Model`], a cheap `Copy`
//! [`state::State`], and scratch [`state::Data`] sized once. Frames, leg and joint order are
//! documented once, in [`model`]. One idea per module:
//!
//! * physics: [`spatial`] (6-D algebra), [`dynamics`] (ABA, RNEA, eq. 3.16), [`contact`]
//!   (eqs. 3.17–3.19), [`servo`], [`aid`] (eq. 5.3), [`sim`] (one integration step);
//! * gait generation: [`cpg`] (eqs. 4.1–4.3), [`ik`] (eqs. 3.1–3.15), [`walk`] (the closed
//!   loop CPG → IK → servos → dynamics), [`pose`];
//! * learning front end: [`fitness`] (eqs. 5.4, 6.1, 7.1), [`mod@env`] (the `QuadTrot-v0` episode),
//!   [`batch`] (rayon batch and batch fitness evaluation);
//! * output: [`urdf`], [`render`] (headless software renderer); Python bindings behind the
//!   `python` feature.

pub mod aid;
pub mod batch;
pub mod contact;
pub mod cpg;
pub mod dynamics;
pub mod env;
pub mod error;
pub mod fitness;
pub mod ik;
pub mod model;
pub mod pose;
#[cfg(feature = "python")]
pub mod python;
#[cfg(feature = "python")]
pub mod python_env;
#[cfg(feature = "python")]
pub mod python_walk;
pub mod render;
pub mod servo;
pub mod sim;
pub mod spatial;
pub mod state;
pub mod urdf;
pub mod walk;

pub use error::Error;
pub use model::{Model, ModelParams};
pub use sim::{step, Controls, Simulator};
pub use state::{Data, State};
