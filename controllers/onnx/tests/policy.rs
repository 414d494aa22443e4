//! OnnxPolicy: models written by the exporter, loaded from files, checked against a plain
//! forward pass; the errors of the loader.

mod common;

use common::{assert_close, forward, random_mlp, random_vector, temp_dir};
use prost::Message;
use signbot::control::policy::Policy;
use signbot::control::ControlError;
use signbot_onnx::{
    export_mlp, export_mlp_with, Activation, BatchDim, ExportOptions, OnnxPolicy, OnnxPolicyError,
    Side,
};
use tract_onnx::pb;

fn write(dir: &std::path::Path, name: &str, bytes: &[u8]) -> std::path::PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    path
}

#[test]
fn signbot_sized_mlp_from_a_file_matches_the_plain_forward_pass() {
    let layers = random_mlp(&[247, 512, 256, 128, 11], Activation::Elu, 1);
    let dir = temp_dir("signbot_mlp");
    let path = write(
        &dir,
        "actor.onnx",
        &export_mlp(&layers, "obs", "actions").unwrap(),
    );
    let mut policy = OnnxPolicy::load(&path, 247, 11).unwrap();
    assert_eq!((policy.observation_size(), policy.action_size()), (247, 11));
    assert_eq!(policy.source(), path.display().to_string());
    let mut action = [0.0f32; 11];
    for seed in 0..5 {
        let obs = random_vector(247, 100 + seed);
        policy.act(&obs, &mut action).unwrap();
        assert_close(&action, &forward(&layers, &obs));
    }
    // Not a constant: two observations give two actions.
    let mut other = [0.0f32; 11];
    policy.act(&random_vector(247, 7), &mut other).unwrap();
    assert_ne!(action, other);
}

#[test]
fn omnih2o_style_obs_to_action_1x138_to_1x19() {
    let layers = random_mlp(&[138, 512, 256, 128, 19], Activation::Elu, 2);
    let dir = temp_dir("omnih2o");
    let path = write(
        &dir,
        "policy.onnx",
        &export_mlp(&layers, "obs", "action").unwrap(),
    );
    // The file's interface, as OmniH2O's play_hydra.py writes it.
    let proto = pb::ModelProto::decode(&*std::fs::read(&path).unwrap()).unwrap();
    let graph = proto.graph.unwrap();
    assert_eq!(graph.input.len(), 1);
    assert_eq!(
        (graph.input[0].name.as_str(), graph.output[0].name.as_str()),
        ("obs", "action")
    );
    let mut policy = OnnxPolicy::load(&path, 138, 19).unwrap();
    assert_eq!(policy.input_name(), "obs");
    assert_eq!(policy.output_name(), "action");
    assert_eq!(policy.input_shape(), &[1, 138]);
    let obs = random_vector(138, 3);
    let mut action = vec![0.0f32; 19];
    policy.act(&obs, &mut action).unwrap();
    assert_close(&action, &forward(&layers, &obs));
}

#[test]
fn dynamic_batch_is_fixed_to_one_and_rank_one_inputs_run() {
    // Every activation, in the middle of the network too.
    let mut layers = random_mlp(&[20, 32, 24, 16, 5], Activation::Relu, 4);
    layers[1].activation = Activation::Tanh;
    layers[2].activation = Activation::Identity;
    let obs = random_vector(20, 5);
    let want = forward(&layers, &obs);
    for (batch, shape) in [
        (BatchDim::Symbolic("batch".into()), vec![1, 20]),
        (BatchDim::None, vec![20]),
        (BatchDim::Fixed(1), vec![1, 20]),
    ] {
        let options = ExportOptions::new("x", "y").with_batch(batch.clone());
        let bytes = export_mlp_with(&layers, &options).unwrap();
        let mut policy = OnnxPolicy::from_bytes(&bytes, 20, 5).unwrap();
        assert_eq!(policy.input_shape(), &shape[..], "{batch:?}");
        let mut action = [0.0f32; 5];
        policy.act(&obs, &mut action).unwrap();
        assert_close(&action, &want);
    }
}

