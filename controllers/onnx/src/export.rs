//! An ONNX writer for the actors this project trains: plain MLPs (as rsl_rl's and OmniH2O's
//! `torch.onnx.export` of the actor writes them) and SignBot's actor with its per-frame history
//! encoder.
//!
//! The models are ONNX IR 7, opset 13 (the default `ai.onnx` domain only): a linear layer on a
//! `[batch, n]` input is one `Gemm` (`transB = 1`, as PyTorch exports `nn.Linear`), on an `[n]`
//! input a `MatMul` by the transposed weight and an `Add`; activations are `Elu` (α = 1),
//! `Relu` and `Tanh` nodes. Weights are float32 initializers (`raw_data`, little-endian).
//!
//! The files pass `onnx.checker.check_model(full_check=True)` (onnx 1.23.2) and onnxruntime
//! 1.32.0 computes the same actions as tract within 1e-7, symbolic batches included (checked by
//! hand when this was written; the tests check tract against a plain Rust forward pass).

use prost::Message;
use tract_onnx::pb;

use crate::OnnxPolicyError;

/// The ONNX opset the exporters write.
pub const OPSET: i64 = 13;
/// The ONNX IR version the exporters write (the one that goes with opset 13).
pub const IR_VERSION: i64 = 7;

/// The activation after a dense layer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Activation {
    /// ELU with α = 1 (rsl_rl's and SignBot's default): x if x > 0, else eˣ − 1.
    Elu,
    /// max(x, 0).
    Relu,
    /// tanh(x).
    Tanh,
    /// None (the output layer of a policy).
    Identity,
}

/// One dense (linear) layer: y = act(W·x + b).
#[derive(Debug, Clone, PartialEq)]
pub struct DenseLayer {
    /// W, `outputs × inputs`, row-major (PyTorch's `nn.Linear.weight` flattened as it is).
    pub weight: Vec<f32>,
    /// b, one per output.
    pub bias: Vec<f32>,
    /// The activation after it.
    pub activation: Activation,
}

impl DenseLayer {
    /// Number of outputs (the bias' length).
    pub fn outputs(&self) -> usize {
        self.bias.len()
    }

    /// Number of inputs (`weight.len() / outputs`; 0 when there are no outputs).
    pub fn inputs(&self) -> usize {
        self.weight.len().checked_div(self.bias.len()).unwrap_or(0)
    }
}

/// The batch dimension the exported input and output have.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum BatchDim {
    /// `[b, n]` with a fixed b (OmniH2O's export: `[1, 138]`).
    Fixed(usize),
    /// `[name, n]` with a symbolic batch (what `torch.onnx.export(..., dynamic_axes=...)`
    /// writes).
    Symbolic(String),
    /// No batch dimension: `[n]` in, `[m]` out (plain MLPs only).
    None,
}

/// Names and batch dimension of an exported model.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ExportOptions {
    /// The graph input's name (OmniH2O: `obs`).
    pub input_name: String,
    /// The graph output's name (OmniH2O: `action`, Isaac Lab: `actions`).
    pub output_name: String,
    /// The batch dimension.
    pub batch: BatchDim,
    /// The graph's name.
    pub graph_name: String,
}

impl ExportOptions {
    /// The given names, batch `[1, n]`, graph name `actor`.
    pub fn new(input_name: &str, output_name: &str) -> Self {
        Self {
            input_name: input_name.to_owned(),
            output_name: output_name.to_owned(),
            batch: BatchDim::Fixed(1),
            graph_name: "actor".into(),
        }
    }

    /// The same with another batch dimension.
    pub fn with_batch(mut self, batch: BatchDim) -> Self {
        self.batch = batch;
        self
    }
}

/// Writes an MLP as an ONNX model with input `[1, n]` and output `[1, m]` (OmniH2O's export).
///
/// See [`export_mlp_with`] for other batch dimensions; the errors are the same.
pub fn export_mlp(
    layers: &[DenseLayer],
    input_name: &str,
    output_name: &str,
) -> Result<Vec<u8>, OnnxPolicyError> {
    export_mlp_with(layers, &ExportOptions::new(input_name, output_name))
}

