//! Episodes (as `signbot run` runs them), policies, backends.

use std::path::{Path, PathBuf};

use numpy::{PyArray2, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;

use signbot::control::episode::{EpisodeConfig, EpisodeRunner, StartPose};
use signbot::control::policy::Policy;
use signbot::control::randomize::{Pushes, Randomization};
use signbot::control::{
    AnkleBalance, DecoupledController, LowerBodyController, PdStand, ReferenceSampler, WholeBodyPd,
};
use signbot::embodiment::{EmbodimentSpec, LowerBodyKind};
use signbot::sim::{PhysicsBackend, WorldSpec};

use crate::embodiment::PyEmbodiment;
use crate::errors;
use crate::motion::PyReference;

/// A physics backend by name (`rapier`, `mujoco`, `reference`) or plugin library path.
pub(crate) fn backend(name: &str) -> PyResult<Box<dyn PhysicsBackend>> {
    match name {
        "rapier" => Ok(Box::new(signbot_backend_rapier::RapierBackend)),
        // Without the crate's `mujoco` feature this backend explains how to get MuJoCo.
        "mujoco" => Ok(Box::new(signbot_backend_mujoco::MujocoBackend)),
        "reference" => Ok(Box::new(signbot::sim::reference::ReferenceBackend)),
        path if Path::new(path).is_file() => {
            let plugin = signbot::plugin::Plugin::load(Path::new(path)).map_err(errors::sim)?;
            Ok(Box::new(plugin.backend().map_err(errors::sim)?))
        }
        other => Err(errors::sim(format!(
            "unknown backend '{other}': expected rapier, mujoco, reference or a plugin library path"
        ))),
    }
}

/// A policy file: an ONNX actor (`.onnx`, with its layout file) or a trained PPO policy
/// directory (`signbot train --out`).
pub(crate) fn lower_body(
    lower: Option<&str>,
    spec: &EmbodimentSpec,
    policy: Option<&Path>,
    layout: Option<&Path>,
) -> PyResult<Box<dyn LowerBodyController>> {
    let is_onnx = policy.is_some_and(|p| p.extension().is_some_and(|e| e == "onnx"));
    // The defaults of `signbot run` without a policy found: MPC for a wheeled base, the PD stand
    // otherwise.
    let lower = lower.unwrap_or(match (policy, is_onnx) {
        (Some(_), true) => "onnx",
        (Some(_), false) => "ppo",
        (None, _) if spec.lower_body() == LowerBodyKind::Wheeled => "mpc",
        (None, _) => "pd-stand",
    });
    let need_policy =
        || policy.ok_or_else(|| errors::argument(format!("lower='{lower}' needs policy=PATH")));
    Ok(match lower {
        "pd-stand" => Box::new(PdStand::new(spec)),
        "whole-body" => Box::new(WholeBodyPd::new(spec)),
        "ankle-balance" => Box::new(AnkleBalance::new(spec).map_err(errors::control)?),
        "mpc" => Box::new(
            signbot_mpc::WheeledMpc::new(spec, signbot_mpc::MpcConfig::default())
                .map_err(errors::control)?,
        ),
        "ppo" => signbot_ppo::load_lower_body(need_policy()?, spec).map_err(errors::policy)?,
        "onnx" => {
            let layout = match layout {
                Some(path) => signbot_onnx::PolicyLayout::read(path).map_err(errors::policy)?,
                None => {
                    return Err(errors::argument(
                        "an ONNX policy needs policy_layout=PATH (the TOML naming its observation and action joints)",
                    ))
                }
            };
            Box::new(
                layout
                    .lower_body(need_policy()?, spec)
                    .map_err(errors::policy)?,
            )
        }
        other => {
            return Err(errors::argument(format!(
                "lower='{other}': expected pd-stand, whole-body, ankle-balance, mpc, ppo or onnx"
            )))
        }
    })
}

/// Runs one episode as `signbot run` does; returns the report (metrics) and the trajectory as
/// JSON text (the trajectory is `None` when not recorded).
#[pyfunction]
#[pyo3(signature = (embodiment, reference, backend="rapier", lower=None, policy=None,
    policy_layout=None, seed=123, duration=None, start_time=0.0, start_from_reference=false,
    pushes=false, randomize=false, record_trajectory=true))]
#[allow(clippy::too_many_arguments)] // Python keyword arguments, the CLI's flags.
pub(crate) fn run_episode(
    py: Python<'_>,
    embodiment: &PyEmbodiment,
    reference: &PyReference,
    backend: &str,
    lower: Option<&str>,
    policy: Option<PathBuf>,
    policy_layout: Option<PathBuf>,
    seed: u64,
    duration: Option<f64>,
    start_time: f64,
    start_from_reference: bool,
    pushes: bool,
    randomize: bool,
    record_trajectory: bool,
) -> PyResult<(String, Option<String>)> {
    let spec = &embodiment.spec;
    let backend = self::backend(backend)?;
    let lower = lower_body(lower, spec, policy.as_deref(), policy_layout.as_deref())?;
    let sampler = ReferenceSampler::for_embodiment(reference.reference.clone(), spec)
        .map_err(errors::control)?;
    let mut controller =
        DecoupledController::with_reference_tracker(spec, lower).map_err(errors::control)?;
    let mut config = EpisodeConfig::for_embodiment(spec).map_err(errors::control)?;
    config.seed = seed;
    config.duration = duration;
    config.start_time = start_time;
    config.record_trajectory = record_trajectory;
    if start_from_reference {
        config.start = StartPose::Reference;
    }
    if pushes {
        config.pushes = Some(Pushes::signbot());
    }
    if randomize {
        config.randomization = Some(Randomization::for_embodiment(spec).map_err(errors::control)?);
    }
    let world_spec = WorldSpec::for_embodiment(spec).with_seed(seed);
    py.detach(|| {
        let mut world = backend.create_world(&world_spec).map_err(errors::sim)?;
        let mut runner = EpisodeRunner::new(spec, backend.name());
        let episode = runner
            .run(world.as_mut(), &mut controller, &sampler, &config)
            .map_err(errors::control)?;
        let report = serde_json::to_string(&episode.report).expect("reports serialize");
        let trajectory = episode
            .trajectory
            .as_ref()
            .map(|t| serde_json::to_string(t).expect("trajectories serialize"));
        Ok((report, trajectory))
    })
}

