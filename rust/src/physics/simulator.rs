//! [`Simulator`]: a model, a state, its scratch and its controls, stepped in a [`Layout`].

use crate::error::Error;
use crate::physics::contact::apply_contacts;
use crate::physics::dynamics::forward_kinematics;
use crate::physics::lanes::Isa;
use crate::physics::legs::{step_with, Layout};
use crate::physics::model::Model;
use crate::physics::state::{Data, State};
use crate::physics::step::Controls;

/// A model, a state, its scratch data and the current controls together: the convenient
/// handle behind the Python `Simulator`.
#[derive(Clone, Debug)]
pub struct Simulator {
    /// The robot model (immutable once built).
    pub model: Model,
    /// The current state.
    pub state: State,
    /// Scratch and outputs of the last step.
    pub data: Data,
    /// Controls applied at every step until changed.
    pub controls: Controls,
    /// How each step runs (every layout gives the same bits).
    pub layout: Layout,
}

impl Simulator {
    /// A simulator at `state` with servos holding the state's joint angles and the aid off,
    /// its legs in lanes where this CPU has AVX2 ([`Isa::detect`]), else scalar.
    pub fn new(model: Model, state: State) -> Simulator {
        let controls = Controls::holding(state.joint_positions, false);
        let mut sim = Simulator {
            model,
            state,
            data: Data::default(),
            controls,
            layout: match Isa::detect() {
                Isa::Baseline => Layout::Scalar,
                isa => Layout::Legs(isa),
            },
        };
        sim.refresh();
        sim
    }

    /// Recomputes kinematics-dependent outputs (contact positions) for the current state
    /// without stepping.
    pub fn refresh(&mut self) {
        forward_kinematics(&self.model, &self.state, &mut self.data);
        apply_contacts(&self.model, &self.state, &mut self.data);
    }

    /// Runs `n` steps; stops at the first divergence and returns it, the state being the one
    /// before the failing step.
    pub fn step_n(&mut self, n: usize) -> Result<(), Error> {
        for _ in 0..n {
            step_with(
                self.layout,
                &self.model,
                &mut self.state,
                &mut self.data,
                &self.controls,
            )?;
        }
        Ok(())
    }
}
