//! The ONNX writer: the structure of what it writes, SignBot's actor against a plain forward
//! pass, refused networks.

mod common;

use common::{assert_close, forward, random_mlp, random_vector};
use prost::Message;
use signbot::control::policy::Policy;
use signbot_onnx::{
    export_mlp, export_mlp_with, export_signbot_actor, Activation, BatchDim, DenseLayer,
    ExportOptions, OnnxPolicy, OnnxPolicyError, SignbotActor, IR_VERSION, OPSET,
};
use tract_onnx::pb;

/// SignBot's actor (paper §IV-B, 247 → 512 → 256 → 128 → 11) with random weights; ELU after every
/// layer but the MLP's last.
fn signbot_actor(seed: u64) -> SignbotActor {
    let elu_all = |mut layers: Vec<DenseLayer>| {
        layers
            .iter_mut()
            .for_each(|l| l.activation = Activation::Elu);
        layers
    };
    SignbotActor {
        frame_encoder: elu_all(random_mlp(&[133, 128, 16], Activation::Elu, seed)),
        merge_encoder: elu_all(random_mlp(&[64, 16], Activation::Elu, seed + 1)),
        mlp: random_mlp(&[247, 512, 256, 128, 11], Activation::Elu, seed + 2),
        history_frames: 4,
        proprio: 133,
        demo: 98,
        observation_size: 2211,
    }
}

/// The actor's forward pass, written out from the paper's description.
fn actor_forward(a: &SignbotActor, obs: &[f32]) -> Vec<f32> {
    let p = a.proprio;
    let mut codes = Vec::new();
    for k in 0..a.history_frames {
        codes.extend(forward(&a.frame_encoder, &obs[k * p..(k + 1) * p]));
    }
    let mut x = forward(&a.merge_encoder, &codes);
    let start = a.history_frames * p;
    x.extend_from_slice(&obs[start..start + p + a.demo]);
    forward(&a.mlp, &x)
}

#[test]
fn the_mlp_is_an_opset_13_model_of_gemm_and_activation_nodes() {
    let layers = random_mlp(&[10, 8, 6, 3], Activation::Elu, 1);
    let model = pb::ModelProto::decode(&*export_mlp(&layers, "obs", "action").unwrap()).unwrap();
    assert_eq!(model.ir_version, IR_VERSION);
    assert_eq!(model.opset_import.len(), 1);
    assert_eq!(
        (
            model.opset_import[0].domain.as_str(),
            model.opset_import[0].version
        ),
        ("", OPSET)
    );
    let g = model.graph.unwrap();
    let ops: Vec<&str> = g.node.iter().map(|n| n.op_type.as_str()).collect();
    assert_eq!(ops, ["Gemm", "Elu", "Gemm", "Elu", "Gemm"]);
    assert_eq!(g.node[4].output, ["action"]);
    assert_eq!(g.node[0].input[0], "obs");
    // Each node reads what the one before wrote.
    for w in g.node.windows(2) {
        assert_eq!(w[1].input[0], w[0].output[0]);
    }
    let trans_b = g.node[0]
        .attribute
        .iter()
        .find(|a| a.name == "transB")
        .unwrap();
    assert_eq!(trans_b.i, 1);
    // Weights as PyTorch's nn.Linear holds them: [out, in], raw little-endian float32.
    let w0 = g
        .initializer
        .iter()
        .find(|t| t.name == g.node[0].input[1])
        .unwrap();
    assert_eq!(w0.dims, [8, 10]);
    assert_eq!(w0.data_type, pb::tensor_proto::DataType::Float as i32);
    let first = f32::from_le_bytes(w0.raw_data[..4].try_into().unwrap());
    assert_eq!(first, layers[0].weight[0]);
    assert_eq!(w0.raw_data.len(), 4 * 80);
    assert_eq!(g.initializer.len(), 6);
}

#[test]
fn signbot_actor_matches_the_plain_forward_pass() {
    let actor = signbot_actor(20);
    for batch in [BatchDim::Fixed(1), BatchDim::Symbolic("batch".into())] {
        let options = ExportOptions::new("obs", "actions").with_batch(batch.clone());
        let bytes = export_signbot_actor(&actor, &options).unwrap();
        let ops: Vec<String> = pb::ModelProto::decode(&*bytes)
            .unwrap()
            .graph
            .unwrap()
            .node
            .iter()
            .map(|n| n.op_type.clone())
            .collect();
        for op in ["Slice", "Reshape", "Concat", "Gemm", "Elu"] {
            assert!(ops.iter().any(|o| o == op), "{op} in {ops:?}");
        }
        let mut policy = OnnxPolicy::from_bytes(&bytes, 2211, 11).unwrap();
        assert_eq!(policy.input_shape(), &[1, 2211], "{batch:?}");
        let mut action = [0.0f32; 11];
        for seed in 0..3 {
            let obs = random_vector(2211, 30 + seed);
            policy.act(&obs, &mut action).unwrap();
            assert_close(&action, &actor_forward(&actor, &obs));
        }
    }
}