/// Writes an MLP as an ONNX model.
///
/// # Errors
/// [`OnnxPolicyError::InvalidNetwork`] when there are no layers, a layer has no outputs or a
/// weight of a length that is not a multiple of its outputs, consecutive layers do not chain,
/// a weight or bias is non-finite, the names are empty or equal, or the batch is `Fixed(0)`.
pub fn export_mlp_with(
    layers: &[DenseLayer],
    options: &ExportOptions,
) -> Result<Vec<u8>, OnnxPolicyError> {
    check_options(options)?;
    let inputs = check_chain("MLP", layers, None)?;
    let outputs = layers[layers.len() - 1].outputs();
    let mut g = GraphBuilder::default();
    let rank2 = !matches!(options.batch, BatchDim::None);
    let out = g.dense_stack("actor", layers, &options.input_name, rank2);
    g.rename_last_output(&out, &options.output_name);
    Ok(g.finish(options, inputs, outputs))
}

/// SignBot's actor (paper §IV-B; SignBot's `actor_critic_mimic.py`): a frame encoder shared by
/// the `history_frames` previous proprioception frames at the start of the observation, a merge
/// encoder on their concatenated codes, and the MLP on `[code, proprioception, demo]`, the two
/// blocks that follow the history in the observation. The rest of the observation (privileged
/// slots, zeroed history) is not read.
///
/// SignBot: frames 4, proprio 133, demo 98, observation 2211; frame encoder 133 → 128 → 16,
/// merge encoder 64 → 16, MLP 247 → 512 → 256 → 128 → 11, ELU everywhere but the last layer.
#[derive(Debug, Clone, PartialEq)]
pub struct SignbotActor {
    /// Applied to each history frame (`proprio` inputs each).
    pub frame_encoder: Vec<DenseLayer>,
    /// Applied to the frame codes, concatenated oldest first (`frames × code` inputs).
    pub merge_encoder: Vec<DenseLayer>,
    /// Applied to `[merged code, proprioception, demo]`.
    pub mlp: Vec<DenseLayer>,
    /// Number of history frames at the start of the observation.
    pub history_frames: usize,
    /// Size of one proprioception frame.
    pub proprio: usize,
    /// Size of the demo block after the current proprioception frame.
    pub demo: usize,
    /// Size of the whole observation the model takes.
    pub observation_size: usize,
}

/// Writes [`SignbotActor`] as an ONNX model: `Slice` of the history, `Reshape` to one row per
/// frame, the frame encoder, `Reshape` to one row per observation, the merge encoder, `Concat`
/// with the `Slice` of `[proprio, demo]`, the MLP.
///
/// # Errors
/// [`OnnxPolicyError::InvalidNetwork`] as [`export_mlp_with`], naming the sub-network, and
/// when the sizes do not chain (frame encoder input ≠ proprio, merge input ≠ frames × code,
/// MLP input ≠ merged code + proprio + demo, observation shorter than
/// frames × proprio + proprio + demo), or for [`BatchDim::None`] (a batch dimension is needed).
pub fn export_signbot_actor(
    actor: &SignbotActor,
    options: &ExportOptions,
) -> Result<Vec<u8>, OnnxPolicyError> {
    check_options(options)?;
    let invalid = |detail: String| Err(OnnxPolicyError::InvalidNetwork { detail });
    if options.batch == BatchDim::None {
        return invalid(
            "the SignBot actor is exported with a batch dimension ([b, n]); BatchDim::None is for plain MLPs".into(),
        );
    }
    let SignbotActor {
        history_frames: frames,
        proprio,
        demo,
        observation_size,
        ..
    } = *actor;
    if frames == 0 || proprio == 0 {
        return invalid(format!(
            "history frames {frames} and proprio {proprio} must both be > 0 (without a history use export_mlp)"
        ));
    }
    let history = frames * proprio;
    let read = history + proprio + demo;
    if observation_size < read {
        return invalid(format!(
            "the observation has {observation_size} values; the actor reads {frames} × {proprio} history + {proprio} proprio + {demo} demo = {read}"
        ));
    }
    check_chain("frame encoder", &actor.frame_encoder, Some(proprio))?;
    let code = actor.frame_encoder[actor.frame_encoder.len() - 1].outputs();
    check_chain("merge encoder", &actor.merge_encoder, Some(frames * code))?;
    let merged = actor.merge_encoder[actor.merge_encoder.len() - 1].outputs();
    check_chain("MLP", &actor.mlp, Some(merged + proprio + demo))?;
    let outputs = actor.mlp[actor.mlp.len() - 1].outputs();

    let mut g = GraphBuilder::default();
    let x = options.input_name.as_str();
    let hist = g.slice("history", x, 0, history);
    let rows = g.reshape("history_frames", &hist, &[-1, proprio as i64]);
    let codes = g.dense_stack("encoder_frame", &actor.frame_encoder, &rows, true);
    let concat = g.reshape("history_codes", &codes, &[-1, (frames * code) as i64]);
    let z = g.dense_stack("encoder_merge", &actor.merge_encoder, &concat, true);
    let rest = g.slice("proprio_demo", x, history, read);
    let joined = g.node(
        "Concat",
        "actor_input",
        &[&z, &rest],
        vec![int_attr("axis", 1)],
    );
    let out = g.dense_stack("actor", &actor.mlp, &joined, true);
    g.rename_last_output(&out, &options.output_name);
    Ok(g.finish(options, observation_size, outputs))
}

