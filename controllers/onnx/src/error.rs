//! What can go wrong loading, running or writing an ONNX policy.

use std::fmt;

use signbot::control::ControlError;

/// Which side of a policy a size belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Side {
    /// The model's input: the observation.
    Input,
    /// The model's output: the action.
    Output,
}

impl fmt::Display for Side {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Side::Input => "input",
            Side::Output => "output",
        })
    }
}

/// An error of this crate. Every variant that concerns a model names its file (or `<bytes>`
/// for a model given as bytes); those that come from tract carry tract's message, with its
/// context chain.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum OnnxPolicyError {
    /// The file could not be read (missing, a directory, no permission).
    #[error("cannot read the ONNX file {file}: {message}")]
    Read {
        /// The path.
        file: String,
        /// The operating system's message.
        message: String,
    },
    /// The bytes are not an ONNX model: not a protobuf `ModelProto` (another format, or a
    /// truncated or corrupted file), a `ModelProto` without a graph or nodes, a graph output
    /// that no node writes, or a graph malformed enough that tract panicked reading it.
    #[error("{file} is not an ONNX model (truncated, corrupted or another format?): {message}")]
    NotOnnx {
        /// The path, or `<bytes>`.
        file: String,
        /// What the decoder said.
        message: String,
    },
    /// The graph uses an operator that tract does not implement.
    #[error("{file}: node '{node}' uses the operator '{op}'{}, which tract does not support: {message}",
        if domain.is_empty() { String::new() } else { format!(" of the domain '{domain}'") })]
    UnsupportedOp {
        /// The path, or `<bytes>`.
        file: String,
        /// The operator type (`op_type`).
        op: String,
        /// Its domain (empty for the default `ai.onnx`).
        domain: String,
        /// The node's name (or its first output's, when it has none).
        node: String,
        /// tract's message.
        message: String,
    },
    /// The model's interface is not one observation vector in and one action vector out:
    /// several inputs or outputs, a non-float32 type, a rank other than `[N]` / `[1, N]`, a
    /// batch other than 1 or a dynamic feature size.
    #[error("{file}: {detail}")]
    Interface {
        /// The path, or `<bytes>`.
        file: String,
        /// What the interface is and what is expected.
        detail: String,
    },
    /// The model's input or output size differs from the observation or action size expected.
    #[error("{file}: the ONNX {side} '{name}' {verb} {model} values, {expected_from} has {expected}",
        verb = if *side == Side::Input { "takes" } else { "gives" })]
    SizeMismatch {
        /// The path, or `<bytes>`.
        file: String,
        /// Which side.
        side: Side,
        /// The input's or output's name in the graph.
        name: String,
        /// The model's size on that side.
        model: usize,
        /// The size expected.
        expected: usize,
        /// Where the expected size comes from (`the observation layout 'signbot_h1'`, ...).
        expected_from: String,
    },
    /// tract could not read, analyse, type or optimize the graph (a malformed tensor or
    /// attribute, inconsistent shapes, weights that do not fit, ...).
    #[error("{file}: tract cannot prepare the model: {message}")]
    Model {
        /// The path, or `<bytes>`.
        file: String,
        /// tract's message.
        message: String,
    },
    /// tract failed while running the model.
    #[error("{file}: inference failed: {message}")]
    Run {
        /// The path, or `<bytes>`.
        file: String,
        /// tract's message.
        message: String,
    },
    /// A policy layout file that cannot be read or is not a layout.
    #[error("the policy layout {file}: {message}")]
    Layout {
        /// The path.
        file: String,
        /// What is wrong (the operating system's or TOML's message).
        message: String,
    },
    /// A network given to an exporter is inconsistent (layer sizes that do not chain, a weight
    /// matrix of the wrong length, ...).
    #[error("cannot export the network: {detail}")]
    InvalidNetwork {
        /// What is wrong, naming the layer.
        detail: String,
    },
}

impl From<OnnxPolicyError> for ControlError {
    /// Load and export errors become [`ControlError::InvalidConfig`] (`what` = "ONNX policy");
    /// inference errors [`ControlError::Controller`] (controller `onnx`).
    fn from(e: OnnxPolicyError) -> Self {
        match e {
            OnnxPolicyError::Run { .. } => ControlError::Controller {
                controller: "onnx".into(),
                detail: e.to_string(),
            },
            _ => ControlError::InvalidConfig {
                what: "ONNX policy".into(),
                detail: e.to_string(),
            },
        }
    }
}

/// tract's message with its context chain (`outer: inner: ...`).
pub(crate) fn chain(e: &tract_onnx::prelude::TractError) -> String {
    format!("{e:#}")
}
