//! Simulated robots as a [`VecEnv`]: one world per environment on any physics backend, each
//! playing a fixed reference motion (environment index mod motions, as SignBot does) under the
//! decoupled controller — the reference tracker on the upper body, the sampled actions on the
//! lower body — with SignBot's rewards, pushes, randomization and termination from
//! `signbot::control`. Environments step in parallel on all cores (rayon).
//!
//! Observation timing follows SignBot: the observation for step k is assembled after the
//! physics of step k − 1 (state, the reference at τ_k, the preview at τ_k + 0.1 s), and an
//! environment whose episode ends is reset at once (reference-state initialisation at a random
//! phase of its motion) so the observation returned is its new episode's first.

use std::sync::Arc;

use rand::{Rng, SeedableRng};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use signbot::control::episode::{EndReason, EpisodeConfig, EpisodeStepper, StartPose, Termination};
use signbot::control::observation::ObservationBuilder;
use signbot::control::policy::{ActionConfig, ActionHandle, ExternalActionLowerBody};
use signbot::control::randomize::{Pushes, Randomization};
use signbot::control::tracker::{ReferenceTracker, TrackerConfig};
use signbot::control::{
    AnkleBalance, ControlError, ControlInput, DecoupledController, LowerBodyController,
    ReferenceSampler,
};
use signbot::embodiment::{EmbodimentSpec, JointGroup};
use signbot::kinematics;
use signbot::motion::{FiniteDifference, RobotReference};
use signbot::sim::{Command, PhysicsBackend, SimError, World, WorldSpec};

use crate::{PpoError, VecEnv};

/// The base a residual policy's actions are added to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LowerBase {
    /// None: q* = 0.25·a + q0 (SignBot).
    DefaultPose,
    /// The model-based ankle balance: q* = ankle balance + 0.25·a.
    AnkleBalance,
}

impl LowerBase {
    /// The base controller, if any.
    pub fn build(
        self,
        spec: &EmbodimentSpec,
    ) -> Result<Option<Box<dyn LowerBodyController>>, ControlError> {
        Ok(match self {
            Self::DefaultPose => None,
            Self::AnkleBalance => Some(Box::new(AnkleBalance::new(spec)?)),
        })
    }
}

/// How the simulated environments are set up.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SimEnvConfig {
    /// Number of environments.
    pub num_envs: usize,
    /// Episode settings (rewards, termination, pushes, randomization); the start pose is the
    /// reference's and the trajectory is not recorded.
    pub episode: EpisodeConfig,
    /// Longest episode \[s\] (SignBot: 2500 steps = 50 s, or the motion's end).
    pub max_episode_seconds: f64,
    /// Shortest remaining motion an episode may start with \[s\].
    pub min_episode_seconds: f64,
    /// The lower body's actions.
    pub action: ActionConfig,
    /// The base under the actions.
    pub base: LowerBase,
    /// The upper-body tracker.
    pub tracker: TrackerConfig,
    /// Observation noise on (training).
    pub observation_noise: bool,
    /// Seed of everything (environment e uses seed + e).
    pub seed: u64,
    /// Index of this batch's first environment in a larger layout split into batches (the
    /// remote rollout workers of [`crate::remote_env`]): environment e of this batch is
    /// environment `first_env + e` of the whole — seed `seed + first_env + e`, motion
    /// `(first_env + e) mod motions` — so W batches of E environments together behave as one
    /// [`SimVecEnv`] of W·E. 0 (the default) for a batch of its own.
    #[serde(default)]
    pub first_env: usize,
}

impl SimEnvConfig {
    /// SignBot's training setup for an embodiment: reference-state starts, SignBot's rewards,
    /// termination and pushes, observation noise, no base under the actions; the observation
    /// layout, actions and randomization of the embodiment's manifest (its `[policy]` tables,
    /// derived from its groups where it has none), whose errors this returns.
    pub fn signbot(
        spec: &EmbodimentSpec,
        num_envs: usize,
        seed: u64,
    ) -> Result<Self, ControlError> {
        let mut episode = EpisodeConfig::for_embodiment(spec)?;
        episode.start = StartPose::Reference;
        episode.termination = Termination::signbot(spec);
        episode.record_trajectory = false;
        episode.pushes = Some(Pushes::signbot());
        episode.randomization = Some(Randomization::for_embodiment(spec)?);
        Ok(Self {
            num_envs,
            episode,
            max_episode_seconds: 50.0,
            min_episode_seconds: 1.0,
            action: ActionConfig::for_embodiment(spec)?,
            base: LowerBase::DefaultPose,
            tracker: TrackerConfig::default(),
            observation_noise: true,
            seed,
            first_env: 0,
        })
    }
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
}