#[test]
fn size_mismatches_are_refused_at_load_naming_both_sizes_and_the_side() {
    let layers = random_mlp(&[138, 64, 19], Activation::Elu, 6);
    let dir = temp_dir("mismatch");
    let path = write(
        &dir,
        "policy.onnx",
        &export_mlp(&layers, "obs", "action").unwrap(),
    );
    let err = OnnxPolicy::load(&path, 2211, 19).unwrap_err();
    match &err {
        OnnxPolicyError::SizeMismatch {
            side,
            model,
            expected,
            name,
            ..
        } => assert_eq!(
            (*side, *model, *expected, name.as_str()),
            (Side::Input, 138, 2211, "obs")
        ),
        e => panic!("{e:?}"),
    }
    let msg = err.to_string();
    assert!(
        msg.contains("input 'obs' takes 138 values") && msg.contains("has 2211"),
        "{msg}"
    );
    assert!(msg.contains("policy.onnx"), "names the file: {msg}");

    let err = OnnxPolicy::load(&path, 138, 11).unwrap_err();
    match &err {
        OnnxPolicyError::SizeMismatch {
            side,
            model,
            expected,
            name,
            ..
        } => assert_eq!(
            (*side, *model, *expected, name.as_str()),
            (Side::Output, 19, 11, "action")
        ),
        e => panic!("{e:?}"),
    }
    let msg = err.to_string();
    assert!(
        msg.contains("output 'action' gives 19 values") && msg.contains("has 11"),
        "{msg}"
    );

    // At the trait boundary it is a ControlError naming the same.
    let control: ControlError = err.into();
    assert!(matches!(control, ControlError::InvalidConfig { .. }));
    assert!(control.to_string().contains("gives 19 values"), "{control}");
}

#[test]
fn load_for_names_the_observation_layout_in_a_mismatch() {
    let spec = signbot::embodiment::EmbodimentSpec::from_manifest_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../embodiments/h1/h1.toml"
    ))
    .unwrap();
    let layout = signbot::control::observation::ObservationLayout::for_embodiment(&spec).unwrap();
    let actions = signbot::control::policy::ActionConfig::for_embodiment(&spec).unwrap();
    let dir = temp_dir("load_for");
    let omni = write(
        &dir,
        "omni.onnx",
        &export_mlp(
            &random_mlp(&[138, 19], Activation::Identity, 8),
            "obs",
            "action",
        )
        .unwrap(),
    );
    let msg = OnnxPolicy::load_for(&omni, &spec, &layout, &actions)
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains(
            "the ONNX input 'obs' takes 138 values, the observation layout 'signbot_h1' has 2211"
        ),
        "{msg}"
    );
    let wrong_out = write(
        &dir,
        "out.onnx",
        &export_mlp(
            &random_mlp(&[2211, 19], Activation::Identity, 9),
            "obs",
            "action",
        )
        .unwrap(),
    );
    let msg = OnnxPolicy::load_for(&wrong_out, &spec, &layout, &actions)
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("gives 19 values, the action config (11 DoFs) has 11"),
        "{msg}"
    );
    let good = write(
        &dir,
        "good.onnx",
        &export_mlp(
            &random_mlp(&[2211, 11], Activation::Identity, 9),
            "obs",
            "action",
        )
        .unwrap(),
    );
    let policy = OnnxPolicy::load_for(&good, &spec, &layout, &actions).unwrap();
    assert_eq!(
        (policy.observation_size(), policy.action_size()),
        (2211, 11)
    );
}

#[test]
fn missing_non_onnx_and_truncated_files_are_clear_errors() {
    let dir = temp_dir("bad_files");
    let missing = dir.join("missing.onnx");
    let err = OnnxPolicy::load(&missing, 4, 2).unwrap_err();
    assert!(matches!(err, OnnxPolicyError::Read { .. }), "{err:?}");
    assert!(err.to_string().contains("missing.onnx"), "{err}");
    let err = OnnxPolicy::load(&dir, 4, 2).unwrap_err();
    assert!(
        matches!(err, OnnxPolicyError::Read { .. }),
        "a directory: {err:?}"
    );

    for (name, bytes) in [
        (
            "layout.json",
            &br#"{"name": "signbot_h1", "sections": []}"#[..],
        ),
        ("notes.txt", b"this is not a neural network\n"),
        ("empty.onnx", b""),
        ("zeros.bin", &[0u8; 64]),
    ] {
        let path = write(&dir, name, bytes);
        let err = OnnxPolicy::load(&path, 4, 2).unwrap_err();
        assert!(
            matches!(err, OnnxPolicyError::NotOnnx { .. }),
            "{name}: {err:?}"
        );
        let msg = err.to_string();
        assert!(
            msg.contains(name) && msg.contains("not an ONNX model"),
            "{msg}"
        );
    }

    let bytes = export_mlp(
        &random_mlp(&[4, 8, 2], Activation::Elu, 10),
        "obs",
        "action",
    )
    .unwrap();
    assert!(OnnxPolicy::from_bytes(&bytes, 4, 2).is_ok());
    for cut in [
        1,
        bytes.len() / 4,
        bytes.len() / 2,
        bytes.len() * 9 / 10,
        bytes.len() - 1,
    ] {
        let path = write(&dir, "truncated.onnx", &bytes[..cut]);
        let err = OnnxPolicy::load(&path, 4, 2).unwrap_err();
        assert!(
            matches!(err, OnnxPolicyError::NotOnnx { .. }),
            "cut at {cut} of {}: {err:?}",
            bytes.len()
        );
        assert!(err.to_string().contains("truncated.onnx"), "{err}");
    }
}

