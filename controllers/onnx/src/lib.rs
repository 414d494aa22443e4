//! ONNX policies for signbot: run an exported actor (Isaac Lab, rsl_rl, OmniH2O, ...) as a
//! [`signbot::control::policy::Policy`], and write trained actors as ONNX.
//!
//! * [`OnnxPolicy`] loads a model with one observation vector in and one action vector out
//!   (`[N]` or `[1, N]` float32; a dynamic batch is fixed to 1), checks both sizes against the
//!   observation layout and the action config at load, optimizes it with
//!   [tract](https://github.com/sonos/tract) (pure Rust, CPU) and runs it each control tick.
//!   Put it behind [`PolicyLowerBody`](signbot::control::policy::PolicyLowerBody) to drive the
//!   legs: see [`OnnxPolicy`] for loading the layout and action config from files.
//! * [`export_mlp`] / [`export_mlp_with`] write an MLP (`Gemm` + `Elu`/`Relu`/`Tanh`, opset 13)
//!   and [`export_signbot_actor`] SignBot's actor with its per-frame history encoder
//!   (`Slice`/`Reshape`/`Concat`), both readable by any ONNX runtime.
//!
//! * [`PolicyLayout`]: the TOML file beside an actor naming its observation and action joints;
//!   [`PolicyLayout::lower_body`] loads the actor behind a `PolicyLowerBody`.
//!
//! Errors are [`OnnxPolicyError`]; they convert into [`signbot::control::ControlError`].

#![warn(missing_docs)]

mod error;
mod export;
mod layout;
mod policy;

pub use error::{OnnxPolicyError, Side};
pub use export::{
    export_mlp, export_mlp_with, export_signbot_actor, Activation, BatchDim, DenseLayer,
    ExportOptions, SignbotActor, IR_VERSION, OPSET,
};
pub use layout::{PolicyLayout, MAX_LAYOUT_BYTES};
pub use policy::OnnxPolicy;
