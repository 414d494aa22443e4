//! Episodes: a world stepped at physics rate under a [`DecoupledController`] at control rate,
//! with pushes, domain randomization, termination, the paper's rewards and tracking metrics.
//!
//! Per control tick (SignBot's order): sample the reference at τ ("current") and
//! τ + preview ("preview"); the controller writes PD targets; `decimation` physics steps under the
//! SDK's PD law; pushes and gravity re-draws when due; then the post-physics state is scored
//! against the current reference and checked for termination. [`EpisodeStepper::tick`] runs these
//! stages; an [`EpisodeObserver`] (a trainer's logger, a viewer) is shown each finished tick.

use std::ops::ControlFlow;
use std::sync::Arc;

use nalgebra::Vector3;
use rand::SeedableRng;
use serde::{Deserialize, Serialize};

use super::randomize::{Pushes, Randomization, Randomizer};
use super::reward::{
    key_body_targets, RewardInput, RewardState, RewardStep, RewardTerm, RewardWeights,
};
use signbot_control::{
    ControlError, ControlInput, DecoupledController, JointTargets, ReferenceSampler,
};
use signbot_core::embodiment::{EmbodimentSpec, LowerBodyKind};
use signbot_core::kinematics;
use signbot_core::limits;
use signbot_core::model::ModelData;
use signbot_core::rotation::{quat_from_xyzw, roll_pitch_yaw, wrap_angle};
use signbot_core::sim::{Command, DynamicsParams, RobotState, SimError, World};

use signbot_control::observation::ObservationLayout;
use signbot_control::ReferenceSample;

/// When an episode ends early.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Termination {
    /// The base (root link origin) below this height \[m\] ends the episode (a fall).
    pub min_base_height: Option<f64>,
    /// The base tilted more than this from upright \[rad\] ends the episode.
    pub max_tilt: Option<f64>,
    /// ‖q_S − q̂_S‖₂ over the tracked DoFs above this \[rad\] ends the episode (SignBot:
    /// ln(10)/0.7 ≈ 3.289, the dof-tracking reward below 0.1).
    pub max_dof_error: Option<f64>,
}

impl Termination {
    /// Defaults for an embodiment: for a legged robot a fall below 60 % of the spawn height or a
    /// tilt over 0.8 rad (≈ 46°); for a wheeled one the tilt only; none for a fixed base. No
    /// tracking-error limit: a robot that starts at its default pose and ramps into the motion
    /// has not failed (see [`Termination::signbot`]).
    pub fn for_embodiment(spec: &EmbodimentSpec) -> Self {
        match spec.lower_body() {
            LowerBodyKind::Legged => Self {
                min_base_height: Some(0.6 * spec.spawn_height()),
                max_tilt: Some(0.8),
                max_dof_error: None,
            },
            LowerBodyKind::Wheeled => Self {
                min_base_height: None,
                max_tilt: Some(0.5),
                max_dof_error: None,
            },
            LowerBodyKind::FixedBase => Self {
                min_base_height: None,
                max_tilt: None,
                max_dof_error: None,
            },
        }
    }

    /// SignBot's training and evaluation termination: the defaults plus the tracking-error limit
    /// ln(10)/0.7 ≈ 3.289 rad (episodes start in the reference's pose there).
    pub fn signbot(spec: &EmbodimentSpec) -> Self {
        Self {
            max_dof_error: Some(10f64.ln() / 0.7),
            ..Self::for_embodiment(spec)
        }
    }
}

/// Where the robot starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StartPose {
    /// The embodiment's default pose at its spawn height; the tracker ramps to the reference.
    Default,
    /// SignBot's reference-state initialisation: joints, root orientation and velocity from the
    /// reference at the start time, the root at the spawn height above the origin.
    Reference,
}

/// How to run an episode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeConfig {
    /// Control rate \[Hz\]; `None`: the embodiment's. The world's physics rate must be a whole
    /// multiple of it.
    pub control_hz: Option<f64>,
    /// Physics rate \[Hz\] the world was built with; `None`: the embodiment's (build the world
    /// with `WorldSpec::with_dt(1 / rate)` when you change it, e.g. 1000 Hz control needs
    /// physics at 1000 Hz or a multiple).
    pub physics_hz: Option<f64>,
    /// Reference time at the start τ0 \[s\].
    pub start_time: f64,
    /// Episode length \[s\]; `None`: the rest of the reference (T − τ0).
    pub duration: Option<f64>,
    /// How far ahead the preview sample is \[s\] (SignBot 0.1).
    pub preview: f64,
    /// Where the robot starts.
    pub start: StartPose,
    /// Early termination.
    pub termination: Termination,
    /// Pushes, if any.
    pub pushes: Option<Pushes>,
    /// Domain randomization, if any.
    pub randomization: Option<Randomization>,
    /// Reward weights (before the ×dt scaling).
    pub reward_weights: RewardWeights,
    /// Action scale: the lower body's "action" for the rewards is (q* − q0) / scale (SignBot 0.25).
    pub action_scale: f64,
    /// The layout whose tracked DoFs and key bodies the rewards and metrics use.
    pub layout: ObservationLayout,
    /// Seed of every random draw of the episode.
    pub seed: u64,
    /// Keep the trajectory (one entry per control tick).
    pub record_trajectory: bool,
}

impl EpisodeConfig {
    /// SignBot's settings for an embodiment, evaluation style: no pushes, no randomization, the
    /// default start pose, the embodiment's rates, trajectory recorded; the tracked DoFs and key
    /// bodies of the embodiment's observation layout
    /// ([`ObservationLayout::for_embodiment`]), whose error this returns.
    pub fn for_embodiment(spec: &EmbodimentSpec) -> Result<Self, ControlError> {
        Ok(Self {
            control_hz: None,
            physics_hz: None,
            start_time: 0.0,
            duration: None,
            preview: 0.1,
            start: StartPose::Default,
            termination: Termination::for_embodiment(spec),
            pushes: None,
            randomization: None,
            reward_weights: RewardWeights::signbot(),
            action_scale: 0.25,
            layout: ObservationLayout::for_embodiment(spec)?,
            seed: 0,
            record_trajectory: true,
        })
    }
}

