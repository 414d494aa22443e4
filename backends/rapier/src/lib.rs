//! # signbot-backend-rapier
//!
//! The [rapier](https://rapier.rs) physics backend of signbot: [`RapierBackend`] (name
//! `rapier`) builds a [`RapierWorld`] from a [`WorldSpec`], implementing the SDK's
//! [`PhysicsBackend`] and [`World`] traits.
//!
//! The robot is a rapier **reduced-coordinate multibody** (`MultibodyJointSet`): one rigid body
//! per body of the SDK's [`RobotModel`](signbot_core::model::RobotModel) (fixed links merged), its
//! mass properties set from the model (colliders are massless), one revolute or prismatic
//! multibody joint per DoF with its position limits, the root free (floating base) or fixed.
//! Collision primitives become colliders, and meshes their convex hulls (see [`MeshPolicy`]); the robot does not collide with itself unless `self_collision` is set, and
//! never parent with child. The ground is a half-space below z = 0.
//!
//! # Conventions
//! State in the SDK's conventions (those of pinocchio): floating base
//! `q = [x, y, z, qx, qy, qz, qw, joints]` (the root link's origin and orientation, **xyzw**),
//! `v = [v_lin, ω]` of the root link origin **in the root link frame**, then joint rates in the
//! model's canonical (depth-first) DoF order, mapped to rapier's multibody links by body.
//!
//! # Actuation
//! PD commands are **implicit** by default (see [`PdMode`]): while the SDK's law
//! `τ = Kp (q* − q) − Kd q̇ + τ_ff` stays within the torque limit, it is a joint spring and
//! damper integrated implicitly (backward Euler) in rapier's multibody solve — exactly the
//! torque `Kp (q* − q⁺) − Kd q̇⁺ + τ_ff` at the end of the (sub)step, with no time-step
//! stability limit; once it saturates, a force-limited rapier joint motor (also implicit)
//! applies it clipped to ±limit. Raw torques and a feed-forward without stiffness are
//! explicit joint efforts (equal and opposite torques/forces on child and parent body).
//! `RobotState::tau` is the torque the drives applied during the step (see
//! `README.md`). Rest positions are clamped to the joints' ranges.
//!
//! # Settings and precision
//! [`Settings`] lists the `WorldSpec::options` keys (solver substeps, PD mode, self-collision,
//! `split_links` to trade hand-attachment accuracy for a several-fold speed-up). rapier runs in
//! double precision by default (feature `f64`; `f32` is available): single precision alone makes
//! a gravity-compensated H1 drift 4.6e-3 rad in 2 s, double 3e-13 rad, at the same speed.
//!
//! # Example
//! ```
//! use signbot_core::sim::{Command, PhysicsBackend, WorldSpec};
//! use signbot_backend_rapier::RapierBackend;
//!
//! let urdf = r#"<robot name="pendulum"><link name="base"/>
//!   <joint name="hinge" type="continuous"><parent link="base"/><child link="bob"/><axis xyz="0 1 0"/></joint>
//!   <link name="bob"><inertial><origin xyz="0 0 -1"/><mass value="1"/>
//!     <inertia ixx="1e-4" iyy="1e-4" izz="1e-4" ixy="0" ixz="0" iyz="0"/></inertial></link>
//! </robot>"#;
//! let mut spec = WorldSpec::from_urdf(urdf, false).unwrap();
//! spec.initial_q[0] = 0.5; // rad
//! let mut world = RapierBackend.create_world(&spec)?;
//! world.command(Command::Torque(&[0.0]))?;
//! for _ in 0..100 {
//!     world.step()?;
//! }
//! assert!(world.state().q[0] < 0.1, "the pendulum swings back");
//! # Ok::<(), signbot_core::sim::SimError>(())
//! ```

#![warn(missing_docs)]

#[cfg(not(any(feature = "f32", feature = "f64")))]
compile_error!("enable the `f32` (default) or the `f64` feature of signbot-backend-rapier");

#[cfg(all(feature = "f32", not(feature = "f64")))]
use rapier3d as rapier;
#[cfg(feature = "f64")]
use rapier3d_f64 as rapier;

mod convert;
mod mesh;
mod robot;
mod settings;
mod world;

use signbot_core::sim::{PhysicsBackend, SimError, World, WorldSpec};

pub use settings::{MeshPolicy, PdMode, Settings};
pub use world::RapierWorld;

/// The backend's name.
pub const NAME: &str = "rapier";

/// Whether rapier runs in double precision (the `f64` feature).
pub const DOUBLE_PRECISION: bool = cfg!(feature = "f64");

/// The rapier physics backend (name `rapier`).
#[derive(Debug, Clone, Copy, Default)]
pub struct RapierBackend;

impl PhysicsBackend for RapierBackend {
    fn name(&self) -> &str {
        NAME
    }

    fn create_world(&self, spec: &WorldSpec) -> Result<Box<dyn World>, SimError> {
        // DoFs driven kinematically: the SDK builds the reduced model, this backend simulates it.
        if let Some(world) = signbot_core::sim::kinematic_joints::create_world(self, spec)? {
            return Ok(world);
        }
        RapierWorld::new(spec).map(|w| Box::new(w) as Box<dyn World>)
    }
}
