//! What one tick of the controller did: the mode it is in, how its command was made, and the
//! figures of the tick (read through the controller or its handle).

use crate::solver::SolveInfo;

/// What the base is doing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Mode {
    /// Holding (or tracking) the goal pose: heading toward the goal heading, position error
    /// corrected along it.
    #[default]
    Hold,
    /// Farther than `approach_radius` from the goal: facing the goal point and driving to it
    /// (`reverse`: backwards, when the goal is behind).
    Approach {
        /// Driving backwards.
        reverse: bool,
    },
}

/// How a tick's command was made.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Outcome {
    /// No tick yet.
    #[default]
    Idle,
    /// The QP was solved and its first command applied.
    Solved(SolveInfo),
    /// Safe stop: wheels decelerated toward zero within the acceleration limit. The reason.
    Fallback(String),
}

/// What the controller did in one tick (see [`MpcHandle::last_tick`](crate::MpcHandle::last_tick) and
/// [`WheeledMpc::last_tick`](crate::WheeledMpc::last_tick)).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TickReport {
    /// Episode time of the tick \[s\].
    pub time: f64,
    /// Mode after the tick.
    pub mode: Mode,
    /// Solved or fell back.
    pub outcome: Outcome,
    /// Commanded wheel joint rates `[left, right]` \[rad/s\] (joint convention).
    pub wheel_speed: [f64; 2],
    /// Commanded wheel joint accelerations over the tick `[left, right]` \[rad/s²\].
    pub wheel_acceleration: [f64; 2],
    /// Measured pose of the axle midpoint `[x, y, yaw]` \[m, m, rad\] (yaw unwrapped).
    pub pose: [f64; 3],
    /// The goal pose used `[x, y, yaw]` (yaw unwrapped next to the pose's).
    pub goal: [f64; 3],
    /// How far the QP's first command had to be clipped onto the hard limits \[rad/s\] (solver
    /// tolerance; 0 on a fallback).
    pub clipped: f64,
    /// Wall time of the whole update \[s\].
    pub update_time: f64,
}
