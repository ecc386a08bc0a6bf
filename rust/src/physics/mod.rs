//! The physics layer (thesis Chapter 3): the robot [`model`] (Table 3.1), 6-D [`spatial`]
//! algebra, [`state`] and scratch data, rigid-body [`dynamics`] (ABA, RNEA, eq. 3.16),
//! penalty ground [`contact`] (eqs. 3.17–3.19) on a [`terrain`], seeded [`perturb`]ations (pushes, randomisation), PD [`servo`]s, the walking [`aid`]
//! (eq. 5.3), the [`transcendental`] functions shared by the scalar step and every kind of
//! lane, one integrator [`step`] (its batches in [`lanes`] across environments, one
//! environment's legs in [`legs`] lanes) and the [`stability`] bounds on its time step, the
//! ground reaction's [`zmp`] and support margin, and the [`urdf`] and [`mjcf`] (MuJoCo) exports.

pub mod aid;
pub mod coefficients;
pub mod contact;
pub mod dynamics;
pub mod lanes;
pub mod legs;
pub mod mjcf;
pub mod model;
pub mod perturb;
pub mod real;
pub mod servo;
pub mod simulator;
pub mod spatial;
pub mod stability;
pub mod state;
pub mod step;
pub mod terrain;
pub mod transcendental;
pub mod urdf;
pub mod zmp;
