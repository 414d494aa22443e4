//! Episodes on the SDK's reference backend (no contacts): the fixed-base Linker hand tracks a
//! reference under the decoupled controller; bad input ends the episode with its reason.

use signbot_control::{DecoupledController, PdStand, ReferenceSampler};
use signbot_core::embodiment::EmbodimentSpec;
use signbot_core::motion::{FiniteDifference, RobotReference};
use signbot_core::sim::reference::ReferenceBackend;
use signbot_core::sim::{
    Command, DynamicsParams, PhysicsBackend, Pose, RobotState, SimError, World, WorldDims,
    WorldSpec,
};
use signbot_rl::episode::{
    EndReason, EpisodeConfig, EpisodeObserver, EpisodeRunner, EpisodeStepper, TickView,
};

fn hand() -> EmbodimentSpec {
    EmbodimentSpec::from_manifest_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../embodiments/linker_hand/linker_hand.toml"
    ))
    .unwrap()
}

/// 2 s of every finger closing and opening slowly, inside the joint limits.
fn curling(spec: &EmbodimentSpec, seconds: f64) -> RobotReference {
    let model = spec.model();
    let dof = model.dof();
    let fps = 50.0;
    let frames = (seconds * fps) as usize + 1;
    let mut q = Vec::with_capacity(frames * dof);
    for f in 0..frames {
        let s = 0.5 - 0.5 * (std::f64::consts::PI * f as f64 / fps).cos();
        for &j in model.dof_joints() {
            let l = model.joints()[j].limits;
            q.push(l.lower + (0.2 + 0.6 * s) * (l.upper - l.lower));
        }
    }
    RobotReference {
        embodiment: spec.name().into(),
        fps,
        dof_names: model.dof_names().map(str::to_owned).collect(),
        q,
        qd: Vec::new(),
        keypoint_names: spec.keypoints().iter().map(|k| k.name.clone()).collect(),
        keypoints: vec![0.0; frames * spec.keypoints().len() * 3],
        root_position: vec![0.0; frames * 3],
        root_orientation_xyzw: [0.0, 0.0, 0.0, 1.0].repeat(frames),
        root_linear_velocity: Vec::new(),
        root_angular_velocity: Vec::new(),
        text: Some("fist".into()),
    }
    .with_finite_difference_velocities(FiniteDifference::Forward)
}

/// The reference backend integrates the PD law explicitly, so the manifest's implicit-drive
/// finger gains (kp 10⁴ on 10 g links) would diverge: soft gains at 1 kHz physics instead (they sag under gravity: the PD error is only bounded here).
fn soft_world(spec: &EmbodimentSpec) -> Box<dyn World> {
    let mut ws = WorldSpec::for_embodiment(spec)
        .without_ground()
        .with_dt(2e-4);
    for a in &mut ws.actuators {
        a.kp = 0.05;
        a.kd = 4e-4;
    }
    ReferenceBackend.create_world(&ws).unwrap()
}

fn soft_config(spec: &EmbodimentSpec) -> EpisodeConfig {
    let mut config = EpisodeConfig::for_embodiment(spec).unwrap();
    // Fingers of grams move at the tracker's 8 rad/s: the reference backend's semi-implicit
    // integration of these soft gains needs 5 kHz to stay stable (at 1 kHz it diverged).
    config.physics_hz = Some(5000.0);
    config
}

fn controller(spec: &EmbodimentSpec) -> DecoupledController {
    DecoupledController::with_reference_tracker(spec, Box::new(PdStand::new(spec))).unwrap()
}