/// Why an episode ended.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum EndReason {
    /// It ran its full length.
    Completed,
    /// The base dropped below the height limit.
    Fell {
        /// Base height \[m\].
        height: f64,
    },
    /// The base tilted over the limit.
    Tilted {
        /// Tilt from upright \[rad\].
        tilt: f64,
    },
    /// The tracked joints strayed too far from the reference.
    DofErrorExceeded {
        /// ‖q_S − q̂_S‖₂ \[rad\].
        error: f64,
    },
    /// The state held a NaN or infinity.
    NonFiniteState {
        /// Where.
        detail: String,
    },
    /// The controller failed (e.g. a non-finite target).
    ControllerFailed {
        /// The error.
        detail: String,
    },
    /// The simulation diverged.
    Diverged {
        /// The backend's message.
        detail: String,
    },
}

/// A sentence for people: `the base fell to 0.412 m`, `the simulation diverged: …`.
impl std::fmt::Display for EndReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Completed => write!(f, "it ran its full length"),
            Self::Fell { height } => write!(f, "the base fell to {height:.3} m"),
            Self::Tilted { tilt } => write!(
                f,
                "the base tilted {:.0}° from upright ({tilt:.3} rad)",
                tilt.to_degrees()
            ),
            Self::DofErrorExceeded { error } => write!(
                f,
                "the tracked joints strayed {error:.3} rad from the reference"
            ),
            Self::NonFiniteState { detail } => {
                write!(f, "the state held a NaN or an infinity ({detail})")
            }
            Self::ControllerFailed { detail } => write!(f, "the controller failed: {detail}"),
            Self::Diverged { detail } => write!(f, "the simulation diverged: {detail}"),
        }
    }
}

impl EndReason {
    /// Whether the robot made it to the end.
    pub fn survived(&self) -> bool {
        matches!(self, Self::Completed)
    }
}

/// Sentence difficulty by word count (the paper's buckets).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Difficulty {
    /// ≤ 10 words.
    Easy,
    /// 11–20 words.
    Medium,
    /// > 20 words.
    Hard,
}

impl Difficulty {
    /// The bucket of a sentence.
    pub fn of_text(text: &str) -> Self {
        match text.split_whitespace().count() {
            0..=10 => Self::Easy,
            11..=20 => Self::Medium,
            _ => Self::Hard,
        }
    }

    /// The lowercase name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Easy => "easy",
            Self::Medium => "medium",
            Self::Hard => "hard",
        }
    }
}

/// The paper's tracking metrics of one episode: mean squared errors over the control ticks the
/// robot lived through (each averaged over its components), cumulative reward and survival.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeMetrics {
    /// Mean of (q_j − q̂_j)² over ticks and tracked DoFs \[rad²\].
    pub dof_position_mse: f64,
    /// Mean of (ψ − ψ̂)² (wrapped to ±π) over ticks \[rad²\].
    pub yaw_mse: f64,
    /// Mean of (v_b − v̂_local)² over ticks and the 3 axes [(m/s)²].
    pub linear_velocity_mse: f64,
    /// Mean of (φ − φ̂)² and (θ − θ̂)² over ticks and both angles \[rad²\].
    pub roll_pitch_mse: f64,
    /// Σ of the per-tick rewards (SignBot's weights, ×dt, clipped at −0.5).
    pub cumulative_reward: f64,
    /// Σ of each reward term's contributions, by term name.
    pub reward_terms: std::collections::BTreeMap<String, f64>,
    /// Whether the episode ran to its end.
    pub survived: bool,
    /// Simulated time survived \[s\].
    pub survival_time: f64,
    /// Largest joint-target step between ticks over the tracker's DoFs \[rad\] (smoothness).
    pub max_target_step: f64,
}

/// One episode's result, as written to the metrics JSON.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeReport {
    /// The embodiment.
    pub embodiment: String,
    /// The physics backend.
    pub backend: String,
    /// The lower-body controller's name.
    pub lower_body: String,
    /// The seed.
    pub seed: u64,
    /// The signed text, when the reference knows it.
    pub text: Option<String>,
    /// Its difficulty bucket, when the text is known.
    pub difficulty: Option<Difficulty>,
    /// Physics and control rates \[Hz\].
    pub physics_hz: f64,
    /// Control rate \[Hz\].
    pub control_hz: f64,
    /// Requested length \[s\].
    pub duration: f64,
    /// Control ticks run.
    pub ticks: usize,
    /// Why it ended.
    pub end: EndReason,
    /// Ticks at which the lower body fell back to a safe command, with its reason (first 20).
    pub fallbacks: Vec<(usize, String)>,
    /// The metrics.
    pub metrics: EpisodeMetrics,
}

/// What the robot did, tick by tick (arrays are `ticks × width`, row-major).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Trajectory {
    /// DoF names, canonical order.
    pub dof_names: Vec<String>,
    /// Keypoint names.
    pub keypoint_names: Vec<String>,
    /// Episode time of each tick \[s\].
    pub time: Vec<f64>,
    /// Joint positions after the tick's physics steps.
    pub q: Vec<f64>,
    /// The reference joint positions the tick was scored against.
    pub q_reference: Vec<f64>,
    /// The PD targets sent.
    pub targets: Vec<f64>,
    /// Base position \[m\].
    pub base_position: Vec<f64>,
    /// Base orientation, quaternion **xyzw**.
    pub base_orientation_xyzw: Vec<f64>,
    /// The robot's keypoints in the world (`ticks × keypoints × 3`) \[m\].
    pub keypoints: Vec<f64>,
    /// The reference keypoints in the world \[m\].
    pub reference_keypoints: Vec<f64>,
    /// The reward of each tick.
    pub reward: Vec<f64>,
}

impl Trajectory {
    /// Appends one scored tick (the recorder stage of the episode).
    fn record(&mut self, spec: &EmbodimentSpec, tick: &TickView<'_>) {
        let state = tick.state;
        self.time.push(tick.time);
        self.q.extend_from_slice(state.joint_positions());
        self.q_reference.extend_from_slice(&tick.reference.q);
        self.targets.extend_from_slice(&tick.targets.q);
        self.base_position.extend_from_slice(&state.base_position);
        self.base_orientation_xyzw
            .extend_from_slice(&state.base_orientation_xyzw);
        for k in spec.keypoints() {
            self.keypoints
                .extend_from_slice(k.position(spec.model(), tick.kinematics).as_slice());
        }
        self.reference_keypoints
            .extend_from_slice(&tick.reference.keypoints);
        self.reward.push(tick.reward.total);
    }
}

