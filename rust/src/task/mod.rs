//! The task layer (thesis Chapters 5–7): the [`fitness`] functions (eqs. 5.4, 6.1, 7.1), the
//! `QuadTrot-v0` episode ([`mod@env`]) and its rayon [`batch`].

pub mod batch;
pub mod env;
pub mod fitness;