#[test]
fn the_linker_hand_tracks_a_curl_on_the_reference_backend() {
    let spec = hand();
    let sampler = ReferenceSampler::for_embodiment(curling(&spec, 2.0), &spec).unwrap();
    let mut world = soft_world(&spec);
    let mut c = controller(&spec);
    let config = soft_config(&spec);
    let episode = EpisodeRunner::new(&spec, "reference")
        .run(world.as_mut(), &mut c, &sampler, &config)
        .unwrap();
    let r = &episode.report;
    assert_eq!(r.end, EndReason::Completed, "{r:?}");
    assert_eq!(r.ticks, 100);
    // A hand's tracked subset is its fingers: the last tick follows the reference within the
    // tracker's lag, and the DoF error measures them.
    assert!(
        r.metrics.dof_position_mse > 0.0 && r.metrics.dof_position_mse < 0.05,
        "{r:?}"
    );
    let t = episode.trajectory.unwrap();
    let dof = spec.model().dof();
    let last = &t.q[(r.ticks - 1) * dof..];
    let wanted = &t.q_reference[(r.ticks - 1) * dof..];
    let targets = &t.targets[(r.ticks - 1) * dof..];
    let max_diff = |a: &[f64], b: &[f64]| {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
    };
    let tracking = max_diff(targets, wanted);
    let following = max_diff(last, targets);
    assert!(
        tracking < 0.15 && following < 0.6,
        "tracker {tracking} rad, PD {following} rad"
    );
    assert!(
        r.metrics.max_target_step < 0.2,
        "{}",
        r.metrics.max_target_step
    );
}

/// Every tick an observer was shown, and the ends.
#[derive(Debug, Default)]
struct Log {
    ticks: Vec<usize>,
    times: Vec<f64>,
    rewards: Vec<f64>,
    q_reference: Vec<f64>,
    ended_at_tick: Vec<bool>,
    ends: Vec<EndReason>,
}

impl EpisodeObserver for Log {
    fn on_tick(&mut self, tick: &TickView<'_>) {
        self.ticks.push(tick.tick);
        self.times.push(tick.time);
        self.rewards.push(tick.reward.total);
        self.q_reference.extend_from_slice(&tick.reference.q);
        self.ended_at_tick.push(tick.end.is_some());
    }

    fn on_end(&mut self, end: &EndReason) {
        self.ends.push(end.clone());
    }
}

#[test]
fn an_observer_sees_each_scored_tick_once_in_order_and_changes_nothing() {
    let spec = hand();
    let sampler = ReferenceSampler::for_embodiment(curling(&spec, 1.0), &spec).unwrap();
    let config = soft_config(&spec);
    let plain = EpisodeRunner::new(&spec, "reference")
        .run(
            soft_world(&spec).as_mut(),
            &mut controller(&spec),
            &sampler,
            &config,
        )
        .unwrap();
    let mut log = Log::default();
    let observed = EpisodeRunner::new(&spec, "reference")
        .run_observed(
            soft_world(&spec).as_mut(),
            &mut controller(&spec),
            &sampler,
            &config,
            &mut log,
        )
        .unwrap();
    assert_eq!(observed, plain, "observing changes no number");
    let t = observed.trajectory.unwrap();
    assert_eq!(log.ticks, (0..observed.report.ticks).collect::<Vec<_>>());
    assert_eq!(log.times, t.time);
    assert_eq!(log.rewards, t.reward);
    assert_eq!(log.q_reference, t.q_reference);
    let last = log.ended_at_tick.len() - 1;
    assert!(log.ended_at_tick[last] && !log.ended_at_tick[..last].contains(&true));
    assert_eq!(log.ends, vec![EndReason::Completed]);

    // A closure is an observer too; a tick that is not scored is not shown, its end is.
    let inner = soft_world(&spec);
    let mut world = NanAfter {
        inner,
        steps: 0,
        after: 500,
        corrupted: None,
        commands: Vec::new(),
    };
    let mut shown = 0;
    let episode = EpisodeRunner::new(&spec, "reference")
        .run_observed(
            &mut world,
            &mut controller(&spec),
            &sampler,
            &config,
            &mut |_: &TickView<'_>| shown += 1,
        )
        .unwrap();
    assert_eq!(shown, episode.report.ticks);
    assert_eq!(shown, 4);
}

