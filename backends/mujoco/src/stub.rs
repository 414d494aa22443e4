//! The world of a build without MuJoCo (the `mujoco` feature off): it cannot be created, and
//! says how to get MuJoCo. The type exists so code naming [`MujocoWorld`] builds either way.

use std::convert::Infallible;
use std::fmt;

use signbot_core::model::RobotModel;
use signbot_core::sim::{
    Command, DynamicsParams, Pose, RobotState, SimError, World, WorldDims, WorldSpec,
};

use crate::settings::Settings;
use crate::{HOW_TO_GET_MUJOCO, NAME};

/// The error of every attempt to use MuJoCo in this build.
pub(crate) fn init() -> Result<(), SimError> {
    Err(SimError::Unsupported {
        backend: NAME.into(),
        what: format!(
            "simulating: this build of signbot-backend-mujoco has no MuJoCo (cargo feature \
             `mujoco` off); {HOW_TO_GET_MUJOCO}"
        ),
    })
}

/// A world of the MuJoCo backend. In this build (without the `mujoco` feature) none can exist:
/// [`MujocoWorld::new`] returns the error of [`crate::availability`].
pub struct MujocoWorld {
    never: Infallible,
}

impl fmt::Debug for MujocoWorld {
    fn fmt(&self, _: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.never {}
    }
}

impl MujocoWorld {
    /// Always the error of [`crate::availability`] in this build.
    pub fn new(spec: &WorldSpec) -> Result<Self, SimError> {
        // A bad spec is still reported as such.
        crate::mjcf_from_spec(spec)?;
        init().map(|()| unreachable!("init fails without MuJoCo"))
    }

    /// The model the world simulates.
    pub fn model(&self) -> &RobotModel {
        match self.never {}
    }

    /// The settings in force.
    pub fn settings(&self) -> &Settings {
        match self.never {}
    }

    /// The MJCF the world was built from.
    pub fn mjcf(&self) -> &str {
        match self.never {}
    }

    /// Mesh collision shapes that were skipped (`link: file`).
    pub fn skipped_meshes(&self) -> &[String] {
        match self.never {}
    }

    /// The moving bodies' total mass as MuJoCo holds it \[kg\].
    pub fn mujoco_total_mass(&self) -> f64 {
        match self.never {}
    }

    /// The moving bodies' centre of mass as MuJoCo computes it, world frame \[m\].
    pub fn mujoco_center_of_mass(&self) -> nalgebra::Vector3<f64> {
        match self.never {}
    }
}

impl World for MujocoWorld {
    fn dims(&self) -> WorldDims {
        match self.never {}
    }

    fn reset(&mut self, _: &[f64], _: &[f64]) -> Result<(), SimError> {
        match self.never {}
    }

    fn command(&mut self, _: Command<'_>) -> Result<(), SimError> {
        match self.never {}
    }

    fn step(&mut self) -> Result<(), SimError> {
        match self.never {}
    }

    fn state(&self) -> &RobotState {
        match self.never {}
    }

    fn push(&mut self, _: [f64; 3]) -> Result<(), SimError> {
        match self.never {}
    }

    fn set_dynamics(&mut self, _: &DynamicsParams) -> Result<(), SimError> {
        match self.never {}
    }

    fn link_poses(&self, _: &mut [Pose]) -> Result<(), SimError> {
        match self.never {}
    }
}