fn env_error(env: usize, e: impl std::fmt::Display) -> PpoError {
    PpoError::Env {
        detail: format!("environment {env}: {e}"),
    }
}

impl Slot {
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

/// Simulated robots as a vectorized environment.
#[derive(Debug)]
pub struct SimVecEnv {
    config: SimEnvConfig,
    slots: Vec<Slot>,
    observation_size: usize,
    action_size: usize,
    /// Physics steps per env step (physics rate / control rate).
    decimation: usize,
    /// The embodiment's default pose (what [`SimVecEnv::step_physics`] holds after a reset).
    default_pose: Vec<f64>,
}

impl SimVecEnv {
    /// Builds `config.num_envs` worlds of `spec` on `backend`, environment e playing
    /// `motions[(config.first_env + e) % motions.len()]` (errors name environments by
    /// `first_env + e` too).
    pub fn new(
        spec: &EmbodimentSpec,
        backend: &dyn PhysicsBackend,
        motions: &[RobotReference],
        config: SimEnvConfig,
    ) -> Result<Self, PpoError> {
        if config.num_envs == 0 || motions.is_empty() {
            return Err(PpoError::Env {
                detail: format!(
                    "{} environments and {} motions; need at least one of each",
                    config.num_envs,
                    motions.len()
                ),
            });
        }
        let spec_arc = Arc::new(spec.clone());
        let samplers: Vec<Arc<ReferenceSampler>> = motions
            .iter()
            .enumerate()
            .map(|(i, m)| {
                ReferenceSampler::for_embodiment(m.clone(), spec)
                    .map(Arc::new)
                    .map_err(|e| env_error(i, format!("motion {i}: {e}")))
            })
            .collect::<Result<_, _>>()?;
        let mut slots = Vec::with_capacity(config.num_envs);
        for local in 0..config.num_envs {
            // The environment's index in the whole layout: its seed and motion.
            let e = config.first_env.wrapping_add(local);
            let seed = config.seed.wrapping_add(e as u64);
            let world_spec = WorldSpec::for_embodiment(spec).with_seed(seed);
            let world = backend
                .create_world(&world_spec)
                .map_err(|x| env_error(e, x))?;
            let base = config.base.build(spec).map_err(|x| env_error(e, x))?;
            let (lower, handle) = ExternalActionLowerBody::new(spec, &config.action, base)
                .map_err(|x| env_error(e, x))?;
            let upper =
                ReferenceTracker::new(spec, &config.tracker).map_err(|x| env_error(e, x))?;
            let controller =
                DecoupledController::new(Box::new(upper), Box::new(lower), spec.default_pose())
                    .map_err(|x| env_error(e, x))?;
            let mut episode = config.episode.clone();
            episode.seed = seed;
            let sampler = Arc::clone(&samplers[e % samplers.len()]);
            let motion_length = sampler.duration();
            let stepper = EpisodeStepper::new(
                Arc::clone(&spec_arc),
                backend.name(),
                sampler,
                &episode,
                controller.lower().dofs(),
            )
            .map_err(|x| env_error(e, x))?;
            let mut builder =
                ObservationBuilder::new(&episode.layout, spec).map_err(|x| env_error(e, x))?;
            builder.set_noise(config.observation_noise);
            let actions = config.action.dofs.len();
            slots.push(Slot {
                world,
                controller,
                stepper,
                builder,
                handle,
                raw: vec![0.0; actions],
                rng: rand::rngs::SmallRng::seed_from_u64(seed ^ 0x5eed),
                motion_length,
            });
        }
        let observation_size = slots[0].builder.layout().size();
        if slots[0].builder.layout().actions() != config.action.dofs.len() {
            return Err(PpoError::Env {
                detail: format!(
                    "the observation layout reports {} last actions, the action config has {}",
                    slots[0].builder.layout().actions(),
                    config.action.dofs.len()
                ),
            });
        }
        let action_size = config.action.dofs.len();
        // The episode stepper checked that the rates divide.
        let rates = spec.rates();
        let physics_hz = config.episode.physics_hz.unwrap_or(rates.physics_hz);
        let control_hz = config.episode.control_hz.unwrap_or(rates.control_hz);
        let decimation = (physics_hz / control_hz).round() as usize;
        Ok(Self {
            config,
            slots,
            observation_size,
            action_size,
            decimation,
            default_pose: spec.default_pose().to_vec(),
        })
    }