/// A world that reports a NaN joint velocity from its `after`-th step on (a test double for a
/// backend that lets a NaN through).
#[derive(Debug)]
struct NanAfter {
    inner: Box<dyn World>,
    steps: usize,
    after: usize,
    corrupted: Option<RobotState>,
    commands: Vec<Vec<f64>>,
}

impl World for NanAfter {
    fn dims(&self) -> WorldDims {
        self.inner.dims()
    }
    fn reset(&mut self, q: &[f64], v: &[f64]) -> Result<(), SimError> {
        self.steps = 0;
        self.corrupted = None;
        self.inner.reset(q, v)
    }
    fn command(&mut self, command: Command<'_>) -> Result<(), SimError> {
        if let Command::Pd { targets, .. } = command {
            self.commands.push(targets.to_vec());
        }
        self.inner.command(command)
    }
    fn step(&mut self) -> Result<(), SimError> {
        self.inner.step()?;
        self.steps += 1;
        if self.steps >= self.after {
            let mut s = self.inner.state().clone();
            s.v[2] = f64::NAN;
            self.corrupted = Some(s);
        }
        Ok(())
    }
    fn state(&self) -> &RobotState {
        self.corrupted
            .as_ref()
            .unwrap_or_else(|| self.inner.state())
    }
    fn push(&mut self, delta: [f64; 3]) -> Result<(), SimError> {
        self.inner.push(delta)
    }
    fn set_dynamics(&mut self, params: &DynamicsParams) -> Result<(), SimError> {
        self.inner.set_dynamics(params)
    }
    fn link_poses(&self, out: &mut [Pose]) -> Result<(), SimError> {
        self.inner.link_poses(out)
    }
}

#[test]
fn a_nan_state_ends_the_episode_with_its_reason_and_no_nan_reaches_the_world() {
    let spec = hand();
    let sampler = ReferenceSampler::for_embodiment(curling(&spec, 1.0), &spec).unwrap();
    let inner = soft_world(&spec);
    let mut world = NanAfter {
        inner,
        steps: 0,
        after: 500,
        corrupted: None,
        commands: Vec::new(),
    };
    let mut c = controller(&spec);
    let config = soft_config(&spec);
    let episode = EpisodeRunner::new(&spec, "reference")
        .run(&mut world, &mut c, &sampler, &config)
        .unwrap();
    let r = &episode.report;
    // 100 physics steps per tick: the 5th tick's steps produce the NaN.
    assert!(
        matches!(r.end, EndReason::NonFiniteState { .. }),
        "{:?}",
        r.end
    );
    assert_eq!(r.ticks, 4);
    assert!(!r.metrics.survived);
    // The NaN tick is not scored: the means cover the four good ticks.
    assert!(r.metrics.dof_position_mse.is_finite());
    assert!(r.metrics.cumulative_reward.is_finite());
    assert_eq!(world.commands.len(), 5, "no command after the NaN state");
    assert!(world.commands.iter().flatten().all(|x| x.is_finite()));
    // A reference with a NaN is refused before any episode.
    let mut bad = curling(&spec, 1.0);
    bad.q[7] = f64::NAN;
    let err = ReferenceSampler::for_embodiment(bad, &spec)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("not finite") && err.contains("frame 0"),
        "{err}"
    );
}

#[test]
fn a_reference_for_another_embodiment_or_too_short_is_an_error() {
    let spec = hand();
    let mut other = curling(&spec, 1.0);
    other.embodiment = "h1".into();
    let err = ReferenceSampler::for_embodiment(other, &spec)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("'h1'") && err.contains("'linker_hand'"),
        "{err}"
    );
    let sampler = ReferenceSampler::for_embodiment(curling(&spec, 1.0), &spec).unwrap();
    let mut config = EpisodeConfig::for_embodiment(&spec).unwrap();
    config.duration = Some(3.0);
    let err = EpisodeStepper::new(
        std::sync::Arc::new(spec.clone()),
        "reference",
        std::sync::Arc::new(sampler),
        &config,
        &[],
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("1.000 s long") && err.contains("3.000 s"),
        "{err}"
    );
}
