//! The simulated SignBot environment for Gymnasium: `num_envs` worlds stepped in Rust in
//! parallel (rayon) with the GIL released. Each world plays one reference motion (environment
//! e plays motion e mod motions) under the decoupled controller — the reference tracker on the
//! upper body, the given actions on the lower body — with SignBot's observation, rewards,
//! pushes, randomization and termination from the RL crate, as `signbot-ppo`'s `SimVecEnv`
//! sets them up ([`SimEnvConfig::signbot`]).
//!
//! Unlike `SimVecEnv` (which resets an ended environment inside the same step, as rsl_rl
//! does), this one follows Gymnasium: the step that ends an episode returns its terminal
//! observation, and the environment is reset at its next step (Gymnasium's `NEXT_STEP`
//! autoreset), which returns the new episode's first observation with reward 0.

use std::sync::{Arc, Mutex};

use numpy::{PyArray1, PyArray2, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;
use rand::{Rng, SeedableRng};
use rayon::prelude::*;

use signbot::control::episode::{EndReason, EpisodeStepper};
use signbot::control::observation::ObservationBuilder;
use signbot::control::policy::{ActionHandle, ExternalActionLowerBody};
use signbot::control::tracker::ReferenceTracker;
use signbot::control::{ControlError, ControlInput, DecoupledController, ReferenceSampler};
use signbot::embodiment::EmbodimentSpec;
use signbot::motion::RobotReference;
use signbot::sim::{PhysicsBackend, World, WorldSpec};
use signbot_ppo::sim_env::{random_upper_body_motions, SimEnvConfig};

use crate::embodiment::PyEmbodiment;
use crate::errors;
use crate::motion::PyReference;

/// What fails in an environment: a backend's world or a controller / episode.
#[derive(Debug)]
enum EnvFailure {
    Sim(String),
    Control(String),
}

impl EnvFailure {
    fn at(env: usize, e: ControlError) -> Self {
        Self::Control(format!("environment {env}: {e}"))
    }

    fn into_py(self) -> PyErr {
        match self {
            Self::Sim(m) => errors::sim(m),
            Self::Control(m) => errors::control(m),
        }
    }
}

/// Everything the worlds share.
#[derive(Debug)]
struct Shared {
    spec: Arc<EmbodimentSpec>,
    backend: Box<dyn PhysicsBackend>,
    samplers: Vec<Arc<ReferenceSampler>>,
    config: SimEnvConfig,
}

#[derive(Debug)]
struct Slot {
    world: Box<dyn World>,
    controller: DecoupledController,
    stepper: EpisodeStepper,
    builder: ObservationBuilder,
    handle: ActionHandle,
    raw: Vec<f64>,
    rng: rand::rngs::SmallRng,
    motion_length: f64,
    /// The last step ended the episode: the next step resets.
    needs_reset: bool,
}

impl Slot {
    /// Environment `env`'s world and controller, everything random seeded by `seed`.
    fn build(shared: &Shared, env: usize, seed: u64) -> Result<Self, EnvFailure> {
        let spec = shared.spec.as_ref();
        let config = &shared.config;
        let world_spec = WorldSpec::for_embodiment(spec).with_seed(seed);
        let world = shared
            .backend
            .create_world(&world_spec)
            .map_err(|e| EnvFailure::Sim(format!("environment {env}: {e}")))?;
        let ctl = |e| EnvFailure::at(env, e);
        let base = config.base.build(spec).map_err(ctl)?;
        let (lower, handle) =
            ExternalActionLowerBody::new(spec, &config.action, base).map_err(ctl)?;
        let upper = ReferenceTracker::new(spec, &config.tracker).map_err(ctl)?;
        let controller =
            DecoupledController::new(Box::new(upper), Box::new(lower), spec.default_pose())
                .map_err(ctl)?;
        let mut episode = config.episode.clone();
        episode.seed = seed;
        let sampler = Arc::clone(&shared.samplers[env % shared.samplers.len()]);
        let motion_length = sampler.duration();
        let stepper = EpisodeStepper::new(
            Arc::clone(&shared.spec),
            shared.backend.name(),
            sampler,
            &episode,
            controller.lower().dofs(),
        )
        .map_err(ctl)?;
        let mut builder = ObservationBuilder::new(&episode.layout, spec).map_err(ctl)?;
        builder.set_noise(config.observation_noise);
        Ok(Self {
            world,
            controller,
            stepper,
            builder,
            handle,
            raw: vec![0.0; config.action.dofs.len()],
            rng: rand::rngs::SmallRng::seed_from_u64(seed ^ 0x5eed),
            motion_length,
            needs_reset: true,
        })
    }

    /// A new episode at a random phase of the motion (reference-state initialisation).
    fn restart(&mut self, config: &SimEnvConfig) -> Result<(), ControlError> {
        let latest = (self.motion_length - config.min_episode_seconds).max(0.0);
        let start = if latest > 0.0 {
            self.rng.random_range(0.0..=latest)
        } else {
            0.0
        };
        let duration = (self.motion_length - start).min(config.max_episode_seconds);
        self.stepper.reset(
            self.world.as_mut(),
            &mut self.controller,
            Some(start),
            Some(duration),
        )?;
        self.builder.reset();
        self.raw.fill(0.0);
        self.needs_reset = false;
        Ok(())
    }

    fn observe(&mut self, out: &mut [f32]) -> Result<(), ControlError> {
        let time = self.stepper.time();
        let period = self.stepper.period();
        let (current, preview) = self.stepper.upcoming_samples();
        let input = ControlInput {
            time,
            period,
            state: self.world.state(),
            reference: current,
            preview,
        };
        let obs = self.builder.build(&input, &self.raw, &mut self.rng)?;
        out.copy_from_slice(obs);
        Ok(())
    }
}

/// One step's results for one environment.
#[derive(Debug, Default, Clone)]
struct StepResult {
    reward: f32,
    terminated: bool,
    truncated: bool,
    end: Option<String>,
}

/// The SignBot environment, vectorized: `num_envs` worlds stepped in parallel.
#[pyclass(name = "VecEnv", module = "signbot._native")]
#[derive(Debug)]
pub(crate) struct PyVecEnv {
    shared: Arc<Shared>,
    slots: Mutex<Vec<Slot>>,
    observation_size: usize,
    action_size: usize,
    seed: u64,
}

#[pymethods]
impl PyVecEnv {
    /// `num_envs` worlds of `embodiment` on `backend` playing `motions` (robot references;
    /// default: `random_motions` smooth random upper-body motions of `motion_seconds`), with
    /// SignBot's training setup; `pushes`, `randomize` and `observation_noise` switch those off.
    #[new]
    #[pyo3(signature = (embodiment, num_envs=1, backend="rapier", motions=None, seed=0,
        pushes=true, randomize=true, observation_noise=true, max_episode_seconds=50.0,
        random_motions=4, motion_seconds=10.0))]
    #[allow(clippy::too_many_arguments)] // Python keyword arguments.
    fn new(
        py: Python<'_>,
        embodiment: &PyEmbodiment,
        num_envs: usize,
        backend: &str,
        motions: Option<Vec<PyRef<'_, PyReference>>>,
        seed: u64,
        pushes: bool,
        randomize: bool,
        observation_noise: bool,
        max_episode_seconds: f64,
        random_motions: usize,
        motion_seconds: f64,
    ) -> PyResult<Self> {
        let spec = Arc::clone(&embodiment.spec);
        if num_envs == 0 {
            return Err(errors::argument("num_envs must be at least 1"));
        }
        if !(max_episode_seconds.is_finite() && max_episode_seconds > 0.0) {
            return Err(errors::argument(format!(
                "max_episode_seconds is {max_episode_seconds}: expected a positive duration"
            )));
        }
        let backend = crate::episode::backend(backend)?;
        let motions: Vec<RobotReference> = match motions {
            Some(m) if m.is_empty() => return Err(errors::argument("motions is empty")),
            Some(m) => m.iter().map(|r| r.reference.clone()).collect(),
            None => {
                if random_motions == 0 || !(motion_seconds.is_finite() && motion_seconds > 1.0) {
                    return Err(errors::argument(format!(
                        "random_motions {random_motions} of {motion_seconds} s: expected at least one motion longer than 1 s"
                    )));
                }
                random_upper_body_motions(&spec, random_motions, motion_seconds, seed)
                    .map_err(errors::control)?
            }
        };
        let samplers = motions
            .into_iter()
            .enumerate()
            .map(|(i, m)| {
                ReferenceSampler::for_embodiment(m, &spec)
                    .map(Arc::new)
                    .map_err(|e| errors::control(format!("motion {i}: {e}")))
            })
            .collect::<PyResult<Vec<_>>>()?;
        let mut config = SimEnvConfig::signbot(&spec, num_envs, seed).map_err(errors::control)?;
        config.observation_noise = observation_noise;
        config.max_episode_seconds = max_episode_seconds;
        if !pushes {
            config.episode.pushes = None;
        }
        if !randomize {
            config.episode.randomization = None;
        }
        let shared = Arc::new(Shared {
            spec,
            backend,
            samplers,
            config,
        });
        let slots = py.detach(|| {
            (0..num_envs)
                .into_par_iter()
                .map(|e| Slot::build(&shared, e, seed.wrapping_add(e as u64)))
                .collect::<Result<Vec<_>, _>>()
        });
        let slots = slots.map_err(EnvFailure::into_py)?;
        let observation_size = slots[0].builder.layout().size();
        let action_size = shared.config.action.dofs.len();
        if slots[0].builder.layout().actions() != action_size {
            return Err(errors::control(format!(
                "the observation layout reports {} last actions, the action config has {action_size}",
                slots[0].builder.layout().actions()
            )));
        }
        Ok(Self {
            shared,
            slots: Mutex::new(slots),
            observation_size,
            action_size,
            seed,
        })
    }

    #[getter]
    fn num_envs(&self) -> PyResult<usize> {
        Ok(self.lock()?.len())
    }

    #[getter]
    fn observation_size(&self) -> usize {
        self.observation_size
    }

    #[getter]
    fn action_size(&self) -> usize {
        self.action_size
    }

    /// Every observation value is clipped to ±this.
    #[getter]
    fn observation_clip(&self) -> f64 {
        self.shared.config.episode.layout.clip
    }

    /// Actions are clipped to ±this before use.
    #[getter]
    fn action_clip(&self) -> f64 {
        self.shared.config.action.clip
    }

    /// The joints the actions drive, in action order.
    #[getter]
    fn action_names(&self) -> Vec<String> {
        self.shared.config.action.dofs.clone()
    }

    /// Control period [s] of one step.
    #[getter]
    fn control_period(&self) -> PyResult<f64> {
        Ok(self.lock()?[0].stepper.period())
    }

    /// The seed the environment was built with.
    #[getter]
    fn seed(&self) -> u64 {
        self.seed
    }

    /// Starts a new episode in every environment; `seeds[e]` (when given and not None)
    /// rebuilds environment e with that seed first, so that the same seed gives the same
    /// episode. Returns the observations (num_envs, observation_size) float32.
    #[pyo3(signature = (seeds=None))]
    fn reset<'py>(
        &self,
        py: Python<'py>,
        seeds: Option<Vec<Option<u64>>>,
    ) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let mut guard = self.lock()?;
        let slots: &mut Vec<Slot> = &mut guard;
        let envs = slots.len();
        let seeds = seeds.unwrap_or_else(|| vec![None; envs]);
        if seeds.len() != envs {
            return Err(errors::argument(format!(
                "{} seeds for {envs} environments",
                seeds.len()
            )));
        }
        let n = self.observation_size;
        let mut obs = vec![0.0f32; envs * n];
        let shared = &self.shared;
        py.detach(|| {
            slots
                .par_iter_mut()
                .zip(obs.par_chunks_mut(n))
                .zip(seeds.par_iter())
                .enumerate()
                .try_for_each(|(e, ((slot, out), seed))| {
                    if let Some(seed) = seed {
                        *slot = Slot::build(shared, e, *seed)?;
                    }
                    slot.restart(&shared.config)
                        .and_then(|()| slot.observe(out))
                        .map_err(|x| EnvFailure::at(e, x))
                })
        })
        .map_err(EnvFailure::into_py)?;
        to_rows(py, obs, envs, n)
    }

    /// One step of every environment with `actions` (num_envs, action_size): returns the
    /// observations, rewards (float32), terminated and truncated (bool) arrays and each
    /// environment's end reason (JSON text, or None). An environment whose episode ended at
    /// the previous step is reset instead (reward 0, not terminated or truncated).
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &self,
        py: Python<'py>,
        actions: &Bound<'py, PyArrayDyn<f32>>,
    ) -> PyResult<(
        Bound<'py, PyArray2<f32>>,
        Bound<'py, PyArray1<f32>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
        Vec<Option<String>>,
    )> {
        let mut guard = self.lock()?;
        let slots: &mut Vec<Slot> = &mut guard;
        let envs = slots.len();
        let (n, m) = (self.observation_size, self.action_size);
        if actions.shape() != [envs, m] && !(envs == 1 && actions.shape() == [m]) {
            return Err(errors::argument(format!(
                "actions of shape {:?}: expected ({envs}, {m})",
                actions.shape()
            )));
        }
        let actions: Vec<f32> = actions.readonly().as_array().iter().copied().collect();
        if let Some(i) = actions.iter().position(|a| !a.is_finite()) {
            return Err(errors::argument(format!(
                "action {} of environment {} is {}: actions must be finite",
                i % m,
                i / m,
                actions[i]
            )));
        }
        let mut obs = vec![0.0f32; envs * n];
        let mut results = vec![StepResult::default(); envs];
        let config = &self.shared.config;
        py.detach(|| {
            slots
                .par_iter_mut()
                .zip(actions.par_chunks(m))
                .zip(obs.par_chunks_mut(n))
                .zip(results.par_iter_mut())
                .enumerate()
                .try_for_each(|(e, (((slot, action), out), result))| {
                    step_one(slot, config, action, out, result).map_err(|x| EnvFailure::at(e, x))
                })
        })
        .map_err(EnvFailure::into_py)?;
        let rewards = PyArray1::from_iter(py, results.iter().map(|r| r.reward));
        let terminated = PyArray1::from_iter(py, results.iter().map(|r| r.terminated));
        let truncated = PyArray1::from_iter(py, results.iter().map(|r| r.truncated));
        let ends = results.into_iter().map(|r| r.end).collect();
        Ok((
            to_rows(py, obs, envs, n)?,
            rewards,
            terminated,
            truncated,
            ends,
        ))
    }
}