/// One scored control tick, as an [`EpisodeObserver`] sees it: after its physics steps, its
/// reward and its termination check.
#[derive(Debug, Clone, Copy)]
pub struct TickView<'a> {
    /// Index of the tick in the episode (0 for the first).
    pub tick: usize,
    /// Episode time at the end of the tick \[s\] (what the trajectory records).
    pub time: f64,
    /// The state after the tick's physics steps (and its push, if one was due).
    pub state: &'a RobotState,
    /// Forward kinematics of `state`: link poses in the world.
    pub kinematics: &'a ModelData,
    /// The reference sample the tick was scored against (at the tick's reference time τ).
    pub reference: &'a ReferenceSample,
    /// The preview sample the controller saw (τ + preview).
    pub preview: &'a ReferenceSample,
    /// The PD targets and feed-forward torques sent.
    pub targets: &'a JointTargets,
    /// The tick's reward, term by term.
    pub reward: &'a RewardStep,
    /// Set when the episode ended at this tick.
    pub end: Option<&'a EndReason>,
}

/// A hook into an episode, so that a trainer (logging) or a viewer (drawing) reads each tick
/// instead of copying the tick loop: passed to [`EpisodeStepper::tick_observed`] or
/// [`EpisodeRunner::run_observed`]. Any `FnMut(&TickView)` is one.
pub trait EpisodeObserver {
    /// Called once per scored control tick (the ticks a trajectory records), in order.
    fn on_tick(&mut self, tick: &TickView<'_>);

    /// Called once when the episode ends, after the last tick's [`on_tick`](Self::on_tick) if
    /// that tick was scored (a tick that diverges or whose controller fails is not).
    fn on_end(&mut self, _end: &EndReason) {}
}

impl<F: FnMut(&TickView<'_>)> EpisodeObserver for F {
    fn on_tick(&mut self, tick: &TickView<'_>) {
        self(tick)
    }
}

/// The observer that does nothing: what [`EpisodeStepper::tick`] and [`EpisodeRunner::run`] use.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct NoObserver;

impl EpisodeObserver for NoObserver {
    fn on_tick(&mut self, _tick: &TickView<'_>) {}
}

/// Stage 6, the tracking statistics: the sums behind the paper's tracking metrics, one per
/// metric, over the scored ticks (each tick's term already averaged over its components);
/// [`EpisodeStepper::report`] divides them by the ticks lived.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct TrackingSums {
    /// Σ mean over the tracked DoFs of (q_j − q̂_j)².
    dof_position: f64,
    /// Σ (ψ − ψ̂)², wrapped to ±π.
    yaw: f64,
    /// Σ mean over the 3 axes of (v_b − v̂_local)².
    linear_velocity: f64,
    /// Σ mean of (φ − φ̂)² and (θ − θ̂)².
    roll_pitch: f64,
}

impl TrackingSums {
    /// Adds one tick; returns ‖q_S − q̂_S‖² over the tracked DoFs (for termination).
    fn add(&mut self, q: &[f64], q_ref: &[f64], tracked: &[usize], f: &Features) -> f64 {
        let dof_sq: f64 = tracked.iter().map(|&j| (q[j] - q_ref[j]).powi(2)).sum();
        self.dof_position += if tracked.is_empty() {
            0.0
        } else {
            dof_sq / tracked.len() as f64
        };
        let (rpy, rpy_ref) = (f.rpy, f.rpy_ref);
        let (v_b, v_ref) = (f.base_lin_vel, f.lin_vel_ref_local);
        self.yaw += wrap_angle(rpy[2] - rpy_ref[2]).powi(2);
        self.linear_velocity += (0..3).map(|i| (v_b[i] - v_ref[i]).powi(2)).sum::<f64>() / 3.0;
        self.roll_pitch += ((rpy[0] - rpy_ref[0]).powi(2) + (rpy[1] - rpy_ref[1]).powi(2)) / 2.0;
        dof_sq
    }
}

/// What the reward and the tracking statistics read of one tick beyond the state and the key
/// bodies (which the stepper keeps in its own buffers).
#[derive(Debug)]
struct Features {
    /// Base roll, pitch, yaw \[rad\].
    rpy: [f64; 3],
    /// Reference root roll, pitch, yaw \[rad\].
    rpy_ref: [f64; 3],
    /// Base linear velocity in the base frame \[m/s\].
    base_lin_vel: [f64; 3],
    /// Reference root linear velocity in the reference root frame \[m/s\].
    lin_vel_ref_local: [f64; 3],
    /// Reference positions of the tracked DoFs.
    q_ref_tracked: Vec<f64>,
    /// World positions of the feet \[m\] (kept for the next tick's foot velocities).
    foot_pos: Vec<[f64; 3]>,
    /// Foot velocities by finite difference over the tick \[m/s\] (0 on the first tick).
    foot_vel: Vec<[f64; 3]>,
    /// World heights of the feet \[m\].
    foot_heights: Vec<f64>,
}

/// A finished episode.
#[derive(Debug, Clone, PartialEq)]
pub struct Episode {
    /// The report (metrics).
    pub report: EpisodeReport,
    /// The trajectory, if recorded.
    pub trajectory: Option<Trajectory>,
}

/// What one control tick ended with.
#[derive(Debug, Clone, PartialEq)]
pub struct TickOutcome {
    /// The tick's reward (0 if the tick could not be scored).
    pub reward: f64,
    /// Set when the episode ended at this tick.
    pub end: Option<EndReason>,
}

impl TickOutcome {
    /// Whether the episode ended by running its full length (a time-out, to bootstrap in RL).
    pub fn timed_out(&self) -> bool {
        matches!(self.end, Some(EndReason::Completed))
    }
}

/// Everything an episode keeps between ticks (the runner's state), so that it can be driven one
/// tick at a time (by a trainer) or run to the end ([`EpisodeRunner::run`]).
#[derive(Debug)]
pub struct EpisodeStepper {
    spec: Arc<EmbodimentSpec>,
    sampler: Arc<ReferenceSampler>,
    config: EpisodeConfig,
    backend: String,
    data: ModelData,
    ref_data: ModelData,
    tracked: Vec<usize>,
    key_links: Vec<usize>,
    feet: Vec<usize>,
    effort: Vec<f64>,
    q_lo: Vec<f64>,
    q_hi: Vec<f64>,
    default_pose: Vec<f64>,
    physics_hz: f64,
    control_hz: f64,
    decimation: usize,
    period: f64,
    rng: rand::rngs::SmallRng,
    randomizer: Option<Randomizer>,
    dynamics: DynamicsParams,
    rewards: RewardState,
    // Per episode.
    start_time: f64,
    duration: f64,
    ticks: usize,
    tick: usize,
    lived: usize,
    current: ReferenceSample,
    preview: ReferenceSample,
    tracking: TrackingSums,
    term_sums: [f64; RewardTerm::COUNT],
    cumulative: f64,
    end: Option<EndReason>,
    fallbacks: Vec<(usize, String)>,
    qd_prev: Vec<f64>,
    action: Vec<f64>,
    action_prev: Vec<f64>,
    targets_prev: Option<Vec<f64>>,
    max_target_step: f64,
    key_pos: Vec<f64>,
    key_ref_world: Vec<f64>,
    key_ref: Vec<f64>,
    feet_prev: Option<Vec<[f64; 3]>>,
    next_push: Option<f64>,
    next_gravity: Option<f64>,
    fk_ref_q: Vec<f64>,
    trajectory: Option<Trajectory>,
}

impl EpisodeStepper {
    /// Checks the reference, the world and the configuration against the embodiment. The
    /// lower-body controller's DoFs get the randomized gain scales.
    pub fn new(
        spec: Arc<EmbodimentSpec>,
        backend: &str,
        sampler: Arc<ReferenceSampler>,
        config: &EpisodeConfig,
        lower_dofs: &[usize],
    ) -> Result<Self, ControlError> {
        let model = spec.model();
        let dof = model.dof();
        let invalid = |what: &str, detail: String| ControlError::InvalidConfig {
            what: what.into(),
            detail,
        };
        if sampler.reference().embodiment != spec.name() || sampler.reference().dof() != dof {
            return Err(ControlError::Reference {
                detail: format!(
                    "it was made for '{}' ({} DoFs), the episode runs '{}' ({dof} DoFs)",
                    sampler.reference().embodiment,
                    sampler.reference().dof(),
                    spec.name()
                ),
            });
        }
        let physics_hz = config.physics_hz.unwrap_or(spec.rates().physics_hz);
        let control_hz = config.control_hz.unwrap_or(spec.rates().control_hz);
        // Before the divisibility check: 1e-300 Hz divides any rate, and sets the tick count.
        limits::check_rate("the physics rate", physics_hz).map_err(|e| invalid("physics_hz", e))?;
        limits::check_rate("the control rate", control_hz).map_err(|e| invalid("control_hz", e))?;
        let ratio = physics_hz / control_hz;
        if !(control_hz > 0.0 && ratio >= 1.0 && (ratio - ratio.round()).abs() < 1e-9) {
            return Err(invalid(
                "control rate",
                format!("{control_hz} Hz does not divide the physics rate {physics_hz} Hz"),
            ));
        }
        if !(config.action_scale > 0.0 && config.preview >= 0.0) {
            return Err(invalid(
                "episode",
                format!(
                    "action scale {} / preview {}",
                    config.action_scale, config.preview
                ),
            ));
        }
        let layout = config.layout.resolve(model)?;
        let period = 1.0 / control_hz;
        let mut rng = rand::rngs::SmallRng::seed_from_u64(config.seed);
        let friction = 1.0;
        let randomizer = config
            .randomization
            .clone()
            .map(|r| Randomizer::new(r, model, lower_dofs, friction, &mut rng))
            .transpose()?;
        let feet: Vec<usize> = if spec.lower_body() == LowerBodyKind::Legged {
            spec.contact_links().to_vec()
        } else {
            Vec::new()
        };
        let joints = model.dof_joints();
        let k3 = 3 * layout.key_body_links().len();
        let (current, preview) = (sampler.empty_sample(), sampler.empty_sample());
        let stepper = Self {
            config: config.clone(),
            backend: backend.to_owned(),
            data: model.data(),
            ref_data: model.data(),
            tracked: layout.tracked_dofs().to_vec(),
            key_links: layout.key_body_links().to_vec(),
            rewards: RewardState::new(config.reward_weights, period, feet.len())?,
            feet,
            effort: spec
                .pd_gains()
                .iter()
                .map(|g| g.torque_limit / 0.8)
                .collect(),
            q_lo: joints
                .iter()
                .map(|&j| model.joints()[j].limits.lower)
                .collect(),
            q_hi: joints
                .iter()
                .map(|&j| model.joints()[j].limits.upper)
                .collect(),
            default_pose: spec.default_pose().to_vec(),
            physics_hz,
            control_hz,
            decimation: ratio.round() as usize,
            period,
            rng,
            dynamics: DynamicsParams::nominal(dof, friction, model.gravity().into()),
            randomizer,
            start_time: 0.0,
            duration: 0.0,
            ticks: 0,
            tick: 0,
            lived: 0,
            current,
            preview,
            tracking: TrackingSums::default(),
            term_sums: [0.0; RewardTerm::COUNT],
            cumulative: 0.0,
            end: None,
            fallbacks: Vec::new(),
            qd_prev: vec![0.0; dof],
            action: vec![0.0; lower_dofs.len()],
            action_prev: vec![0.0; lower_dofs.len()],
            targets_prev: None,
            max_target_step: 0.0,
            key_pos: vec![0.0; k3],
            key_ref_world: vec![0.0; k3],
            key_ref: vec![0.0; k3],
            feet_prev: None,
            next_push: None,
            next_gravity: None,
            fk_ref_q: model.neutral_configuration().as_slice().to_vec(),
            trajectory: None,
            spec,
            sampler,
        };
        stepper.check_times(config.start_time, config.duration)?;
        Ok(stepper)
    }