/// The model the exporter writes, decoded for editing.
fn proto(layers: &[usize]) -> pb::ModelProto {
    let bytes = export_mlp(&random_mlp(layers, Activation::Elu, 11), "obs", "action").unwrap();
    pb::ModelProto::decode(&*bytes).unwrap()
}

#[test]
fn an_unsupported_operator_is_named_with_tracts_message() {
    let mut model = proto(&[4, 8, 2]);
    let graph = model.graph.as_mut().unwrap();
    let node = graph.node.iter_mut().find(|n| n.op_type == "Elu").unwrap();
    node.op_type = "FancyActivation".into();
    node.domain = "com.example".into();
    let name = node.name.clone();
    let dir = temp_dir("unsupported");
    let path = write(&dir, "fancy.onnx", &model.encode_to_vec());
    let err = OnnxPolicy::load(&path, 4, 2).unwrap_err();
    match &err {
        OnnxPolicyError::UnsupportedOp {
            op,
            domain,
            node,
            message,
            ..
        } => {
            assert_eq!(
                (op.as_str(), domain.as_str(), node.as_str()),
                ("FancyActivation", "com.example", name.as_str())
            );
            assert!(!message.is_empty());
        }
        e => panic!("{e:?}"),
    }
    let msg = err.to_string();
    assert!(
        msg.contains("fancy.onnx") && msg.contains("FancyActivation"),
        "{msg}"
    );
}

#[test]
fn interfaces_that_are_not_one_vector_in_one_vector_out_are_refused() {
    let expect_interface = |model: &pb::ModelProto, what: &str, needle: &str| {
        let err = OnnxPolicy::from_bytes(&model.encode_to_vec(), 4, 2).unwrap_err();
        assert!(
            matches!(err, OnnxPolicyError::Interface { .. }),
            "{what}: {err:?}"
        );
        assert!(err.to_string().contains(needle), "{what}: {err}");
    };
    let mut two_inputs = proto(&[4, 8, 2]);
    let g = two_inputs.graph.as_mut().unwrap();
    let mut extra = g.input[0].clone();
    extra.name = "hidden_state".into();
    g.input.push(extra);
    expect_interface(
        &two_inputs,
        "two inputs",
        "2 inputs ('obs', 'hidden_state')",
    );

    let mut two_outputs = proto(&[4, 8, 2]);
    let g = two_outputs.graph.as_mut().unwrap();
    let mut extra = g.output[0].clone();
    extra.name = "value".into();
    g.output.push(extra);
    expect_interface(&two_outputs, "two outputs", "2 outputs");

    let mut int_input = proto(&[4, 8, 2]);
    if let Some(pb::type_proto::Value::TensorType(t)) = &mut int_input.graph.as_mut().unwrap().input
        [0]
    .r#type
    .as_mut()
    .unwrap()
    .value
    {
        t.elem_type = pb::tensor_proto::DataType::Int64 as i32;
    }
    expect_interface(&int_input, "int64 input", "Int64");

    let mut no_shape = proto(&[4, 8, 2]);
    if let Some(pb::type_proto::Value::TensorType(t)) = &mut no_shape.graph.as_mut().unwrap().input
        [0]
    .r#type
    .as_mut()
    .unwrap()
    .value
    {
        t.shape = None;
    }
    expect_interface(&no_shape, "no input shape", "has no shape");

    let mut dynamic_feature = proto(&[4, 8, 2]);
    if let Some(pb::type_proto::Value::TensorType(t)) =
        &mut dynamic_feature.graph.as_mut().unwrap().input[0]
            .r#type
            .as_mut()
            .unwrap()
            .value
    {
        t.shape.as_mut().unwrap().dim[1].value = Some(
            pb::tensor_shape_proto::dimension::Value::DimParam("features".into()),
        );
    }
    expect_interface(
        &dynamic_feature,
        "dynamic feature size",
        "dynamic feature size",
    );

    // An output of shape [1, 2, 3] (a Reshape after the last layer).
    let mut rank3 = proto(&[4, 8, 6]);
    let g = rank3.graph.as_mut().unwrap();
    g.node.last_mut().unwrap().output[0] = "flat".into();
    g.initializer.push(pb::TensorProto {
        dims: vec![3],
        data_type: pb::tensor_proto::DataType::Int64 as i32,
        name: "shape3".into(),
        int64_data: vec![1, 2, 3],
        ..Default::default()
    });
    g.node.push(pb::NodeProto {
        input: vec!["flat".into(), "shape3".into()],
        output: vec!["action".into()],
        name: "reshape3".into(),
        op_type: "Reshape".into(),
        ..Default::default()
    });
    let err = OnnxPolicy::from_bytes(&rank3.encode_to_vec(), 4, 6).unwrap_err();
    assert!(matches!(err, OnnxPolicyError::Interface { .. }), "{err:?}");
    assert!(err.to_string().contains("[1, 2, 3]"), "{err}");

    // A graph output that nothing writes.
    let mut dangling = proto(&[4, 8, 2]);
    dangling.graph.as_mut().unwrap().output[0].name = "nobody_writes_this".into();
    let err = OnnxPolicy::from_bytes(&dangling.encode_to_vec(), 4, 2).unwrap_err();
    assert!(matches!(err, OnnxPolicyError::NotOnnx { .. }), "{err:?}");
    assert!(err.to_string().contains("nobody_writes_this"), "{err}");

    let batch4 = export_mlp_with(
        &random_mlp(&[4, 2], Activation::Identity, 12),
        &ExportOptions::new("obs", "action").with_batch(BatchDim::Fixed(4)),
    )
    .unwrap();
    let err = OnnxPolicy::from_bytes(&batch4, 4, 2).unwrap_err();
    assert!(err.to_string().contains("fixed batch of 4"), "{err}");
}

