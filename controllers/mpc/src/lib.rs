//! Model predictive control of a wheeled (differential-drive) base: the lower-body controller of
//! the wheeled W1, after the SignBot paper's decoupled policy ("the lower body keeps the base
//! still or on course").
//!
//! [`WheeledMpc`] implements [`LowerBodyController`](signbot::control::LowerBodyController).
//! Each control tick it
//!
//! 1. measures the pose of the axle midpoint `(x, y, θ)` and the wheel speeds,
//! 2. picks the goal ([`BaseGoal`]: by default the reference's root pose and heading; or a fixed
//!    pose, a fixed heading, or "face this point") and the mode: [`Mode::Hold`] near the goal,
//!    [`Mode::Approach`] (face the goal point and drive) beyond `approach_radius`, since a
//!    differential drive cannot close a sideways error in place,
//! 3. linearises the unicycle model with wheel-speed lag along the previous tick's plan and
//!    solves a QP over the horizon ([`qp`]) with [Clarabel](https://crates.io/crates/clarabel)
//!    ([`solver`]): hard wheel speed limits (URDF) and acceleration limits (configured), and
//! 4. sends the first command to the wheel actuators.
//!
//! # Output
//! The W1's wheel actuators are position servos with soft gains (Kp 20, Kd 2). For a commanded
//! wheel rate ω the controller writes
//!
//! * `q*`: the wheel's trajectory — the integral of the commanded rate — at mid-tick. The
//!   trajectory is re-anchored to within `windup_limit` of the measured angle each tick, so the
//!   servo's position term is a bounded integral action (it overcomes caster friction and the
//!   arms' reaction) that does not "remember" a push the MPC is already correcting.
//! * `feedforward`: `kd · ω` (without it the damping term `−kd q̇` would brake every commanded
//!   motion: at 1 m/s that is 22 N·m per wheel, made up only by a 1.1 rad position lag) plus the
//!   inertia term `Sᵀ M(q) S · ω̇` — the torque that accelerates the whole rolling robot as
//!   commanded, from the SDK's mass matrix at the measured configuration.
//!
//! The torso-column joints the body retargeting does not drive (W1: ANKLE, KNEE, BUTTOCK; WAIST
//! follows the human spine) are held at the default pose with gravity compensation.
//!
//! # Failure
//! A failed solve or a non-finite input is never sent: the wheels decelerate to zero within the
//! acceleration limit and [`fallback`](signbot::control::LowerBodyController::fallback) says
//! why; the next tick tries again.

#![warn(missing_docs)]

mod config;
mod controller;
pub mod drive;
mod error;
mod goal;
pub mod qp;
mod report;
pub mod solver;

pub use config::{FeedForward, MpcConfig, MpcWeights, Workspace};
pub use controller::WheeledMpc;
pub use drive::DiffDrive;
pub use error::MpcError;
pub use goal::{BaseGoal, HeadingGoal, MpcHandle, PositionGoal};
pub use report::{Mode, Outcome, TickReport};

/// The controller's name in reports.
pub const NAME: &str = "mpc";