    fn check_times(&self, start: f64, duration: Option<f64>) -> Result<f64, ControlError> {
        let length = self.sampler.duration();
        if !(start >= 0.0 && start <= length) {
            return Err(ControlError::Reference {
                detail: format!(
                    "start time {start} s is outside the reference (0 … {length:.3} s)"
                ),
            });
        }
        let duration = duration.unwrap_or(length - start);
        if !(duration.is_finite() && duration > 0.0) {
            return Err(ControlError::InvalidConfig {
                what: "duration".into(),
                detail: format!(
                    "{duration} s (the reference is {length:.3} s long, the start {start:.3} s)"
                ),
            });
        }
        if start + duration > length + 1e-9 {
            return Err(ControlError::Reference {
                detail: format!(
                    "the reference is {length:.3} s long; {duration:.3} s from {start:.3} s were asked for"
                ),
            });
        }
        check_length(duration, self.control_hz)?;
        Ok(duration)
    }

    /// The control period \[s\].
    pub fn period(&self) -> f64 {
        self.period
    }

    /// The reference samples the next tick will use (current at τ, preview at τ + preview),
    /// refreshed for the upcoming tick.
    pub fn upcoming_samples(&mut self) -> (&ReferenceSample, &ReferenceSample) {
        self.sample_refs();
        (&self.current, &self.preview)
    }

