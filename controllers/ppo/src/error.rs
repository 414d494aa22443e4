//! The crate's error type.

use std::path::PathBuf;

/// Everything that can go wrong while configuring, training, checkpointing or exporting.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PpoError {
    /// A configuration value is out of range or inconsistent.
    #[error("invalid config: {field} = {value}: {reason}")]
    InvalidConfig {
        /// The field, as a dotted path (e.g. `ppo.clip`).
        field: String,
        /// The offending value.
        value: String,
        /// What it must be.
        reason: String,
    },
    /// The vectorized environment failed (reported by a [`crate::VecEnv`] implementation).
    #[error("environment: {detail}")]
    Env {
        /// What failed.
        detail: String,
    },
    /// The environment and the trainer disagree on a size (observations, actions, envs).
    #[error("size mismatch: {what}: expected {expected}, got {got}")]
    Size {
        /// What was compared.
        what: String,
        /// The size the trainer needs.
        expected: usize,
        /// The size given.
        got: usize,
    },
    /// The environment returned a NaN or infinite observation or reward.
    #[error("iteration {iteration}: the environment returned a non-finite {what} ({value}) for env {env}")]
    NonFiniteEnvData {
        /// The 1-based training iteration.
        iteration: u64,
        /// `observation` or `reward`, with the index.
        what: String,
        /// Which environment.
        env: usize,
        /// The value.
        value: f32,
    },
    /// A loss or the gradient norm became NaN or infinite: training stops (never continued).
    #[error("iteration {iteration}: non-finite {term} ({value}); training stopped")]
    NonFiniteLoss {
        /// The 1-based training iteration.
        iteration: u64,
        /// Which term (`policy loss`, `value loss`, `entropy`, `gradient norm`, …).
        term: String,
        /// Its value.
        value: f64,
    },
    /// The directly parameterized action std (rsl_rl's) left (0, ∞).
    #[error("iteration {iteration}: action std {action} is {value}; it must stay positive (try `StdParam::Log`)")]
    InvalidStd {
        /// The 1-based training iteration.
        iteration: u64,
        /// The action index.
        action: usize,
        /// Its std.
        value: f32,
    },
    /// Reading or writing a file (checkpoint, curve, plot, policy) failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// A checkpoint or policy file is malformed or does not match the network.
    #[error("{}: {detail}", path.display())]
    Format {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        detail: String,
    },
    /// A remote rollout worker ([`crate::remote_env`]) failed, broke the protocol, closed its
    /// connection or did not answer in time.
    #[error("rollout worker {worker} ({peer}): {detail}")]
    Worker {
        /// The worker's index (its environments are `worker · E ..`).
        worker: usize,
        /// Its address as the learner sees it.
        peer: String,
        /// What went wrong.
        detail: String,
    },
    /// Distributed rollouts failed outside any one worker: the workers did not all connect in
    /// time, or (on a worker) the learner could not be reached, refused it or broke the protocol.
    #[error("remote rollouts: {detail}")]
    Remote {
        /// What went wrong.
        detail: String,
    },
    /// The tensor backend (candle) failed.
    #[cfg(feature = "train")]
    #[error("tensor backend: {0}")]
    Tensor(#[from] candle_core::Error),
}

impl PpoError {
    pub(crate) fn config(field: &str, value: impl std::fmt::Display, reason: &str) -> Self {
        Self::InvalidConfig {
            field: field.to_owned(),
            value: value.to_string(),
            reason: reason.to_owned(),
        }
    }

    pub(crate) fn format(path: &std::path::Path, detail: impl Into<String>) -> Self {
        Self::Format {
            path: path.to_owned(),
            detail: detail.into(),
        }
    }

    pub(crate) fn io(path: &std::path::Path, source: std::io::Error) -> Self {
        Self::Io {
            path: path.to_owned(),
            source,
        }
    }
}
