//! `signbot._native.serve_rollout_worker`: one rollout worker of `signbot train --ray`
//! (`signbot_ppo::remote_env`), run by the Ray actors of `signbot.ray.train_workers`. It
//! connects to the learner, builds the environments the learner sends (this build's built-in
//! embodiments and backends) and serves their resets and steps until the learner closes the
//! session, with the GIL released throughout.

use std::path::Path;
use std::time::Duration;

use pyo3::prelude::*;
use pyo3::types::PyDict;

use signbot::embodiment::EmbodimentSpec;
use signbot::sim::PhysicsBackend;
use signbot_ppo::remote_env::{serve_worker, WorkerOptions, WorkerResolver};

use crate::errors;

/// This build's embodiments and backends, by name (without the GIL: errors as text).
#[derive(Debug)]
struct Resolver;

impl WorkerResolver for Resolver {
    fn embodiment(&self, name: &str) -> Result<EmbodimentSpec, String> {
        let (_, load) = crate::embodiment::BUILTIN
            .iter()
            .find(|(n, _)| *n == name)
            .ok_or_else(|| {
                let names: Vec<&str> = crate::embodiment::BUILTIN.iter().map(|(n, _)| *n).collect();
                format!(
                    "'{name}' is not a built-in embodiment of this signbot package ({})",
                    names.join(", ")
                )
            })?;
        load().map_err(|e| e.to_string())
    }

    fn backend(&self, name: &str) -> Result<Box<dyn PhysicsBackend>, String> {
        match name {
            "rapier" => Ok(Box::new(signbot_backend_rapier::RapierBackend)),
            // Without the crate's `mujoco` feature this backend explains how to get MuJoCo.
            "mujoco" => Ok(Box::new(signbot_backend_mujoco::MujocoBackend)),
            "reference" => Ok(Box::new(signbot::sim::reference::ReferenceBackend)),
            path if Path::new(path).is_file() => {
                let plugin =
                    signbot::plugin::Plugin::load(Path::new(path)).map_err(|e| e.to_string())?;
                Ok(Box::new(plugin.backend().map_err(|e| e.to_string())?))
            }
            other => Err(format!(
                "unknown backend '{other}' on this node: expected rapier, mujoco, reference or a plugin library path"
            )),
        }
    }
}

fn seconds(what: &str, s: f64) -> PyResult<Duration> {
    Duration::try_from_secs_f64(s)
        .ok()
        .filter(|d| !d.is_zero())
        .ok_or_else(|| {
            errors::argument(format!(
                "{what} = {s}: must be a positive number of seconds"
            ))
        })
}

/// Serves one rollout worker of `signbot train --ray` until the learner ends the session;
/// returns what it did (`worker`, `first_env`, `num_envs`, `resets`, `steps`). `address` is the
/// learner's `host:port`, `token` its session token; `threads` steps the environments (default:
/// one per core). Raises `ControlError` when the learner cannot be reached, refuses the worker,
/// breaks the protocol or stops without closing, or the environments fail.
#[pyfunction]
#[pyo3(signature = (address, token, threads=None, connect_timeout=60.0, idle_timeout=3600.0))]
pub(crate) fn serve_rollout_worker<'py>(
    py: Python<'py>,
    address: &str,
    token: u64,
    threads: Option<usize>,
    connect_timeout: f64,
    idle_timeout: f64,
) -> PyResult<Bound<'py, PyDict>> {
    if threads == Some(0) {
        return Err(errors::argument("threads = 0: must be at least 1"));
    }
    let options = WorkerOptions {
        connect_timeout: seconds("connect_timeout", connect_timeout)?,
        idle_timeout: seconds("idle_timeout", idle_timeout)?,
        threads,
    };
    let summary = py
        .detach(|| serve_worker(address, token, &Resolver, &options))
        .map_err(errors::control)?;
    let out = PyDict::new(py);
    out.set_item("worker", summary.worker)?;
    out.set_item("first_env", summary.first_env)?;
    out.set_item("num_envs", summary.num_envs)?;
    out.set_item("resets", summary.resets)?;
    out.set_item("steps", summary.steps)?;
    Ok(out)
}