    /// Episode time of the upcoming tick \[s\].
    pub fn time(&self) -> f64 {
        self.tick as f64 * self.period
    }

    fn sample_refs(&mut self) {
        let length = self.sampler.duration();
        let tau = self.start_time + self.time();
        self.sampler.sample(tau, &mut self.current);
        self.sampler
            .sample((tau + self.config.preview).min(length), &mut self.preview);
    }

    /// Starts an episode at reference time `start_time` (`None`: the configuration's) lasting
    /// `duration` (`None`: the configuration's, else the rest of the reference): draws the
    /// episode's dynamics, resets the world to the start pose and the controller.
    pub fn reset(
        &mut self,
        world: &mut dyn World,
        controller: &mut DecoupledController,
        start_time: Option<f64>,
        duration: Option<f64>,
    ) -> Result<(), ControlError> {
        let spec = Arc::clone(&self.spec);
        let model = spec.model();
        let dims = world.dims();
        if dims.dof != model.dof() || dims.nq != model.nq() {
            return Err(ControlError::InvalidConfig {
                what: "world".into(),
                detail: format!(
                    "it has {} DoFs / nq {}, the embodiment {} / {}",
                    dims.dof,
                    dims.nq,
                    model.dof(),
                    model.nq()
                ),
            });
        }
        if dims.contacts < self.feet.len() {
            return Err(ControlError::InvalidConfig {
                what: "world".into(),
                detail: format!(
                    "it reports {} contact forces; the embodiment's {} feet (its contact links) come first",
                    dims.contacts,
                    self.feet.len()
                ),
            });
        }
        let start = start_time.unwrap_or(self.config.start_time);
        self.duration = self.check_times(start, duration.or(self.config.duration))?;
        self.start_time = start;
        if let Some(r) = &self.randomizer {
            self.dynamics = r.episode(&mut self.rng);
        }
        world.set_dynamics(&self.dynamics)?;
        self.tick = 0;
        self.sample_refs();
        let current = &self.current;
        let mut q0 = spec.default_configuration();
        let mut v0 = vec![0.0; model.nv()];
        if self.config.start == StartPose::Reference {
            let off = model.q_offset();
            q0[off..].copy_from_slice(&current.q);
            let voff = model.v_offset();
            v0[voff..].copy_from_slice(&current.qd);
            if model.is_floating() {
                q0[3..7].copy_from_slice(&current.root_orientation_xyzw);
                let local = current
                    .root_orientation()
                    .inverse_transform_vector(&Vector3::from(current.root_linear_velocity));
                v0[0..3].copy_from_slice(local.as_slice());
            }
        }
        world.reset(&q0, &v0)?;
        self.rewards.reset();
        self.ticks = (self.duration * self.control_hz + 1e-9).floor() as usize;
        self.lived = 0;
        self.tracking = TrackingSums::default();
        self.term_sums = [0.0; RewardTerm::COUNT];
        self.cumulative = 0.0;
        self.end = None;
        self.fallbacks.clear();
        self.qd_prev
            .copy_from_slice(world.state().joint_velocities());
        self.action.fill(0.0);
        self.action_prev.fill(0.0);
        self.targets_prev = None;
        self.max_target_step = 0.0;
        self.feet_prev = None;
        self.next_push = self.config.pushes.map(|p| p.interval);
        self.next_gravity = self.randomizer.as_ref().and_then(|r| r.gravity_interval());
        self.trajectory = self.config.record_trajectory.then(|| Trajectory {
            dof_names: model.dof_names().map(str::to_owned).collect(),
            keypoint_names: spec.keypoints().iter().map(|k| k.name.clone()).collect(),
            ..Trajectory::default()
        });
        let state = world.state();
        let input = ControlInput {
            time: 0.0,
            period: self.period,
            state,
            reference: &self.current,
            preview: &self.preview,
        };
        controller.reset(&input)
    }

    /// Whether the episode has ended.
    pub fn ended(&self) -> bool {
        self.end.is_some()
    }

    fn finish(&mut self, reason: EndReason) -> TickOutcome {
        self.end = Some(reason.clone());
        TickOutcome {
            reward: 0.0,
            end: Some(reason),
        }
    }

    /// One control tick: controller, physics steps, pushes and gravity, scoring, termination.
    pub fn tick(
        &mut self,
        world: &mut dyn World,
        controller: &mut DecoupledController,
    ) -> Result<TickOutcome, ControlError> {
        self.tick_observed(world, controller, &mut NoObserver)
    }

    /// [`tick`](Self::tick), showing the tick to `observer`: [`EpisodeObserver::on_tick`] once
    /// the tick is scored, [`EpisodeObserver::on_end`] when the episode ends.
    ///
    /// The stages, in SignBot's order: the controller's targets, the physics steps, the
    /// perturbations due (pushes, gravity), the reward features and the reward, the tracking
    /// statistics, termination, then the recorder and the observer.
    pub fn tick_observed(
        &mut self,
        world: &mut dyn World,
        controller: &mut DecoupledController,
        observer: &mut dyn EpisodeObserver,
    ) -> Result<TickOutcome, ControlError> {
        let outcome = self.run_stages(world, controller, observer)?;
        if let Some(end) = &outcome.end {
            observer.on_end(end);
        }
        Ok(outcome)
    }