#[test]
fn act_checks_sizes_and_refuses_a_non_finite_observation() {
    let layers = random_mlp(&[6, 8, 3], Activation::Elu, 13);
    let mut policy =
        OnnxPolicy::from_bytes(&export_mlp(&layers, "obs", "action").unwrap(), 6, 3).unwrap();
    let mut action = [0.0f32; 3];
    let err = policy.act(&[0.0; 5], &mut action).unwrap_err();
    assert!(matches!(err, ControlError::InvalidConfig { .. }), "{err:?}");
    let err = policy.act(&[0.0; 6], &mut [0.0; 4]).unwrap_err();
    assert!(err.to_string().contains("action 4 values"), "{err}");
    for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        let mut obs = [0.1f32; 6];
        obs[4] = bad;
        let err = policy.act(&obs, &mut action).unwrap_err();
        assert!(matches!(err, ControlError::NonFinite { .. }), "{err:?}");
        assert!(err.to_string().contains("value 4"), "{err}");
    }
    // And the policy still works after the refusals.
    let obs = random_vector(6, 14);
    policy.act(&obs, &mut action).unwrap();
    assert_close(&action, &forward(&layers, &obs));
}

#[test]
fn a_non_finite_action_from_finite_values_is_passed_to_the_caller() {
    // 3e38 + 3e38 overflows f32: the network itself gives +inf, which act returns as is.
    let layer = signbot_onnx::DenseLayer {
        weight: vec![3e38, 3e38, 1.0, 1.0],
        bias: vec![0.0, 0.0],
        activation: Activation::Identity,
    };
    let mut policy =
        OnnxPolicy::from_bytes(&export_mlp(&[layer], "obs", "action").unwrap(), 2, 2).unwrap();
    let mut action = [0.0f32; 2];
    policy.act(&[1.0, 1.0], &mut action).unwrap();
    assert_eq!(action, [f32::INFINITY, 2.0]);
}

#[test]
fn corrupted_models_give_errors_not_panics() {
    use rand::{Rng, SeedableRng};
    let layers = random_mlp(&[6, 8, 3], Activation::Elu, 15);
    let bytes = export_mlp(&layers, "obs", "action").unwrap();
    let mut rng = rand::rngs::SmallRng::seed_from_u64(16);
    let (mut ok, mut refused) = (0, 0);
    for _ in 0..300 {
        let mut b = bytes.clone();
        for _ in 0..rng.random_range(1..4) {
            let i = rng.random_range(0..b.len());
            b[i] = rng.random();
        }
        match OnnxPolicy::from_bytes(&b, 6, 3) {
            Ok(mut p) => {
                // A flipped weight still loads; it must run too.
                let mut a = [0.0f32; 3];
                let _ = p.act(&[0.5; 6], &mut a);
                ok += 1;
            }
            Err(_) => refused += 1,
        }
    }
    assert!(ok > 0 && refused > 0, "{ok} loaded, {refused} refused");
}