#[test]
fn signbot_actor_reads_only_history_proprio_and_demo() {
    let actor = signbot_actor(40);
    let bytes = export_signbot_actor(&actor, &ExportOptions::new("obs", "actions")).unwrap();
    let mut policy = OnnxPolicy::from_bytes(&bytes, 2211, 11).unwrap();
    let obs = random_vector(2211, 41);
    let mut a = [0.0f32; 11];
    policy.act(&obs, &mut a).unwrap();
    // The privileged slots and the zeroed history (763..) do not change the action ...
    let mut other = obs.clone();
    other[763..].iter_mut().for_each(|x| *x = 5.0);
    let mut b = [0.0f32; 11];
    policy.act(&other, &mut b).unwrap();
    assert_eq!(a, b);
    // ... the oldest history frame and the last demo value do.
    for i in [0, 762] {
        let mut other = obs.clone();
        other[i] += 1.0;
        policy.act(&other, &mut b).unwrap();
        assert_ne!(a, b, "value {i}");
    }
}

#[test]
fn inconsistent_networks_are_refused_naming_the_layer() {
    let invalid = |r: Result<Vec<u8>, OnnxPolicyError>, needle: &str| match r {
        Err(e @ OnnxPolicyError::InvalidNetwork { .. }) => {
            assert!(e.to_string().contains(needle), "{e}")
        }
        other => panic!("expected InvalidNetwork with '{needle}', got {other:?}"),
    };
    invalid(export_mlp(&[], "obs", "action"), "no layers");
    let mut layers = random_mlp(&[4, 8, 2], Activation::Elu, 1);
    layers[1].weight.pop();
    invalid(export_mlp(&layers, "obs", "action"), "MLP layer 1");
    let mut layers = random_mlp(&[4, 8, 2], Activation::Elu, 1);
    layers[1] = random_mlp(&[7, 2], Activation::Elu, 2).remove(0);
    invalid(
        export_mlp(&layers, "obs", "action"),
        "layer 1 takes 7 inputs but receives 8",
    );
    let mut layers = random_mlp(&[4, 2], Activation::Elu, 1);
    layers[0].bias[1] = f32::NAN;
    invalid(export_mlp(&layers, "obs", "action"), "non-finite");
    let empty = DenseLayer {
        weight: vec![],
        bias: vec![],
        activation: Activation::Identity,
    };
    invalid(export_mlp(&[empty], "obs", "action"), "layer 0");
    let layers = random_mlp(&[4, 2], Activation::Elu, 1);
    invalid(export_mlp(&layers, "obs", "obs"), "distinct");
    invalid(export_mlp(&layers, "", "action"), "non-empty");
    invalid(
        export_mlp_with(
            &layers,
            &ExportOptions::new("obs", "action").with_batch(BatchDim::Fixed(0)),
        ),
        "batch of 0",
    );

    let options = ExportOptions::new("obs", "actions");
    let mut a = signbot_actor(1);
    a.observation_size = 700;
    invalid(
        export_signbot_actor(&a, &options),
        "reads 4 × 133 history + 133 proprio + 98 demo = 763",
    );
    let mut a = signbot_actor(1);
    a.merge_encoder = random_mlp(&[48, 16], Activation::Elu, 3);
    invalid(
        export_signbot_actor(&a, &options),
        "merge encoder layer 0 takes 48 inputs but receives 64",
    );
    let mut a = signbot_actor(1);
    a.mlp = random_mlp(&[231, 11], Activation::Elu, 3);
    invalid(
        export_signbot_actor(&a, &options),
        "MLP layer 0 takes 231 inputs but receives 247",
    );
    let mut a = signbot_actor(1);
    a.frame_encoder.clear();
    invalid(
        export_signbot_actor(&a, &options),
        "frame encoder has no layers",
    );
    let mut a = signbot_actor(1);
    a.history_frames = 0;
    invalid(export_signbot_actor(&a, &options), "export_mlp");
    invalid(
        export_signbot_actor(
            &signbot_actor(1),
            &options.clone().with_batch(BatchDim::None),
        ),
        "batch dimension",
    );
}