    fn run_stages(
        &mut self,
        world: &mut dyn World,
        controller: &mut DecoupledController,
        observer: &mut dyn EpisodeObserver,
    ) -> Result<TickOutcome, ControlError> {
        if let Some(end) = &self.end {
            return Err(ControlError::InvalidConfig {
                what: "episode".into(),
                detail: format!("it has ended ({end:?}); reset it first"),
            });
        }
        let t = self.time();
        // 1–3: controller, physics, perturbations.
        let targets = match self.control(world, controller, t) {
            ControlFlow::Continue(targets) => targets,
            ControlFlow::Break(end) => return Ok(self.finish(end)),
        };
        if let ControlFlow::Break(end) = self.physics(world, &targets)? {
            return Ok(self.finish(end));
        }
        let t_after = t + self.period;
        self.perturb(world, t_after)?;

        // 4–6: score the post-physics state against the reference the tick used.
        let state = world.state();
        if !state.is_finite() {
            return Ok(self.finish(EndReason::NonFiniteState {
                detail: format!("after the physics steps at t = {t_after:.3} s"),
            }));
        }
        let features = self.features(state)?;
        let step = match self.reward(state, &features, controller.lower().dofs()) {
            Ok(s) => s,
            Err(e) => {
                return Ok(self.finish(EndReason::NonFiniteState {
                    detail: e.to_string(),
                }))
            }
        };
        self.cumulative += step.total;
        for (s, c) in self.term_sums.iter_mut().zip(step.contributions) {
            *s += c;
        }
        let dof_sq = self.tracking.add(
            state.joint_positions(),
            &self.current.q,
            &self.tracked,
            &features,
        );
        self.lived += 1;

        // 7: termination; 8: the recorder and the observer see the finished tick.
        let end = self.termination(state, dof_sq);
        let view = TickView {
            tick: self.tick - 1,
            time: t_after,
            state,
            kinematics: &self.data,
            reference: &self.current,
            preview: &self.preview,
            targets: &targets,
            reward: &step,
            end: end.as_ref(),
        };
        if let Some(tr) = self.trajectory.as_mut() {
            tr.record(&self.spec, &view);
        }
        observer.on_tick(&view);

        // What the next tick's reward terms difference against.
        self.qd_prev.copy_from_slice(state.joint_velocities());
        self.action_prev.copy_from_slice(&self.action);
        self.targets_prev = Some(targets.q);
        self.feet_prev = Some(features.foot_pos);
        self.end = end.clone();
        Ok(TickOutcome {
            reward: step.total,
            end,
        })
    }

    /// Stage 1, the controller: samples the reference for the tick at time `t` and has the
    /// controller write its targets; keeps the fallbacks, the largest target step of the upper
    /// body and the lower body's action (q* − q0) / scale for the rewards.
    fn control(
        &mut self,
        world: &dyn World,
        controller: &mut DecoupledController,
        t: f64,
    ) -> ControlFlow<EndReason, JointTargets> {
        self.sample_refs();
        let state = world.state();
        if !state.is_finite() {
            return ControlFlow::Break(EndReason::NonFiniteState {
                detail: format!("at t = {t:.3} s"),
            });
        }
        let input = ControlInput {
            time: t,
            period: self.period,
            state,
            reference: &self.current,
            preview: &self.preview,
        };
        let targets = match controller.tick(&input) {
            Ok(t) => t.clone(),
            Err(e) => {
                return ControlFlow::Break(EndReason::ControllerFailed {
                    detail: e.to_string(),
                })
            }
        };
        if let Some(reason) = controller.fallback() {
            if self.fallbacks.len() < 20 {
                self.fallbacks.push((self.tick, reason.to_owned()));
            }
        }
        if let Some(prev) = &self.targets_prev {
            for &j in controller.upper().dofs() {
                self.max_target_step = self.max_target_step.max((targets.q[j] - prev[j]).abs());
            }
        }
        for (a, &j) in self.action.iter_mut().zip(controller.lower().dofs()) {
            *a = (targets.q[j] - self.default_pose[j]) / self.config.action_scale;
        }
        ControlFlow::Continue(targets)
    }

    /// Stage 2, physics: the targets under the SDK's PD law for `decimation` steps.
    fn physics(
        &mut self,
        world: &mut dyn World,
        targets: &JointTargets,
    ) -> Result<ControlFlow<EndReason>, ControlError> {
        world.command(Command::Pd {
            targets: &targets.q,
            feedforward: Some(&targets.feedforward),
        })?;
        for _ in 0..self.decimation {
            match world.step() {
                Ok(()) => {}
                Err(SimError::Diverged { detail, .. }) => {
                    return Ok(ControlFlow::Break(EndReason::Diverged { detail }));
                }
                Err(e) => return Err(e.into()),
            }
        }
        self.tick += 1;
        Ok(ControlFlow::Continue(()))
    }

    /// Stage 3, perturbations due at `t_after` (the end of the tick): a push, a gravity re-draw.
    fn perturb(&mut self, world: &mut dyn World, t_after: f64) -> Result<(), ControlError> {
        if let (Some(p), Some(due)) = (self.config.pushes, self.next_push) {
            if t_after + 1e-9 >= due {
                let delta = p.draw(world.state().base_linear_velocity, &mut self.rng);
                world.push(delta)?;
                self.next_push = Some(due + p.interval);
            }
        }
        if let (Some(r), Some(due)) = (&self.randomizer, self.next_gravity) {
            if t_after + 1e-9 >= due {
                self.dynamics.gravity = r.gravity(&mut self.rng);
                world.set_dynamics(&self.dynamics)?;
                self.next_gravity = r.gravity_interval().map(|i| due + i);
            }
        }
        Ok(())
    }

