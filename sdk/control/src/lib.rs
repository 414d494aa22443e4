//! Control: the paper's decoupled controller (the "cerebellum").
//!
//! Each control tick the [`UpperTracker`] turns the retargeted reference into PD targets for the
//! torso, arms, wrists and hands, and the [`LowerBodyController`] keeps the robot standing (legs)
//! or the base in place (wheels). [`DecoupledController`] runs both; the RL crate's
//! `signbot_rl::episode::EpisodeRunner` steps a world at physics rate under them and scores the
//! episode.
//!
//! Both traits are small and object-safe; beside each sits a trivial implementation
//! ([`PdStand`] for the lower body, [`tracker::ReferenceTracker`] for the upper body).

#![warn(missing_docs)]

mod balance;
mod decoupled;
mod error;
mod lower;
pub mod observation;
pub mod policy;
mod reference;
pub mod tracker;

pub use balance::AnkleBalance;
pub use decoupled::DecoupledController;
pub use error::ControlError;
pub use lower::{PdStand, WholeBodyPd};
pub use reference::{ReferenceSample, ReferenceSampler};
pub use signbot_core::rotation::roll_pitch_yaw;
pub use tracker::{ReferenceTracker, TrackerConfig};

use std::fmt;

use signbot_core::sim::RobotState;

/// What a controller sees at one control tick.
#[derive(Debug, Clone, Copy)]
pub struct ControlInput<'a> {
    /// Episode time \[s\] (simulated).
    pub time: f64,
    /// Control period \[s\] (1 / control rate).
    pub period: f64,
    /// The robot's state after the last physics step.
    pub state: &'a RobotState,
    /// The reference at the current reference time τ.
    pub reference: &'a ReferenceSample,
    /// The reference a little ahead (τ + preview, SignBot: 0.1 s): what a policy observes.
    pub preview: &'a ReferenceSample,
}

/// PD targets and feed-forward torques for every DoF (canonical order), what a controller
/// writes. Each controller writes only its own DoFs.
#[derive(Debug, Clone, PartialEq)]
pub struct JointTargets {
    /// Position targets q* [rad or m].
    pub q: Vec<f64>,
    /// Feed-forward torques [N·m or N], added before clipping.
    pub feedforward: Vec<f64>,
}

impl JointTargets {
    /// Targets at `q` with zero feed-forward.
    pub fn new(q: &[f64]) -> Self {
        Self {
            q: q.to_vec(),
            feedforward: vec![0.0; q.len()],
        }
    }

    /// Number of DoFs.
    pub fn dof(&self) -> usize {
        self.q.len()
    }

    /// Whether every value is finite.
    pub fn is_finite(&self) -> bool {
        self.q
            .iter()
            .chain(&self.feedforward)
            .all(|x| x.is_finite())
    }
}

/// Upper-body imitation: reference → PD targets for its DoFs (torso, arms, wrists, hands).
pub trait UpperTracker: Send + fmt::Debug {
    /// The DoFs this tracker writes (canonical indices).
    fn dofs(&self) -> &[usize];

    /// Starts an episode from the current state.
    fn reset(&mut self, input: &ControlInput<'_>) -> Result<(), ControlError>;

    /// Writes targets for [`dofs`](Self::dofs) into `out`.
    fn update(
        &mut self,
        input: &ControlInput<'_>,
        out: &mut JointTargets,
    ) -> Result<(), ControlError>;
}

/// Keeps the base where the reference wants it: balance (legs) or base motion (wheels).
pub trait LowerBodyController: Send + fmt::Debug {
    /// A short name for reports (`pd_stand`, `ppo`, `mpc`, ...).
    fn name(&self) -> &str;

    /// The DoFs this controller writes (canonical indices). They take precedence over the upper
    /// tracker's where both name a DoF (SignBot's policy drives the torso as well).
    fn dofs(&self) -> &[usize];

    /// Starts an episode from the current state.
    fn reset(&mut self, input: &ControlInput<'_>) -> Result<(), ControlError>;

    /// Writes targets for [`dofs`](Self::dofs) into `out`. `out` already holds the upper
    /// tracker's targets for this tick.
    fn update(
        &mut self,
        input: &ControlInput<'_>,
        out: &mut JointTargets,
    ) -> Result<(), ControlError>;

    /// Why the last update fell back to a safe command instead of its normal output (a failed
    /// solve, ...), if it did.
    fn fallback(&self) -> Option<&str> {
        None
    }
}
