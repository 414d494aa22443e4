//! An ONNX policy behind PolicyLowerBody on H1, with the layout and the action config read from
//! files, as an externally trained policy is plugged.

mod common;

use common::{forward, random_mlp};
use rand::SeedableRng;
use signbot::control::observation::{ObservationBuilder, ObservationLayout};
use signbot::control::policy::{ActionConfig, PolicyLowerBody};
use signbot::control::{
    ControlError, ControlInput, JointTargets, LowerBodyController, ReferenceSample,
};
use signbot::embodiment::EmbodimentSpec;
use signbot::sim::RobotState;
use signbot_onnx::{export_mlp, Activation, DenseLayer, OnnxPolicy};

fn h1() -> EmbodimentSpec {
    EmbodimentSpec::from_manifest_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../embodiments/h1/h1.toml"
    ))
    .unwrap()
}

/// A standing state with the joints a little off the default pose and moving.
fn state(spec: &EmbodimentSpec) -> RobotState {
    let model = spec.model();
    let mut state = RobotState::zeros(model.nq(), model.nv(), model.dof(), 2);
    state.q = spec.default_configuration();
    let (nq, nv, dof) = (model.nq(), model.nv(), model.dof());
    for j in 0..dof {
        state.q[nq - dof + j] += 0.01 * ((j % 7) as f64 - 3.0);
        state.v[nv - dof + j] = 0.1 * ((j % 5) as f64 - 2.0);
    }
    state.imu.angular_velocity = [0.1, -0.05, 0.02];
    state
}

fn reference(spec: &EmbodimentSpec) -> ReferenceSample {
    let model = spec.model();
    let mut sample = ReferenceSample::zeros(model.dof(), spec.keypoints().len());
    sample.q = spec.default_pose().to_vec();
    sample.root_position = [0.0, 0.0, 0.98];
    sample
}

/// The layout as JSON and the action config as TOML (H1's, from its manifest), written and read
/// back.
fn configs_from_files() -> (ObservationLayout, ActionConfig) {
    let spec = h1();
    let h1_layout = ObservationLayout::for_embodiment(&spec).unwrap();
    let h1_actions = ActionConfig::for_embodiment(&spec).unwrap();
    let dir = common::temp_dir("lower_body_configs");
    let layout_path = dir.join("layout.json");
    let actions_path = dir.join("actions.toml");
    std::fs::write(
        &layout_path,
        serde_json::to_string_pretty(&h1_layout).unwrap(),
    )
    .unwrap();
    std::fs::write(&actions_path, toml::to_string(&h1_actions).unwrap()).unwrap();
    let layout: ObservationLayout =
        serde_json::from_str(&std::fs::read_to_string(&layout_path).unwrap()).unwrap();
    let actions: ActionConfig =
        toml::from_str(&std::fs::read_to_string(&actions_path).unwrap()).unwrap();
    assert_eq!(layout, h1_layout);
    assert_eq!(actions, h1_actions);
    (layout, actions)
}

#[test]
fn an_onnx_mlp_2211_to_11_drives_h1s_legs_for_one_tick() {
    let spec = h1();
    let (layout, actions) = configs_from_files();
    let layers = random_mlp(&[2211, 512, 256, 128, 11], Activation::Elu, 50);
    let dir = common::temp_dir("lower_body_mlp");
    let path = dir.join("actor.onnx");
    std::fs::write(&path, export_mlp(&layers, "obs", "actions").unwrap()).unwrap();

    let policy = OnnxPolicy::load_for(&path, &spec, &layout, &actions).unwrap();
    let mut lower =
        PolicyLowerBody::new("onnx", Box::new(policy), &spec, &layout, &actions).unwrap();
    let (state, sample) = (state(&spec), reference(&spec));
    let input = ControlInput {
        time: 0.0,
        period: 0.02,
        state: &state,
        reference: &sample,
        preview: &sample,
    };
    lower.reset(&input).unwrap();
    let mut out = JointTargets::new(spec.default_pose());
    lower.update(&input, &mut out).unwrap();
    assert!(out.is_finite());

    // The same tick by hand: observation, plain forward pass, q* = 0.25·clip(a) + q0.
    let mut builder = ObservationBuilder::new(&layout, &spec).unwrap();
    let mut rng = rand::rngs::SmallRng::seed_from_u64(0);
    let obs = builder
        .build(&input, &[0.0; 11], &mut rng)
        .unwrap()
        .to_vec();
    let a = forward(&layers, &obs);
    let resolved = actions.resolve(&spec).unwrap();
    let q0 = spec.default_pose();
    let mut moved = 0;
    for (k, &(d, clip)) in resolved.iter().enumerate() {
        let want = 0.25 * (a[k] as f64).clamp(-clip, clip) + q0[d];
        assert!(
            (out.q[d] - want).abs() < 1e-5,
            "DoF {d}: {} vs {want}",
            out.q[d]
        );
        assert!((lower.last_action()[k] - a[k] as f64).abs() < 1e-5);
        moved += usize::from((out.q[d] - q0[d]).abs() > 1e-6);
    }
    assert!(moved > 5, "the policy moves the legs");
    // The DoFs the policy does not drive keep what they had.
    let driven: Vec<usize> = resolved.iter().map(|r| r.0).collect();
    for d in (0..spec.model().dof()).filter(|d| !driven.contains(d)) {
        assert_eq!(out.q[d], q0[d]);
    }
}

#[test]
fn a_non_finite_action_fails_the_tick_in_policy_lower_body() {
    let spec = h1();
    let (layout, actions) = configs_from_files();
    // cos(ψ − ψ̂) = 1 sits at 6 in every proprio frame; 3e38 · 1 + 3e38 · 1 overflows to +inf.
    let mut weight = vec![0.0f32; 11 * 2211];
    weight[3 * 2211 + 6] = 3e38;
    weight[3 * 2211 + 133 + 6] = 3e38;
    let layer = DenseLayer {
        weight,
        bias: vec![0.0; 11],
        activation: Activation::Identity,
    };
    let bytes = export_mlp(&[layer], "obs", "actions").unwrap();
    let policy = OnnxPolicy::from_bytes(&bytes, 2211, 11).unwrap();
    let mut lower =
        PolicyLowerBody::new("onnx", Box::new(policy), &spec, &layout, &actions).unwrap();
    let (state, sample) = (state(&spec), reference(&spec));
    let input = ControlInput {
        time: 0.0,
        period: 0.02,
        state: &state,
        reference: &sample,
        preview: &sample,
    };
    let mut out = JointTargets::new(spec.default_pose());
    let err = lower.update(&input, &mut out).unwrap_err();
    assert!(matches!(err, ControlError::NonFinite { .. }), "{err:?}");
    assert!(err.to_string().contains("action 3 is inf"), "{err}");
}