fn check_options(o: &ExportOptions) -> Result<(), OnnxPolicyError> {
    let invalid = |detail: String| Err(OnnxPolicyError::InvalidNetwork { detail });
    if o.input_name.is_empty() || o.output_name.is_empty() || o.input_name == o.output_name {
        return invalid(format!(
            "input name '{}' and output name '{}' must be non-empty and distinct",
            o.input_name, o.output_name
        ));
    }
    match &o.batch {
        BatchDim::Fixed(0) => invalid("a fixed batch of 0".into()),
        BatchDim::Symbolic(s) if s.is_empty() => invalid("an empty symbolic batch name".into()),
        _ => Ok(()),
    }
}

/// Checks a layer stack; returns its input size.
fn check_chain(
    what: &str,
    layers: &[DenseLayer],
    input: Option<usize>,
) -> Result<usize, OnnxPolicyError> {
    let invalid = |detail: String| Err(OnnxPolicyError::InvalidNetwork { detail });
    if layers.is_empty() {
        return invalid(format!("the {what} has no layers"));
    }
    let mut expected = input;
    for (i, l) in layers.iter().enumerate() {
        let (n, m) = (l.inputs(), l.outputs());
        if m == 0 || n == 0 || l.weight.len() != n * m {
            return invalid(format!(
                "{what} layer {i}: a weight of {} values and a bias of {m} (the weight must be outputs × inputs, both > 0)",
                l.weight.len()
            ));
        }
        if let Some(e) = expected {
            if n != e {
                return invalid(format!(
                    "{what} layer {i} takes {n} inputs but receives {e}"
                ));
            }
        }
        if let Some(j) = l.weight.iter().chain(&l.bias).position(|x| !x.is_finite()) {
            return invalid(format!("{what} layer {i}: parameter {j} is non-finite"));
        }
        expected = Some(m);
    }
    Ok(layers[0].inputs())
}

fn int_attr(name: &str, i: i64) -> pb::AttributeProto {
    pb::AttributeProto {
        name: name.into(),
        r#type: pb::attribute_proto::AttributeType::Int as i32,
        i,
        ..Default::default()
    }
}

fn float_attr(name: &str, f: f32) -> pb::AttributeProto {
    pb::AttributeProto {
        name: name.into(),
        r#type: pb::attribute_proto::AttributeType::Float as i32,
        f,
        ..Default::default()
    }
}

fn tensor_info(name: &str, batch: &BatchDim, n: usize) -> pb::ValueInfoProto {
    use pb::tensor_shape_proto::{dimension::Value, Dimension};
    let dim = |v: Value| Dimension {
        value: Some(v),
        ..Default::default()
    };
    let mut dims = Vec::with_capacity(2);
    match batch {
        BatchDim::Fixed(b) => dims.push(dim(Value::DimValue(*b as i64))),
        BatchDim::Symbolic(s) => dims.push(dim(Value::DimParam(s.clone()))),
        BatchDim::None => {}
    }
    dims.push(dim(Value::DimValue(n as i64)));
    pb::ValueInfoProto {
        name: name.into(),
        r#type: Some(pb::TypeProto {
            value: Some(pb::type_proto::Value::TensorType(pb::type_proto::Tensor {
                elem_type: pb::tensor_proto::DataType::Float as i32,
                shape: Some(pb::TensorShapeProto { dim: dims }),
            })),
            ..Default::default()
        }),
        ..Default::default()
    }
}

#[derive(Default)]
struct GraphBuilder {
    nodes: Vec<pb::NodeProto>,
    initializers: Vec<pb::TensorProto>,
}

impl GraphBuilder {
    /// Adds a node with one output named after it; returns the output's name.
    fn node(
        &mut self,
        op: &str,
        name: &str,
        inputs: &[&str],
        attribute: Vec<pb::AttributeProto>,
    ) -> String {
        let output = format!("{name}_out");
        self.nodes.push(pb::NodeProto {
            input: inputs.iter().map(|s| s.to_string()).collect(),
            output: vec![output.clone()],
            name: name.into(),
            op_type: op.into(),
            attribute,
            ..Default::default()
        });
        output
    }