    /// Stage 4, the reward features of the post-physics `state`: forward kinematics of the state
    /// and of the current reference, key bodies and their targets, the feet, base and reference
    /// velocities and angles.
    fn features(&mut self, state: &RobotState) -> Result<Features, ControlError> {
        let model = self.spec.model();
        let current = &self.current;
        let nonfinite = |what: &str, e: signbot_core::model::StateError| ControlError::NonFinite {
            what: what.into(),
            detail: e.to_string(),
        };
        kinematics::forward_kinematics(model, &mut self.data, &state.q)
            .map_err(|e| nonfinite("state", e))?;
        let off = model.q_offset();
        self.fk_ref_q[off..].copy_from_slice(&current.q);
        kinematics::forward_kinematics(model, &mut self.ref_data, &self.fk_ref_q)
            .map_err(|e| nonfinite("reference", e))?;
        let ref_rot = quat_from_xyzw(&current.root_orientation_xyzw);
        for (k, &l) in self.key_links.iter().enumerate() {
            let p = kinematics::link_pose(model, &self.data, l).translation;
            self.key_pos[3 * k..3 * k + 3].copy_from_slice(p.as_slice());
            let local = kinematics::link_pose(model, &self.ref_data, l).translation;
            let world_ref = ref_rot * local + Vector3::from(current.root_position);
            self.key_ref_world[3 * k..3 * k + 3].copy_from_slice(world_ref.as_slice());
        }
        key_body_targets(
            &self.key_ref_world,
            &current.root_position,
            &state.base_position,
            &mut self.key_ref,
        );
        let foot_pos: Vec<[f64; 3]> = self
            .feet
            .iter()
            .map(|&l| {
                kinematics::link_pose(model, &self.data, l)
                    .translation
                    .into()
            })
            .collect();
        let period = self.period;
        let foot_vel: Vec<[f64; 3]> = match &self.feet_prev {
            Some(prev) => foot_pos
                .iter()
                .zip(prev)
                .map(|(a, b)| [0, 1, 2].map(|i| (a[i] - b[i]) / period))
                .collect(),
            None => vec![[0.0; 3]; self.feet.len()],
        };
        let foot_heights: Vec<f64> = foot_pos.iter().map(|p| p[2]).collect();
        Ok(Features {
            rpy: roll_pitch_yaw(&state.base_orientation_xyzw),
            rpy_ref: current.root_roll_pitch_yaw(),
            base_lin_vel: state.base_linear_velocity_local().into(),
            lin_vel_ref_local: ref_rot
                .inverse_transform_vector(&Vector3::from(current.root_linear_velocity))
                .into(),
            q_ref_tracked: self.tracked.iter().map(|&j| current.q[j]).collect(),
            foot_pos,
            foot_vel,
            foot_heights,
        })
    }

    /// Stage 5, the reward of the tick from the state and its features; `lower_dofs` are the
    /// DoFs the dof-error term penalises.
    fn reward(
        &mut self,
        state: &RobotState,
        features: &Features,
        lower_dofs: &[usize],
    ) -> Result<RewardStep, ControlError> {
        self.rewards.step(&RewardInput {
            q: state.joint_positions(),
            qd: state.joint_velocities(),
            qd_prev: &self.qd_prev,
            q_default: &self.default_pose,
            torques: &state.tau,
            effort: &self.effort,
            q_lo: &self.q_lo,
            q_hi: &self.q_hi,
            tracked_dofs: &self.tracked,
            q_ref_tracked: &features.q_ref_tracked,
            lower_dofs,
            key_body_pos: &self.key_pos,
            key_body_pos_ref: &self.key_ref,
            base_lin_vel: features.base_lin_vel,
            lin_vel_ref_local: features.lin_vel_ref_local,
            base_ang_vel: state.base_angular_velocity_local().into(),
            projected_gravity: state.imu.projected_gravity,
            rpy: features.rpy,
            rpy_ref: features.rpy_ref,
            // The feet are the embodiment's contact links, in the world spec's order: their
            // forces are the state's first entries.
            foot_forces: &state.contact_forces[..self.feet.len()],
            foot_vel: &features.foot_vel,
            foot_heights: &features.foot_heights,
            collision_forces: &[],
            action: &self.action,
            action_prev: &self.action_prev,
        })
    }

    /// Stage 7, termination: a fall, a tilt, a tracking error over the limit (`dof_sq` is
    /// ‖q_S − q̂_S‖²), or the episode's last tick.
    fn termination(&self, state: &RobotState, dof_sq: f64) -> Option<EndReason> {
        let tm = &self.config.termination;
        let height = state.base_position[2];
        let g = state.imu.projected_gravity;
        let tilt = (-g[2]).clamp(-1.0, 1.0).acos();
        let floating = self.spec.model().is_floating();
        if tm.min_base_height.is_some_and(|h| floating && height < h) {
            Some(EndReason::Fell { height })
        } else if tm.max_tilt.is_some_and(|m| floating && tilt > m) {
            Some(EndReason::Tilted { tilt })
        } else if tm.max_dof_error.is_some_and(|m| dof_sq.sqrt() > m) {
            Some(EndReason::DofErrorExceeded {
                error: dof_sq.sqrt(),
            })
        } else if self.tick >= self.ticks {
            Some(EndReason::Completed)
        } else {
            None
        }
    }

    /// The report of the episode so far (complete once it has ended).
    pub fn report(&self, controller: &DecoupledController) -> EpisodeReport {
        let lived = self.lived;
        let mean = |s: f64| {
            if lived > 0 {
                s / lived as f64
            } else {
                f64::NAN
            }
        };
        let text = self.sampler.reference().text.clone();
        let end = self.end.clone().unwrap_or(EndReason::Completed);
        let weights = &self.config.reward_weights;
        EpisodeReport {
            embodiment: self.spec.name().to_owned(),
            backend: self.backend.clone(),
            lower_body: controller.lower().name().to_owned(),
            seed: self.config.seed,
            difficulty: text.as_deref().map(Difficulty::of_text),
            text,
            physics_hz: self.physics_hz,
            control_hz: self.control_hz,
            duration: self.duration,
            ticks: lived,
            fallbacks: self.fallbacks.clone(),
            metrics: EpisodeMetrics {
                dof_position_mse: mean(self.tracking.dof_position),
                yaw_mse: mean(self.tracking.yaw),
                linear_velocity_mse: mean(self.tracking.linear_velocity),
                roll_pitch_mse: mean(self.tracking.roll_pitch),
                cumulative_reward: self.cumulative,
                reward_terms: RewardTerm::ALL
                    .iter()
                    .filter(|t| weights.get(**t) != 0.0)
                    .map(|t| (t.name().to_owned(), self.term_sums[t.index()]))
                    .collect(),
                survived: end.survived(),
                survival_time: lived as f64 * self.period,
                max_target_step: self.max_target_step,
            },
            end,
        }
    }

    /// Takes the recorded trajectory (if recording).
    pub fn take_trajectory(&mut self) -> Option<Trajectory> {
        self.trajectory.take()
    }
}

/// Bound on the control ticks of one episode: [`limits::MAX_FRAMES`] (2 million, 11 hours at
/// 50 Hz). A recorded trajectory holds a row per tick, as a motion clip holds one per frame.
pub const MAX_EPISODE_TICKS: usize = limits::MAX_FRAMES;

/// Refuses an episode of `duration` seconds at `control_hz` longer than
/// [`limits::MAX_DURATION_SECONDS`] or than [`MAX_EPISODE_TICKS`] ticks, before anything is
/// allocated or simulated for it.
fn check_length(duration: f64, control_hz: f64) -> Result<(), ControlError> {
    let invalid = |detail: String| ControlError::InvalidConfig {
        what: "duration".into(),
        detail,
    };
    let max = limits::MAX_DURATION_SECONDS;
    if duration > max {
        return Err(invalid(format!(
            "{} s is longer than the limit of {max} s (24 hours)",
            limits::readable(duration)
        )));
    }
    let ticks = (duration * control_hz + 1e-9).floor();
    if ticks > MAX_EPISODE_TICKS as f64 {
        return Err(invalid(format!(
            "{} s at {} Hz is {} control ticks, over the limit of {MAX_EPISODE_TICKS}",
            limits::readable(duration),
            limits::readable(control_hz),
            limits::readable(ticks)
        )));
    }
    Ok(())
}

/// Runs whole episodes of one embodiment.
#[derive(Debug)]
pub struct EpisodeRunner<'a> {
    spec: &'a EmbodimentSpec,
    backend: String,
}