    /// The configuration.
    pub fn config(&self) -> &SimEnvConfig {
        &self.config
    }

    /// Physics steps per env step (the physics rate over the control rate).
    pub fn decimation(&self) -> usize {
        self.decimation
    }

    /// The physics of `ticks` env steps alone: every world takes `ticks × decimation` steps under
    /// the PD command it holds, in parallel as [`VecEnv::step`] runs them, with no controller,
    /// observation, reward or policy. The reference that an env step's cost is measured against
    /// (issue 22: `controllers/ppo/benches/env_vs_physics.rs`). A world that diverges is put back
    /// at its episode's start and holds the default pose; the episodes then go on from the
    /// states these steps left.
    pub fn step_physics(&mut self, ticks: usize) -> Result<(), PpoError> {
        let steps = ticks * self.decimation;
        let (config, pose) = (&self.config, &self.default_pose);
        self.slots
            .par_iter_mut()
            .enumerate()
            .try_for_each(|(e, slot)| {
                for _ in 0..steps {
                    match slot.world.step() {
                        Ok(()) => {}
                        Err(SimError::Diverged { .. }) => {
                            slot.restart(config)
                                .map_err(|x| env_error(config.first_env + e, x))?;
                            slot.world
                                .command(Command::Pd {
                                    targets: pose,
                                    feedforward: None,
                                })
                                .map_err(|x| env_error(config.first_env + e, x))?;
                        }
                        Err(x) => return Err(env_error(config.first_env + e, x)),
                    }
                }
                Ok(())
            })
    }
}

impl VecEnv for SimVecEnv {
    fn num_envs(&self) -> usize {
        self.slots.len()
    }

    fn observation_size(&self) -> usize {
        self.observation_size
    }

    fn action_size(&self) -> usize {
        self.action_size
    }

    fn reset(&mut self, obs: &mut [f32]) -> Result<(), PpoError> {
        let n = self.observation_size;
        let config = &self.config;
        self.slots
            .par_iter_mut()
            .zip(obs.par_chunks_mut(n))
            .enumerate()
            .try_for_each(|(e, (slot, out))| {
                slot.restart(config)
                    .and_then(|()| slot.observe(out))
                    .map_err(|x| env_error(config.first_env + e, x))
            })
    }