    fn float_init(&mut self, name: &str, dims: &[usize], data: &[f32]) -> String {
        self.initializers.push(pb::TensorProto {
            dims: dims.iter().map(|&d| d as i64).collect(),
            data_type: pb::tensor_proto::DataType::Float as i32,
            name: name.into(),
            raw_data: data.iter().flat_map(|x| x.to_le_bytes()).collect(),
            ..Default::default()
        });
        name.into()
    }

    fn int_init(&mut self, name: &str, data: &[i64]) -> String {
        self.initializers.push(pb::TensorProto {
            dims: vec![data.len() as i64],
            data_type: pb::tensor_proto::DataType::Int64 as i32,
            name: name.into(),
            raw_data: data.iter().flat_map(|x| x.to_le_bytes()).collect(),
            ..Default::default()
        });
        name.into()
    }

    /// `x[..., start..end]` (on the last axis).
    fn slice(&mut self, name: &str, x: &str, start: usize, end: usize) -> String {
        let s = self.int_init(&format!("{name}.starts"), &[start as i64]);
        let e = self.int_init(&format!("{name}.ends"), &[end as i64]);
        let a = self.int_init(&format!("{name}.axes"), &[-1]);
        self.node("Slice", name, &[x, &s, &e, &a], vec![])
    }

    fn reshape(&mut self, name: &str, x: &str, shape: &[i64]) -> String {
        let s = self.int_init(&format!("{name}.shape"), shape);
        self.node("Reshape", name, &[x, &s], vec![])
    }

    /// The layers on `x` (`[b, n]` when `rank2`, else `[n]`); returns the last output's name.
    fn dense_stack(&mut self, prefix: &str, layers: &[DenseLayer], x: &str, rank2: bool) -> String {
        let mut x = x.to_owned();
        for (i, l) in layers.iter().enumerate() {
            let (n, m) = (l.inputs(), l.outputs());
            let p = format!("{prefix}.{i}");
            let b = self.float_init(&format!("{p}.bias"), &[m], &l.bias);
            x = if rank2 {
                let w = self.float_init(&format!("{p}.weight"), &[m, n], &l.weight);
                self.node(
                    "Gemm",
                    &format!("{p}.gemm"),
                    &[&x, &w, &b],
                    vec![int_attr("transB", 1)],
                )
            } else {
                let mut wt = vec![0.0; n * m];
                for r in 0..m {
                    for c in 0..n {
                        wt[c * m + r] = l.weight[r * n + c];
                    }
                }
                let w = self.float_init(&format!("{p}.weight_t"), &[n, m], &wt);
                let y = self.node("MatMul", &format!("{p}.matmul"), &[&x, &w], vec![]);
                self.node("Add", &format!("{p}.add"), &[&y, &b], vec![])
            };
            x = match l.activation {
                Activation::Elu => self.node(
                    "Elu",
                    &format!("{p}.elu"),
                    &[&x],
                    vec![float_attr("alpha", 1.0)],
                ),
                Activation::Relu => self.node("Relu", &format!("{p}.relu"), &[&x], vec![]),
                Activation::Tanh => self.node("Tanh", &format!("{p}.tanh"), &[&x], vec![]),
                Activation::Identity => x,
            };
        }
        x
    }

    /// Renames the output `from` of the last node to `to` (the graph's output).
    fn rename_last_output(&mut self, from: &str, to: &str) {
        if let Some(o) = self
            .nodes
            .last_mut()
            .and_then(|n| n.output.iter_mut().find(|o| *o == from))
        {
            *o = to.to_owned();
        }
    }

    fn finish(self, o: &ExportOptions, inputs: usize, outputs: usize) -> Vec<u8> {
        let model = pb::ModelProto {
            ir_version: IR_VERSION,
            opset_import: vec![pb::OperatorSetIdProto {
                domain: String::new(),
                version: OPSET,
            }],
            producer_name: "signbot-onnx".into(),
            producer_version: env!("CARGO_PKG_VERSION").into(),
            graph: Some(pb::GraphProto {
                node: self.nodes,
                name: o.graph_name.clone(),
                initializer: self.initializers,
                input: vec![tensor_info(&o.input_name, &o.batch, inputs)],
                output: vec![tensor_info(&o.output_name, &o.batch, outputs)],
                ..Default::default()
            }),
            ..Default::default()
        };
        model.encode_to_vec()
    }
}