impl<'a> EpisodeRunner<'a> {
    /// A runner for `spec` on a backend called `backend` (for the report).
    pub fn new(spec: &'a EmbodimentSpec, backend: &str) -> Self {
        Self {
            spec,
            backend: backend.to_owned(),
        }
    }

    /// Runs one episode: resets `world`, drives it with `controller` along `sampler`'s reference.
    /// Errors are for things that make the episode meaningless (a reference for another robot,
    /// a bad configuration, a world that refuses a reset); a fall, a divergence or a non-finite
    /// state end the episode with their reason in the report instead.
    pub fn run(
        &mut self,
        world: &mut dyn World,
        controller: &mut DecoupledController,
        sampler: &ReferenceSampler,
        config: &EpisodeConfig,
    ) -> Result<Episode, ControlError> {
        self.run_observed(world, controller, sampler, config, &mut NoObserver)
    }

    /// [`run`](Self::run), showing every tick to `observer` (a live viewer, a logger).
    pub fn run_observed(
        &mut self,
        world: &mut dyn World,
        controller: &mut DecoupledController,
        sampler: &ReferenceSampler,
        config: &EpisodeConfig,
        observer: &mut dyn EpisodeObserver,
    ) -> Result<Episode, ControlError> {
        let lower = controller.lower().dofs().to_vec();
        let mut stepper = EpisodeStepper::new(
            Arc::new(self.spec.clone()),
            &self.backend,
            Arc::new(sampler.clone()),
            config,
            &lower,
        )?;
        stepper.reset(world, controller, None, None)?;
        loop {
            let outcome = stepper.tick_observed(world, controller, observer)?;
            if outcome.end.is_some() {
                break;
            }
        }
        Ok(Episode {
            report: stepper.report(controller),
            trajectory: stepper.take_trajectory(),
        })
    }
}

/// Mean and standard deviation (population) of a metric over episodes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MeanStd {
    /// Mean.
    pub mean: f64,
    /// Standard deviation.
    pub std: f64,
}

impl MeanStd {
    /// Of a set of values (NaN mean for none).
    pub fn of(values: &[f64]) -> Self {
        let n = values.len() as f64;
        let mean = values.iter().sum::<f64>() / n;
        let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
        Self {
            mean,
            std: var.sqrt(),
        }
    }
}

/// The metrics of several episodes (seeds, clips) summarized as mean ± std.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MetricsSummary {
    /// Episodes summarized.
    pub episodes: usize,
    /// DoF position MSE.
    pub dof_position_mse: MeanStd,
    /// Yaw MSE.
    pub yaw_mse: MeanStd,
    /// Linear velocity MSE.
    pub linear_velocity_mse: MeanStd,
    /// Roll & pitch MSE.
    pub roll_pitch_mse: MeanStd,
    /// Cumulative reward.
    pub cumulative_reward: MeanStd,
    /// Fraction of episodes survived.
    pub survival_rate: f64,
}

impl MetricsSummary {
    /// Summarizes episodes (the metrics of each are averaged over the ticks it lived).
    pub fn of(reports: &[&EpisodeReport]) -> Self {
        let get = |f: fn(&EpisodeMetrics) -> f64| {
            MeanStd::of(
                &reports
                    .iter()
                    .map(|r| f(&r.metrics))
                    .filter(|x| x.is_finite())
                    .collect::<Vec<_>>(),
            )
        };
        Self {
            episodes: reports.len(),
            dof_position_mse: get(|m| m.dof_position_mse),
            yaw_mse: get(|m| m.yaw_mse),
            linear_velocity_mse: get(|m| m.linear_velocity_mse),
            roll_pitch_mse: get(|m| m.roll_pitch_mse),
            cumulative_reward: get(|m| m.cumulative_reward),
            survival_rate: reports.iter().filter(|r| r.metrics.survived).count() as f64
                / reports.len().max(1) as f64,
        }
    }

    /// Summaries per difficulty bucket (episodes without text are left out), then all together.
    pub fn by_difficulty(reports: &[EpisodeReport]) -> Vec<(String, Self)> {
        let mut out = Vec::new();
        for d in [Difficulty::Easy, Difficulty::Medium, Difficulty::Hard] {
            let of: Vec<&EpisodeReport> =
                reports.iter().filter(|r| r.difficulty == Some(d)).collect();
            if !of.is_empty() {
                out.push((d.name().to_owned(), Self::of(&of)));
            }
        }
        out.push((
            "all".to_owned(),
            Self::of(&reports.iter().collect::<Vec<_>>()),
        ));
        out
    }
}

/// The paper's evaluation seeds.
pub const EVALUATION_SEEDS: [u64; 3] = [123, 321, 1];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn difficulty_buckets_follow_the_paper() {
        assert_eq!(Difficulty::of_text("hello"), Difficulty::Easy);
        assert_eq!(Difficulty::of_text(&"w ".repeat(10)), Difficulty::Easy);
        assert_eq!(Difficulty::of_text(&"w ".repeat(11)), Difficulty::Medium);
        assert_eq!(Difficulty::of_text(&"w ".repeat(20)), Difficulty::Medium);
        assert_eq!(Difficulty::of_text(&"w ".repeat(21)), Difficulty::Hard);
    }

    #[test]
    fn mean_std_is_the_population_one() {
        let m = MeanStd::of(&[1.0, 3.0]);
        assert_eq!((m.mean, m.std), (2.0, 1.0));
    }

    #[test]
    fn yaw_errors_wrap() {
        assert!((wrap_angle(2.0 * std::f64::consts::PI - 0.1) + 0.1).abs() < 1e-12);
    }
}
