//! The exception hierarchy: every error of the Rust API is raised as a subclass of
//! `signbot.SignbotError`, by domain.

use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;

create_exception!(
    signbot,
    SignbotError,
    PyException,
    "Base of every error signbot raises."
);
create_exception!(
    signbot,
    EmbodimentError,
    SignbotError,
    "An embodiment that cannot be loaded: unknown name, bad manifest or robot file."
);
create_exception!(
    signbot,
    MotionError,
    SignbotError,
    "A motion file that cannot be read or written, or arrays that are not a clip."
);
create_exception!(
    signbot,
    RetargetError,
    SignbotError,
    "Retargeting a clip onto an embodiment failed."
);
create_exception!(
    signbot,
    ControlError,
    SignbotError,
    "A controller, an episode or an environment failed (configuration, reference, tick)."
);
create_exception!(
    signbot,
    SimError,
    SignbotError,
    "A physics backend failed (unknown backend, world creation, step)."
);
create_exception!(
    signbot,
    PolicyError,
    SignbotError,
    "A policy that cannot be loaded or run (ONNX actor, PPO policy, layout file)."
);
create_exception!(
    signbot,
    ArgumentError,
    SignbotError,
    "An argument of the wrong shape, size or value."
);

/// A Rust error as a Python exception of class `E`.
pub(crate) fn to_py<E: pyo3::type_object::PyTypeInfo>(e: impl std::fmt::Display) -> PyErr {
    PyErr::new::<E, _>(e.to_string())
}

pub(crate) fn embodiment(e: impl std::fmt::Display) -> PyErr {
    to_py::<EmbodimentError>(e)
}
pub(crate) fn motion(e: impl std::fmt::Display) -> PyErr {
    to_py::<MotionError>(e)
}
pub(crate) fn retarget(e: impl std::fmt::Display) -> PyErr {
    to_py::<RetargetError>(e)
}
pub(crate) fn control(e: impl std::fmt::Display) -> PyErr {
    to_py::<ControlError>(e)
}
pub(crate) fn sim(e: impl std::fmt::Display) -> PyErr {
    to_py::<SimError>(e)
}
pub(crate) fn policy(e: impl std::fmt::Display) -> PyErr {
    to_py::<PolicyError>(e)
}
pub(crate) fn argument(e: impl std::fmt::Display) -> PyErr {
    to_py::<ArgumentError>(e)
}

/// Adds the exception classes to the module.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("SignbotError", py.get_type::<SignbotError>())?;
    m.add("EmbodimentError", py.get_type::<EmbodimentError>())?;
    m.add("MotionError", py.get_type::<MotionError>())?;
    m.add("RetargetError", py.get_type::<RetargetError>())?;
    m.add("ControlError", py.get_type::<ControlError>())?;
    m.add("SimError", py.get_type::<SimError>())?;
    m.add("PolicyError", py.get_type::<PolicyError>())?;
    m.add("ArgumentError", py.get_type::<ArgumentError>())?;
    Ok(())
}
