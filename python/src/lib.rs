//! The native module of the `signbot` Python package (`signbot._native`), built by maturin
//! (pyo3, abi3 for Python ≥ 3.10): embodiments, motion I/O, retargeting, episodes, policies,
//! the vectorized SignBot environment behind `signbot.gym`, and the rollout worker of
//! `signbot train --ray` (`signbot.ray.train_workers`). Arrays cross as numpy arrays;
//! every error of the Rust API is raised as a subclass of `signbot.SignbotError`; the long
//! calls (retargeting, episodes, environment steps) release the GIL.
//!
//! The Python side (`python/python/signbot/`) wraps these in the package's public API.

mod embodiment;
mod env;
mod episode;
mod errors;
mod motion;
mod rollout_worker;

use pyo3::prelude::*;

/// The native module.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    errors::register(m)?;
    m.add_class::<embodiment::PyEmbodiment>()?;
    m.add_class::<motion::PyMotion>()?;
    m.add_class::<motion::PyReference>()?;
    m.add_class::<episode::PyPolicy>()?;
    m.add_class::<env::PyVecEnv>()?;
    m.add_function(wrap_pyfunction!(motion::read_motion, m)?)?;
    m.add_function(wrap_pyfunction!(motion::read_reference, m)?)?;
    m.add_function(wrap_pyfunction!(motion::_reference_from_bytes, m)?)?;
    m.add_function(wrap_pyfunction!(motion::retarget, m)?)?;
    m.add_function(wrap_pyfunction!(motion::retarget_file, m)?)?;
    m.add_function(wrap_pyfunction!(motion::retarget_files, m)?)?;
    m.add_function(wrap_pyfunction!(episode::run_episode, m)?)?;
    m.add_function(wrap_pyfunction!(episode::write_onnx_mlp, m)?)?;
    m.add_function(wrap_pyfunction!(rollout_worker::serve_rollout_worker, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