/// One environment's step (see [`PyVecEnv::step`]).
fn step_one(
    slot: &mut Slot,
    config: &SimEnvConfig,
    action: &[f32],
    out: &mut [f32],
    result: &mut StepResult,
) -> Result<(), ControlError> {
    if slot.needs_reset {
        slot.restart(config)?;
        return slot.observe(out);
    }
    for (r, a) in slot.raw.iter_mut().zip(action) {
        *r = f64::from(*a);
    }
    slot.handle.set(&slot.raw);
    let outcome = slot
        .stepper
        .tick(slot.world.as_mut(), &mut slot.controller)?;
    result.reward = outcome.reward as f32;
    if let Some(end) = &outcome.end {
        slot.needs_reset = true;
        result.truncated = matches!(end, EndReason::Completed);
        result.terminated = !result.truncated;
        result.end = Some(serde_json::to_string(end).expect("end reasons serialize"));
        // The terminal observation; a state gone non-finite has none, and its episode is over.
        if let Err(e) = slot.observe(out) {
            if !matches!(end, EndReason::NonFiniteState { .. }) {
                return Err(e);
            }
            out.fill(0.0);
        }
        return Ok(());
    }
    slot.observe(out)
}

impl PyVecEnv {
    fn lock(&self) -> PyResult<std::sync::MutexGuard<'_, Vec<Slot>>> {
        self.slots
            .lock()
            .map_err(|_| errors::control("the environment was poisoned by an earlier panic"))
    }
}

fn to_rows(
    py: Python<'_>,
    data: Vec<f32>,
    rows: usize,
    width: usize,
) -> PyResult<Bound<'_, PyArray2<f32>>> {
    PyArray1::from_vec(py, data)
        .reshape([rows, width])
        .map_err(errors::argument)
}
