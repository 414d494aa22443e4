//! # signbot-core
//!
//! The ground floor of signbot, an SDK for humanoid robots that hold a sign-language conversation
//! (after the SignBot paper, Qiao et al.). Everything else builds on what is here:
//!
//! - [`spatial`]: the spatial algebra (rigid transforms, motions, forces, inertias);
//! - [`model`]: a robot model from URDF (links, joints, rigid bodies and frames) with validation;
//! - [`kinematics`]: forward kinematics, frame Jacobians, centre of mass;
//! - [`dynamics`]: RNEA, generalized gravity, CRBA, ABA;
//! - [`embodiment`]: a robot model plus what the controllers and the retargeter need (manifests);
//! - [`sim`]: the traits every physics backend implements ([`sim::PhysicsBackend`], [`sim::World`]);
//! - [`motion`]: the motion types (SMPL-X clips, the SMPL-X skeleton, robot references);
//! - [`cerebral`]: the traits of the language stack (translator, responder, generator);
//! - [`limits`]: the input policy (file sizes, decompressed sizes, object counts, depths, rates);
//! - [`side`], [`rotation`], [`fs`]: the small shared types and helpers below all of them.
//!
//! Units are SI; frames are z-up, x forward, right-handed. Quaternions name their order at every
//! boundary (the floating base's is **xyzw**). Kinematics and dynamics agree with pinocchio to
//! 1e-9 (see `tests/pinocchio_golden.rs`).

#![warn(missing_docs)]

pub mod cerebral;
pub mod dynamics;
pub mod embodiment;
pub mod fs;
pub mod kinematics;
pub mod limits;
pub mod model;
pub mod motion;
pub mod rotation;
pub mod side;
pub mod sim;
pub mod spatial;