    fn step(
        &mut self,
        actions: &[f32],
        obs: &mut [f32],
        rewards: &mut [f32],
        dones: &mut [bool],
        timeouts: &mut [bool],
    ) -> Result<(), PpoError> {
        let (n, m) = (self.observation_size, self.action_size);
        let envs = self.slots.len();
        if actions.len() != envs * m
            || obs.len() != envs * n
            || rewards.len() != envs
            || dones.len() != envs
            || timeouts.len() != envs
        {
            return Err(PpoError::Env { detail: format!("buffers of {} actions / {} observations / {} rewards for {envs} environments of {m} actions and {n} observations", actions.len(), obs.len(), rewards.len()) });
        }
        let config = &self.config;
        self.slots
            .par_iter_mut()
            .zip(actions.par_chunks(m))
            .zip(obs.par_chunks_mut(n))
            .zip(rewards.par_iter_mut())
            .zip(dones.par_iter_mut().zip(timeouts.par_iter_mut()))
            .enumerate()
            .try_for_each(|(e, ((((slot, action), out), reward), (done, timeout)))| {
                let mut run = || -> Result<(), ControlError> {
                    for (r, a) in slot.raw.iter_mut().zip(action) {
                        *r = *a as f64;
                    }
                    slot.handle.set(&slot.raw);
                    let outcome = slot
                        .stepper
                        .tick(slot.world.as_mut(), &mut slot.controller)?;
                    *reward = outcome.reward as f32;
                    *done = outcome.end.is_some();
                    *timeout = matches!(outcome.end, Some(EndReason::Completed));
                    if *done {
                        slot.restart(config)?;
                    }
                    slot.observe(out)
                };
                run().map_err(|x| env_error(config.first_env + e, x))
            })
    }
}

/// Random smooth upper-body motions for training when no sign clips are at hand: every
/// upper-body joint follows a sum of two sinusoids (0.1–0.6 Hz, up to 30 % of its half range)
/// around the middle of the
/// default pose and its range, within 90 % of its limits; legs at the default pose, the root
/// still at the default configuration. Keypoints come from the robot's own kinematics.
pub fn random_upper_body_motions(
    spec: &EmbodimentSpec,
    count: usize,
    seconds: f64,
    seed: u64,
) -> Result<Vec<RobotReference>, ControlError> {
    let model = spec.model();
    let dof = model.dof();
    let fps = spec.rates().control_hz;
    let frames = (seconds * fps).round() as usize + 1;
    let mut rng = rand::rngs::SmallRng::seed_from_u64(seed);
    let upper: Vec<usize> = JointGroup::ALL
        .iter()
        .filter(|g| g.is_upper_body())
        .flat_map(|&g| spec.group(g))
        .collect();
    let base = spec.default_configuration();
    let mut data = model.data();
    let mut out = Vec::with_capacity(count);
    for _ in 0..count {
        let waves: Vec<(usize, [f64; 6], f64, f64)> = upper
            .iter()
            .map(|&j| {
                let l = model.joints()[model.dof_joints()[j]].limits;
                let (lo, hi) = if l.lower.is_finite() && l.upper.is_finite() {
                    (l.lower, l.upper)
                } else {
                    (-1.0, 1.0)
                };
                let q0 = spec.default_pose()[j];
                let centre = 0.5 * (q0 + 0.5 * (lo + hi));
                let half = 0.45 * (hi - lo);
                let amp = rng.random_range(0.05..0.3) * half;
                let p = [
                    amp,
                    rng.random_range(0.1..0.6),
                    rng.random_range(0.0..std::f64::consts::TAU),
                    0.5 * amp,
                    rng.random_range(0.1..0.6),
                    rng.random_range(0.0..std::f64::consts::TAU),
                ];
                (
                    j,
                    p,
                    centre.clamp(lo + 0.05 * (hi - lo), hi - 0.05 * (hi - lo)),
                    0.0,
                )
            })
            .collect();
        let mut q = Vec::with_capacity(frames * dof);
        let mut keypoints = Vec::with_capacity(frames * spec.keypoints().len() * 3);
        for f in 0..frames {
            let t = f as f64 / fps;
            let mut frame = spec.default_pose().to_vec();
            for (j, p, centre, _) in &waves {
                let l = model.joints()[model.dof_joints()[*j]].limits;
                let v = centre
                    + p[0] * (std::f64::consts::TAU * p[1] * t + p[2]).sin()
                    + p[3] * (std::f64::consts::TAU * p[4] * t + p[5]).sin();
                frame[*j] = if l.lower.is_finite() && l.upper.is_finite() {
                    let m = 0.05 * (l.upper - l.lower);
                    v.clamp(l.lower + m, l.upper - m)
                } else {
                    v
                };
            }
            let mut config = base.clone();
            config[model.q_offset()..].copy_from_slice(&frame);
            kinematics::forward_kinematics(model, &mut data, &config).map_err(|e| {
                ControlError::NonFinite {
                    what: "motion".into(),
                    detail: e.to_string(),
                }
            })?;
            for k in spec.keypoints() {
                keypoints.extend_from_slice(k.position(model, &data).as_slice());
            }
            q.extend_from_slice(&frame);
        }
        let root: Vec<f64> = if model.is_floating() {
            base[0..3].to_vec()
        } else {
            vec![0.0; 3]
        };
        let quat: Vec<f64> = if model.is_floating() {
            base[3..7].to_vec()
        } else {
            vec![0.0, 0.0, 0.0, 1.0]
        };
        out.push(
            RobotReference {
                embodiment: spec.name().to_owned(),
                fps,
                dof_names: model.dof_names().map(str::to_owned).collect(),
                q,
                qd: Vec::new(),
                keypoint_names: spec.keypoints().iter().map(|k| k.name.clone()).collect(),
                keypoints,
                root_position: root.repeat(frames),
                root_orientation_xyzw: quat.repeat(frames),
                root_linear_velocity: Vec::new(),
                root_angular_velocity: Vec::new(),
                text: None,
            }
            .with_finite_difference_velocities(FiniteDifference::Forward),
        );
    }
    Ok(out)
}
