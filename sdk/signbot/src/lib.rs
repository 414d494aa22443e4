//! # signbot
//!
//! An SDK for humanoid robots that hold a sign-language conversation (after the SignBot paper,
//! Qiao et al.). This crate is the facade: it re-exports the SDK's layer crates under one name, so
//! `use signbot::…` reaches every part. A plugin or a tool that needs only one layer can depend on
//! that crate alone (a physics backend needs `signbot-core` and `signbot-plugin`); see
//! `ARCHITECTURE.md` for the map.
//!
//! | module | crate | what |
//! |---|---|---|
//! | [`spatial`], [`model`], [`kinematics`], [`dynamics`] | `signbot-core` | the robot model and rigid-body algorithms |
//! | [`embodiment`], [`sim`], [`cerebral`] | `signbot-core` | manifests, the backend traits, the cerebral traits |
//! | [`motion`] | `signbot-core` + `signbot-motion-io` | motion types and every file reader and writer ([`motion::io`]) |
//! | [`mesh`] | `signbot-mesh-io` | URDF mesh paths (`package://`) and STL/OBJ files |
//! | [`retarget`] | `signbot-retarget` | human motion → robot reference |
//! | [`control`] | `signbot-control` + `signbot-rl` | tracker, lower bodies, policy, observation; the RL episode, rewards, randomization |
//! | [`metrics`] | `signbot-metrics` | the paper's tracking, text and motion metrics |
//! | [`plugin`] | `signbot-plugin` | the C ABI, the export macros and the host loader |
//!
//! Units are SI; frames are z-up, x forward, right-handed. Quaternions name their order at every
//! boundary (the floating base's is **xyzw**).

#![warn(missing_docs)]

pub use signbot_core::{
    cerebral, dynamics, embodiment, fs, kinematics, limits, model, rotation, side, sim, spatial,
};
pub use signbot_mesh_io as mesh;
pub use signbot_metrics as metrics;
pub use signbot_plugin as plugin;
pub use signbot_plugin::{export_backend, export_cerebral, export_embodiments};
pub use signbot_retarget as retarget;

/// Motion data: the types of [`signbot_core::motion`] and the readers and writers of
/// [`signbot_motion_io`] as [`motion::io`].
pub mod motion {
    pub use signbot_core::motion::*;
    pub use signbot_motion_io as io;
}

/// Control: the runtime controllers of [`signbot_control`] and the RL environment of
/// [`signbot_rl`] ([`control::episode`], [`control::reward`], [`control::randomize`]).
pub mod control {
    pub use signbot_control::*;
    pub use signbot_rl::{episode, randomize, reward};
}
