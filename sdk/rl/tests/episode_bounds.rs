//! An episode's rates and length are bounded (issue 21): a control rate of 1e-300 Hz or a
//! physics rate of 1e12 Hz, an episode over 24 hours or over the tick limit are refused when
//! the episode is set up, with an error naming the setting, before anything is allocated or
//! simulated.

use std::sync::Arc;

use signbot_control::ReferenceSampler;
use signbot_core::embodiment::EmbodimentSpec;
use signbot_core::limits::MAX_DURATION_SECONDS;
use signbot_core::motion::{FiniteDifference, RobotReference};
use signbot_rl::episode::{EndReason, EpisodeConfig, EpisodeStepper, MAX_EPISODE_TICKS};

fn hand() -> EmbodimentSpec {
    EmbodimentSpec::from_manifest_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../embodiments/linker_hand/linker_hand.toml"
    ))
    .unwrap()
}

/// A still reference of `frames` frames at `fps` (0.1 fps makes a long one from few frames).
fn still(spec: &EmbodimentSpec, frames: usize, fps: f64) -> RobotReference {
    let model = spec.model();
    let pose: Vec<f64> = spec.default_pose().to_vec();
    RobotReference {
        embodiment: spec.name().into(),
        fps,
        dof_names: model.dof_names().map(str::to_owned).collect(),
        q: pose.repeat(frames),
        qd: Vec::new(),
        keypoint_names: spec.keypoints().iter().map(|k| k.name.clone()).collect(),
        keypoints: vec![0.0; frames * spec.keypoints().len() * 3],
        root_position: vec![0.0; frames * 3],
        root_orientation_xyzw: [0.0, 0.0, 0.0, 1.0].repeat(frames),
        root_linear_velocity: Vec::new(),
        root_angular_velocity: Vec::new(),
        text: None,
    }
    .with_finite_difference_velocities(FiniteDifference::Forward)
}

/// The error of setting up an episode of `reference` under `config` (panics if it is accepted).
fn refused(spec: &EmbodimentSpec, reference: RobotReference, config: &EpisodeConfig) -> String {
    let sampler = ReferenceSampler::for_embodiment(reference, spec).unwrap();
    EpisodeStepper::new(
        Arc::new(spec.clone()),
        "reference",
        Arc::new(sampler),
        config,
        &[],
    )
    .map(|_| ())
    .expect_err("the episode is refused")
    .to_string()
}

#[test]
fn an_absurd_control_rate_is_refused_though_it_divides_the_physics_rate() {
    let spec = hand();
    let mut config = EpisodeConfig::for_embodiment(&spec).unwrap();
    // 200 Hz / 1e-300 Hz is a whole number: the divisibility check alone let it through.
    config.physics_hz = Some(200.0);
    config.control_hz = Some(1e-300);
    let err = refused(&spec, still(&spec, 11, 10.0), &config);
    assert!(
        err.contains("control_hz") && err.contains("1e-300 Hz") && err.contains("1 to 100000 Hz"),
        "{err}"
    );
}

#[test]
fn an_absurd_physics_rate_is_refused() {
    let spec = hand();
    let mut config = EpisodeConfig::for_embodiment(&spec).unwrap();
    config.physics_hz = Some(1e12);
    config.control_hz = Some(50.0);
    let err = refused(&spec, still(&spec, 11, 10.0), &config);
    assert!(
        err.contains("physics_hz") && err.contains("1e12 Hz") && err.contains("1 to 100000 Hz"),
        "{err}"
    );
}

#[test]
fn an_episode_over_24_hours_is_refused() {
    let spec = hand();
    let mut config = EpisodeConfig::for_embodiment(&spec).unwrap();
    // 9,002 frames at 0.1 fps: a reference of 90,010 s, the episode its whole length.
    config.physics_hz = Some(1000.0);
    config.control_hz = Some(1.0);
    let err = refused(&spec, still(&spec, 9_002, 0.1), &config);
    assert!(
        err.contains("duration") && err.contains(&format!("{MAX_DURATION_SECONDS} s")),
        "{err}"
    );
}

#[test]
fn an_episode_over_the_tick_limit_is_refused() {
    let spec = hand();
    let mut config = EpisodeConfig::for_embodiment(&spec).unwrap();
    // 30,000 s (under 24 hours) at 100 Hz is 3 million control ticks.
    config.physics_hz = Some(1000.0);
    config.control_hz = Some(100.0);
    config.duration = Some(30_000.0);
    let err = refused(&spec, still(&spec, 3_001, 0.1), &config);
    assert!(
        err.contains("control ticks") && err.contains(&MAX_EPISODE_TICKS.to_string()),
        "{err}"
    );
}

#[test]
fn an_end_reason_reads_as_a_sentence() {
    let fell = EndReason::Fell { height: 0.41234 }.to_string();
    assert_eq!(fell, "the base fell to 0.412 m");
    let diverged = EndReason::Diverged {
        detail: "NaN in the solver".into(),
    }
    .to_string();
    assert_eq!(diverged, "the simulation diverged: NaN in the solver");
    for reason in [
        EndReason::Completed,
        EndReason::Tilted { tilt: 1.0 },
        EndReason::DofErrorExceeded { error: 3.5 },
        EndReason::NonFiniteState { detail: "x".into() },
        EndReason::ControllerFailed { detail: "y".into() },
    ] {
        let text = reason.to_string();
        assert!(!text.contains('{') && !text.contains("::"), "{text}");
    }
}
