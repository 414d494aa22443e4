//! Errors of building and stepping a simulated world.

/// Why a world could not be built, commanded or stepped.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// The world specification is unusable (bad URDF, wrong sizes, non-positive dt, ...).
    #[error("invalid world spec: {detail}")]
    InvalidSpec {
        /// What is wrong.
        detail: String,
    },
    /// Moving bodies whose mass properties no physics engine can simulate (no mass, a
    /// singular inertia, one breaking the triangle inequality), each with its reason; the
    /// spec's [`MassPolicy`](super::MassPolicy) names the options that fix them.
    #[error("invalid world spec: {} moving bod{} cannot be simulated: {}", bodies.len(), if bodies.len() == 1 { "y" } else { "ies" }, bodies.iter().map(ToString::to_string).collect::<Vec<_>>().join("; "))]
    NonPhysical {
        /// The bodies, by link.
        bodies: Vec<super::NonPhysicalBody>,
    },
    /// A spec option names a joint the model has no DoF of (or a pattern matching none).
    #[error("invalid world spec: {option}: {detail}")]
    UnknownJoint {
        /// The option (`kinematic_joints`).
        option: String,
        /// The name or pattern, and what the model has instead.
        detail: String,
    },
    /// A command or reset state of the wrong size or with non-finite values. The world is
    /// unchanged.
    #[error("invalid {what}: {detail}")]
    InvalidInput {
        /// Which input (`pd targets`, `torques`, `reset q`, ...).
        what: String,
        /// What is wrong.
        detail: String,
    },
    /// The simulation blew up (non-finite state or a solver failure). The world must be reset.
    #[error("simulation diverged at t = {time:.4} s: {detail}")]
    Diverged {
        /// Simulated time \[s\].
        time: f64,
        /// What was seen.
        detail: String,
    },
    /// The backend cannot do this.
    #[error("unsupported by backend '{backend}': {what}")]
    Unsupported {
        /// The backend.
        backend: String,
        /// What was asked.
        what: String,
    },
    /// Any other failure inside a backend (or a plugin that reported or panicked).
    #[error("backend '{backend}': {message}")]
    Backend {
        /// The backend.
        backend: String,
        /// Its message.
        message: String,
    },
}

/// Checks that `values` has `expected` finite entries (for backends validating their inputs).
pub fn check_input(what: &'static str, values: &[f64], expected: usize) -> Result<(), SimError> {
    if values.len() != expected {
        return Err(SimError::InvalidInput {
            what: what.into(),
            detail: format!("has {} values, the world needs {expected}", values.len()),
        });
    }
    if let Some(i) = values.iter().position(|x| !x.is_finite()) {
        return Err(SimError::InvalidInput {
            what: what.into(),
            detail: format!("value {i} is {}", values[i]),
        });
    }
    Ok(())
}