/// A policy acting on observations: an ONNX actor or a PPO policy file (safetensors).
#[pyclass(name = "Policy", module = "signbot._native")]
#[derive(Debug)]
pub(crate) struct PyPolicy {
    policy: std::sync::Mutex<Box<dyn Policy>>,
    observation_size: usize,
    action_size: usize,
}

#[pymethods]
impl PyPolicy {
    /// An ONNX actor taking `observation_size` values and giving `action_size`.
    #[staticmethod]
    fn onnx(path: PathBuf, observation_size: usize, action_size: usize) -> PyResult<Self> {
        let p = signbot_onnx::OnnxPolicy::load(&path, observation_size, action_size)
            .map_err(errors::policy)?;
        Ok(Self::of(Box::new(p)))
    }

    /// A PPO policy file written by `signbot train` (`policy.safetensors`).
    #[staticmethod]
    fn ppo(path: PathBuf) -> PyResult<Self> {
        let p = signbot_ppo::PpoPolicy::load(&path).map_err(errors::policy)?;
        Ok(Self::of(Box::new(p)))
    }

    #[getter]
    fn observation_size(&self) -> usize {
        self.observation_size
    }

    #[getter]
    fn action_size(&self) -> usize {
        self.action_size
    }

    /// Actions (B, action_size) float32 for observations (B, observation_size) (or one
    /// observation (observation_size,) → (1, action_size)).
    fn act<'py>(
        &self,
        py: Python<'py>,
        observations: &Bound<'py, PyArrayDyn<f32>>,
    ) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let n = self.observation_size;
        let shape = observations.shape().to_vec();
        let rows = match shape.as_slice() {
            [k] if *k == n => 1,
            [b, k] if *k == n => *b,
            _ => {
                return Err(errors::argument(format!(
                    "observations of shape {shape:?}: expected ({n},) or (batch, {n})"
                )))
            }
        };
        let obs: Vec<f32> = observations.readonly().as_array().iter().copied().collect();
        let m = self.action_size;
        let mut out = vec![0.0f32; rows * m];
        let mut guard = self.policy.lock().map_err(errors::policy)?;
        let policy: &mut Box<dyn Policy> = &mut guard;
        py.detach(|| {
            for (o, a) in obs.chunks(n).zip(out.chunks_mut(m)) {
                policy.act(o, a)?;
            }
            Ok::<(), signbot::control::ControlError>(())
        })
        .map_err(errors::policy)?;
        numpy::PyArray1::from_vec(py, out)
            .reshape([rows, m])
            .map_err(errors::argument)
    }
}

impl PyPolicy {
    fn of(p: Box<dyn Policy>) -> Self {
        Self {
            observation_size: p.observation_size(),
            action_size: p.action_size(),
            policy: std::sync::Mutex::new(p),
        }
    }
}

/// Writes an MLP as an ONNX actor (opset 13, `Gemm` + activation per layer, input `obs`,
/// output `actions`): `layers` is a list of (weight (outputs, inputs) float32, bias
/// (outputs,) float32, activation `elu` | `relu` | `tanh` | `identity`), PyTorch's
/// `nn.Linear` layout.
#[pyfunction]
pub(crate) fn write_onnx_mlp(
    py: Python<'_>,
    path: PathBuf,
    layers: Vec<(
        numpy::PyReadonlyArray2<'_, f32>,
        numpy::PyReadonlyArray1<'_, f32>,
        String,
    )>,
) -> PyResult<()> {
    use signbot_onnx::{Activation, DenseLayer};
    let layers = layers
        .iter()
        .map(|(w, b, act)| {
            let activation = match act.as_str() {
                "elu" => Activation::Elu,
                "relu" => Activation::Relu,
                "tanh" => Activation::Tanh,
                "identity" => Activation::Identity,
                other => {
                    return Err(errors::argument(format!(
                        "activation '{other}': expected elu, relu, tanh or identity"
                    )))
                }
            };
            let bias: Vec<f32> = b.as_array().iter().copied().collect();
            if w.shape()[0] != bias.len() {
                return Err(errors::argument(format!(
                    "a weight of {} rows and a bias of {} values",
                    w.shape()[0],
                    bias.len()
                )));
            }
            Ok(DenseLayer {
                weight: w.as_array().iter().copied().collect(),
                bias,
                activation,
            })
        })
        .collect::<PyResult<Vec<_>>>()?;
    let bytes = signbot_onnx::export_mlp(&layers, "obs", "actions").map_err(errors::policy)?;
    py.detach(|| signbot::fs::write_atomically(&path, &bytes))
        .map_err(|e| errors::policy(format!("writing {}: {e}", path.display())))
}
