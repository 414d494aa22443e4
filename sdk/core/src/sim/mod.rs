//! Simulated worlds: the backend traits every physics engine implements.
//!
//! A [`PhysicsBackend`] builds a [`World`] from a [`WorldSpec`] (plain data: URDF text, time step,
//! actuators, ground, initial state). A world is a *plant*: it is commanded
//! ([`World::command`]), stepped at physics rate ([`World::step`]) and read ([`World::state`]);
//! the same controller code runs against any backend, statically linked or loaded as a plugin.
//!
//! Every backend applies the SDK's one actuation law ([`CommandBuffer::torques`]) at physics rate,
//! so PD gains mean the same thing everywhere. [`reference::ReferenceBackend`] is the trivial
//! implementation beside the traits: the model's own articulated-body dynamics integrated in free
//! space (no contacts), used by the conformance suite as the reference.
//!
//! What every backend needs besides its engine is here too: the checks of a spec
//! ([`WorldSpec::resolve`], [`WorldSpec::check_environment`]), of a configuration
//! ([`normalized_configuration`]) and of a link-pose buffer ([`check_link_poses`]), the options
//! meant for one backend ([`backend_options`]), the bodies' mass properties under
//! [`DynamicsParams`] ([`DynamicsParams::body_inertias`], [`principal_axes`]) and the IMU reading
//! of a base ([`Imu::from_base_motion`]). DoFs driven kinematically
//! ([`WorldSpec::kinematic_joints`]) are honoured here once for every backend
//! ([`kinematic_joints`]).
//!
//! # Example
//! ```
//! use signbot_core::sim::{reference::ReferenceBackend, Command, PhysicsBackend, World, WorldSpec};
//!
//! let urdf = r#"<robot name="pendulum"><link name="base"/>
//!   <joint name="hinge" type="continuous"><parent link="base"/><child link="bob"/><axis xyz="0 1 0"/></joint>
//!   <link name="bob"><inertial><origin xyz="0 0 -1"/><mass value="1"/>
//!     <inertia ixx="1e-4" iyy="1e-4" izz="1e-4" ixy="0" ixz="0" iyz="0"/></inertial></link>
//! </robot>"#;
//! let mut spec = WorldSpec::from_urdf(urdf, false).unwrap();
//! spec.initial_q[0] = 0.5; // rad
//! let mut world = ReferenceBackend.create_world(&spec)?;
//! world.command(Command::Torque(&[0.0]))?;
//! for _ in 0..100 {
//!     world.step()?;
//! }
//! assert!(world.state().q[0] < 0.1, "the pendulum swings back");
//! # Ok::<(), signbot_core::sim::SimError>(())
//! ```

mod actuation;
mod error;
pub mod kinematic_joints;
mod mass_policy;
mod perturbation;
pub mod reference;
mod spec;
mod state;
mod support;

use std::fmt;

use nalgebra::{UnitQuaternion, Vector3};

use crate::spatial::Se3;

pub use actuation::{Actuator, Command, CommandBuffer};
pub use error::check_input;
pub use error::SimError;
pub use mass_policy::{MassChange, MassPolicy, NonPhysicalBody};
pub use perturbation::DynamicsParams;
pub use spec::{Ground, ResolvedSpec, WorldSpec};
pub use state::{Imu, RobotState};
pub use support::{
    backend_options, check_configuration, check_link_poses, normalized_configuration,
    principal_axes,
};

/// A pose in the world: position and orientation (quaternion **xyzw**).
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C)]
pub struct Pose {
    /// Position \[m\].
    pub position: [f64; 3],
    /// Orientation, quaternion x, y, z, w.
    pub orientation_xyzw: [f64; 4],
}

impl Pose {
    /// The pose of a position and a unit quaternion.
    pub fn new(position: &Vector3<f64>, orientation: &UnitQuaternion<f64>) -> Self {
        let c = orientation.coords;
        Self {
            position: (*position).into(),
            orientation_xyzw: [c[0], c[1], c[2], c[3]],
        }
    }

    /// The pose of a rigid transform (e.g. a link's world placement,
    /// [`crate::kinematics::link_pose`]).
    pub fn from_se3(transform: &Se3) -> Self {
        Self::new(&transform.translation, &transform.quaternion())
    }
}

/// The sizes of a world's state.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WorldDims {
    /// Configuration size.
    pub nq: usize,
    /// Velocity size.
    pub nv: usize,
    /// Actuated DoFs.
    pub dof: usize,
    /// Contact links reported.
    pub contacts: usize,
    /// Links (URDF links, in the model's order).
    pub links: usize,
}

/// A physics engine: builds worlds.
pub trait PhysicsBackend: Send + Sync + fmt::Debug {
    /// The backend's name (`rapier`, `mujoco`, ...).
    fn name(&self) -> &str;

    /// Builds a world. The robot starts at `spec.initial_q`, `spec.initial_v`, limp.
    fn create_world(&self, spec: &WorldSpec) -> Result<Box<dyn World>, SimError>;
}

/// A simulated robot in its world: a plant to command, step and read.
pub trait World: Send + fmt::Debug {
    /// The sizes of the state.
    fn dims(&self) -> WorldDims;

    /// Puts the robot at `q`, `v` (sizes nq, nv), time 0, limp, nominal dynamics kept as set.
    fn reset(&mut self, q: &[f64], v: &[f64]) -> Result<(), SimError>;

    /// Sets what the actuators do from the next step on. Invalid commands (wrong size, NaN) are
    /// refused and the previous command stays.
    fn command(&mut self, command: Command<'_>) -> Result<(), SimError>;

    /// Advances one physics step. A non-finite state is [`SimError::Diverged`]; the world then
    /// refuses to step until reset.
    fn step(&mut self) -> Result<(), SimError>;

    /// The state after the last step (or reset).
    fn state(&self) -> &RobotState;

    /// Changes the base's linear velocity by `delta` [m/s, world frame] (a push).
    fn push(&mut self, delta: [f64; 3]) -> Result<(), SimError>;

    /// Applies dynamics parameters (friction, gravity, gain scales, masses).
    fn set_dynamics(&mut self, params: &DynamicsParams) -> Result<(), SimError>;

    /// World poses of every link, in the model's link order (`out.len()` = `dims().links`).
    fn link_poses(&self, out: &mut [Pose]) -> Result<(), SimError>;
}
