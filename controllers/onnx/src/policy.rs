//! [`OnnxPolicy`]: an ONNX model run by tract behind [`signbot::control::Policy`].

use std::fmt;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;
use std::sync::Arc;

use prost::Message;
use signbot::control::observation::ObservationLayout;
use signbot::control::policy::{check_sizes, ActionConfig, Policy};
use signbot::control::ControlError;
use signbot::embodiment::EmbodimentSpec;
use tract_onnx::pb;
use tract_onnx::prelude::*;

use crate::error::chain;
use crate::{OnnxPolicyError, Side};

type Plan = Arc<TypedRunnableModel>;

/// Where the expected sizes come from, for the messages.
struct Expected {
    observation: usize,
    action: usize,
    observation_from: String,
    action_from: String,
}

impl Expected {
    fn plain(observation: usize, action: usize) -> Self {
        Self {
            observation,
            action,
            observation_from: "the expected observation".into(),
            action_from: "the expected action".into(),
        }
    }
}

/// A policy exported to ONNX (Isaac Lab, rsl_rl, OmniH2O, or this crate's
/// [`export_mlp`](crate::export_mlp)), run by tract on the CPU.
///
/// The model has one float32 input, `[N]` or `[1, N]` (a dynamic batch is fixed to 1), and
/// one float32 output of M values (`[M]` or `[1, M]`). It is loaded, checked against the
/// expected observation and action sizes, and optimized once; [`Policy::act`] then runs it
/// with no further checks than the sizes and the observation's finiteness.
///
/// # Non-finite values
/// [`act`](Policy::act) refuses an observation holding NaN or ±∞
/// ([`ControlError::NonFinite`], naming the index); the
/// [`ObservationBuilder`](signbot::control::observation::ObservationBuilder) refuses them
/// earlier. The action is returned as the network computes it: a non-finite action (diverging
/// weights) is not an error here, and the caller must check it —
/// [`PolicyLowerBody`](signbot::control::policy::PolicyLowerBody) does, and fails the tick
/// with [`ControlError::NonFinite`].
///
/// # Plugging an externally trained policy
/// With the observation layout as JSON and the action config as TOML (or either as the
/// other; both are serde types):
///
/// ```no_run
/// use signbot::control::observation::ObservationLayout;
/// use signbot::control::policy::{ActionConfig, PolicyLowerBody};
/// use signbot::embodiment::EmbodimentSpec;
/// use signbot_onnx::OnnxPolicy;
///
/// # fn main() -> Result<(), Box<dyn std::error::Error>> {
/// let spec = EmbodimentSpec::from_manifest_file("embodiments/h1/h1.toml")?;
/// let layout: ObservationLayout =
///     serde_json::from_str(&std::fs::read_to_string("policy/layout.json")?)?;
/// let actions: ActionConfig = toml::from_str(&std::fs::read_to_string("policy/actions.toml")?)?;
/// // Sizes from the layout and the action config; a mismatch names both and the layout.
/// let policy = OnnxPolicy::load_for("policy/actor.onnx", &spec, &layout, &actions)?;
/// let lower = PolicyLowerBody::new("onnx", Box::new(policy), &spec, &layout, &actions)?;
/// # let _ = lower;
/// # Ok(())
/// # }
/// ```
///
/// `OnnxPolicy::load(path, layout.resolve(spec.model())?.size(), actions.dofs.len())` does
/// the same with plain numbers. Write a layout file with
/// `serde_json::to_string_pretty(&ObservationLayout::for_embodiment(&spec)?)` (the embodiment's
/// layout, SignBot's for H1) and edit it to match the policy's training.
///
/// # Example
/// ```
/// use signbot::control::policy::Policy;
/// use signbot_onnx::{export_mlp, Activation, DenseLayer, OnnxPolicy};
///
/// // y = tanh(2x + 1) on one value, exported and loaded back.
/// let layer = DenseLayer { weight: vec![2.0], bias: vec![1.0], activation: Activation::Tanh };
/// let bytes = export_mlp(&[layer], "obs", "action")?;
/// let mut policy = OnnxPolicy::from_bytes(&bytes, 1, 1)?;
/// let mut action = [0.0f32];
/// policy.act(&[0.5], &mut action)?;
/// assert!((action[0] - 2.0f32.tanh()).abs() < 1e-6);
/// // Sizes that do not match are refused at load, naming both.
/// let err = OnnxPolicy::from_bytes(&bytes, 3, 1).unwrap_err().to_string();
/// assert!(err.contains("takes 1 values") && err.contains("has 3"), "{err}");
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub struct OnnxPolicy {
    state: TypedSimpleState,
    input_shape: Vec<usize>,
    observation_size: usize,
    action_size: usize,
    input_name: String,
    output_name: String,
    source: String,
}

impl fmt::Debug for OnnxPolicy {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("OnnxPolicy")
            .field("source", &self.source)
            .field("input", &(&self.input_name, &self.input_shape))
            .field("output", &(&self.output_name, self.action_size))
            .finish_non_exhaustive()
    }
}

impl OnnxPolicy {
    /// Loads an ONNX file for an observation of `expected_observation` values and an action of
    /// `expected_action` values.
    ///
    /// # Errors
    /// [`OnnxPolicyError::Read`] (missing or unreadable file), [`NotOnnx`], [`UnsupportedOp`],
    /// [`Interface`], [`SizeMismatch`] (naming both sizes and the side) and [`Model`]; each
    /// names the file.
    ///
    /// [`NotOnnx`]: OnnxPolicyError::NotOnnx
    /// [`UnsupportedOp`]: OnnxPolicyError::UnsupportedOp
    /// [`Interface`]: OnnxPolicyError::Interface
    /// [`SizeMismatch`]: OnnxPolicyError::SizeMismatch
    /// [`Model`]: OnnxPolicyError::Model
    pub fn load(
        path: impl AsRef<Path>,
        expected_observation: usize,
        expected_action: usize,
    ) -> Result<Self, OnnxPolicyError> {
        Self::load_expecting(
            path.as_ref(),
            Expected::plain(expected_observation, expected_action),
        )
    }

    /// Loads an ONNX file for an observation layout and an action config on an embodiment: the
    /// expected sizes are the resolved layout's size and the number of actions, and a size
    /// mismatch names the layout (or the action config) beside the model's size.
    ///
    /// # Errors
    /// As [`load`](Self::load), and [`OnnxPolicyError::Interface`] when the layout does not
    /// resolve on the embodiment.
    pub fn load_for(
        path: impl AsRef<Path>,
        spec: &EmbodimentSpec,
        layout: &ObservationLayout,
        actions: &ActionConfig,
    ) -> Result<Self, OnnxPolicyError> {
        let path = path.as_ref();
        let resolved = layout
            .resolve(spec.model())
            .map_err(|e| OnnxPolicyError::Interface {
                file: path.display().to_string(),
                detail: format!("the observation layout does not fit the embodiment: {e}"),
            })?;
        let expected = Expected {
            observation: resolved.size(),
            action: actions.dofs.len(),
            observation_from: format!("the observation layout '{}'", layout.name),
            action_from: format!("the action config ({} DoFs)", actions.dofs.len()),
        };
        Self::load_expecting(path, expected)
    }

    /// Loads an ONNX model from bytes (`<bytes>` in the messages). External tensor data cannot
    /// be resolved without a directory: use [`load`](Self::load) for such models.
    ///
    /// # Errors
    /// As [`load`](Self::load), less [`OnnxPolicyError::Read`].
    pub fn from_bytes(
        bytes: &[u8],
        expected_observation: usize,
        expected_action: usize,
    ) -> Result<Self, OnnxPolicyError> {
        Self::build(
            bytes,
            None,
            "<bytes>".into(),
            Expected::plain(expected_observation, expected_action),
        )
    }

    fn load_expecting(path: &Path, expected: Expected) -> Result<Self, OnnxPolicyError> {
        let file = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|e| OnnxPolicyError::Read {
            file: file.clone(),
            message: e.to_string(),
        })?;
        let dir = path.parent().and_then(Path::to_str).map(str::to_owned);
        Self::build(&bytes, dir.as_deref(), file, expected)
    }

    fn build(
        bytes: &[u8],
        dir: Option<&str>,
        file: String,
        expected: Expected,
    ) -> Result<Self, OnnxPolicyError> {
        let not_onnx = |message: String| OnnxPolicyError::NotOnnx {
            file: file.clone(),
            message,
        };
        let interface = |detail: String| OnnxPolicyError::Interface {
            file: file.clone(),
            detail,
        };
        let proto = pb::ModelProto::decode(bytes)
            .map_err(|e| not_onnx(format!("not a protobuf ModelProto ({e})")))?;
        let Some(graph) = proto.graph.as_ref() else {
            return Err(not_onnx("the ModelProto has no graph".into()));
        };
        if graph.node.is_empty() {
            return Err(not_onnx("the graph has no nodes".into()));
        }
        let framework = tract_onnx::onnx();
        // tract parses an operator it does not know into a placeholder that fails at analysis;
        // the first such node names the error then.
        let unsupported = graph
            .node
            .iter()
            .find(|n| !framework.op_register.0.contains_key(&n.op_type));

        // The interface, from the proto: one input that is not an initializer, one output.
        let initializers: Vec<&str> = graph.initializer.iter().map(|t| t.name.as_str()).collect();
        let inputs: Vec<&pb::ValueInfoProto> = graph
            .input
            .iter()
            .filter(|i| !initializers.contains(&i.name.as_str()))
            .collect();
        let [input] = inputs[..] else {
            return Err(interface(format!(
                "the model has {} inputs ({}); a policy takes one observation vector",
                inputs.len(),
                names(inputs.iter().copied())
            )));
        };
        let [output] = &graph.output[..] else {
            return Err(interface(format!(
                "the model has {} outputs ({}); a policy gives one action vector",
                graph.output.len(),
                names(graph.output.iter())
            )));
        };
        let defined = |name: &str| {
            name == input.name
                || initializers.contains(&name)
                || graph
                    .node
                    .iter()
                    .any(|n| n.output.iter().any(|o| o == name))
        };
        if !defined(&output.name) {
            return Err(not_onnx(format!(
                "no node writes the graph output '{}'",
                output.name
            )));
        }
        let (input_shape, n) = input_shape(input).map_err(interface)?;
        if n != expected.observation {
            return Err(OnnxPolicyError::SizeMismatch {
                file,
                side: Side::Input,
                name: input.name.clone(),
                model: n,
                expected: expected.observation,
                expected_from: expected.observation_from,
            });
        }

        // tract indexes maps with names from the file in places and may panic on a malformed
        // graph that passed the checks above: a panic there is a malformed model too.
        let prepared = catch_unwind(AssertUnwindSafe(|| {
            Self::prepare(
                &framework,
                &proto,
                dir,
                &input_shape,
                unsupported,
                output,
                &file,
            )
        }))
        .unwrap_or_else(|panic| {
            Err(not_onnx(format!(
                "tract panicked reading it: {}",
                panic_message(&panic)
            )))
        });
        let (state, m) = prepared?;
        if m != expected.action {
            return Err(OnnxPolicyError::SizeMismatch {
                file,
                side: Side::Output,
                name: output.name.clone(),
                model: m,
                expected: expected.action,
                expected_from: expected.action_from,
            });
        }
        Ok(Self {
            state,
            input_shape,
            observation_size: n,
            action_size: m,
            input_name: input.name.clone(),
            output_name: output.name.clone(),
            source: file,
        })
    }

    /// Parses, types and optimizes the graph for `input_shape`; returns the state to run it and
    /// the output size.
    fn prepare(
        framework: &tract_onnx::Onnx,
        proto: &pb::ModelProto,
        dir: Option<&str>,
        input_shape: &[usize],
        unsupported: Option<&pb::NodeProto>,
        output: &pb::ValueInfoProto,
        file: &str,
    ) -> Result<(TypedSimpleState, usize), OnnxPolicyError> {
        let interface = |detail: String| OnnxPolicyError::Interface {
            file: file.to_owned(),
            detail,
        };
        let model_error = |e: TractError| OnnxPolicyError::Model {
            file: file.to_owned(),
            message: chain(&e),
        };
        let parsed = framework.parse(proto, dir).map_err(model_error)?;
        if !parsed.unresolved_inputs.is_empty() {
            return Err(interface(format!(
                "the graph reads values nothing defines: {}",
                parsed.unresolved_inputs.join(", ")
            )));
        }
        let mut model = parsed.model;
        model
            .set_input_fact(0, f32::fact(input_shape).into())
            .map_err(model_error)?;
        let model = model.into_optimized().map_err(|e| match unsupported {
            Some(n) => OnnxPolicyError::UnsupportedOp {
                file: file.to_owned(),
                op: n.op_type.clone(),
                domain: n.domain.clone(),
                node: if n.name.is_empty() {
                    n.output.first().cloned().unwrap_or_default()
                } else {
                    n.name.clone()
                },
                message: chain(&e),
            },
            None => model_error(e),
        })?;
        let fact = model.output_fact(0).map_err(model_error)?;
        if fact.datum_type != f32::datum_type() {
            return Err(interface(format!(
                "the output '{}' is {:?}; a policy gives float32",
                output.name, fact.datum_type
            )));
        }
        let m = match fact.shape.as_concrete() {
            Some([m]) | Some([1, m]) => *m,
            concrete => {
                let shape = match concrete {
                    Some(c) => format!("{c:?}"),
                    None => format!("[{:?}]", fact.shape),
                };
                return Err(interface(format!(
                    "the output '{}' has the shape {shape} for a batch of 1; expected [M] or [1, M]",
                    output.name
                )));
            }
        };
        let plan: Plan = model.into_runnable().map_err(model_error)?;
        let state = plan.spawn().map_err(model_error)?;
        Ok((state, m))
    }

    /// The graph input's name (OmniH2O: `obs`).
    pub fn input_name(&self) -> &str {
        &self.input_name
    }

    /// The graph output's name (OmniH2O: `action`).
    pub fn output_name(&self) -> &str {
        &self.output_name
    }

    /// The input shape it runs with (`[1, N]` or `[N]`).
    pub fn input_shape(&self) -> &[usize] {
        &self.input_shape
    }

    /// The file it was loaded from, or `<bytes>`.
    pub fn source(&self) -> &str {
        &self.source
    }

    fn run(&mut self, observation: &[f32], action: &mut [f32]) -> Result<(), OnnxPolicyError> {
        let run_error = |message: String| OnnxPolicyError::Run {
            file: self.source.clone(),
            message,
        };
        let input =
            Tensor::from_shape(&self.input_shape, observation).map_err(|e| run_error(chain(&e)))?;
        let state = &mut self.state;
        let outputs = match catch_unwind(AssertUnwindSafe(|| state.run(tvec!(input.into_tvalue()))))
        {
            Ok(outputs) => outputs.map_err(|e| run_error(chain(&e)))?,
            Err(panic) => {
                // Drop what the interrupted run left; the next run starts clean.
                let _ = self.state.reset_turn();
                return Err(run_error(format!(
                    "tract panicked: {}",
                    panic_message(&panic)
                )));
            }
        };
        let Some(output) = outputs.first() else {
            return Err(run_error("the model gave no output".into()));
        };
        let values = output
            .try_as_plain_ram()
            .and_then(|v| v.as_slice::<f32>())
            .map_err(|e| run_error(chain(&e)))?;
        if values.len() != action.len() {
            return Err(run_error(format!(
                "the model gave {} values, {} expected",
                values.len(),
                action.len()
            )));
        }
        action.copy_from_slice(values);
        Ok(())
    }
}

impl Policy for OnnxPolicy {
    fn observation_size(&self) -> usize {
        self.observation_size
    }

    fn action_size(&self) -> usize {
        self.action_size
    }

    fn act(&mut self, observation: &[f32], action: &mut [f32]) -> Result<(), ControlError> {
        check_sizes(self, observation, action)?;
        if let Some(i) = observation.iter().position(|x| !x.is_finite()) {
            return Err(ControlError::NonFinite {
                what: format!("observation of the ONNX policy {}", self.source),
                detail: format!("value {i} is {}", observation[i]),
            });
        }
        self.run(observation, action).map_err(ControlError::from)
    }
}

/// The message of a caught panic.
fn panic_message(panic: &(dyn std::any::Any + Send)) -> String {
    panic
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| panic.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "(no message)".into())
}

fn names<'a>(infos: impl Iterator<Item = &'a pb::ValueInfoProto>) -> String {
    infos
        .map(|i| format!("'{}'", i.name))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The input's shape for a batch of 1 and its size, or why it is not a policy input.
fn input_shape(input: &pb::ValueInfoProto) -> Result<(Vec<usize>, usize), String> {
    use pb::tensor_shape_proto::dimension::Value;
    let name = &input.name;
    let Some(pb::TypeProto {
        value: Some(pb::type_proto::Value::TensorType(t)),
        ..
    }) = &input.r#type
    else {
        return Err(format!("the input '{name}' is not a tensor"));
    };
    if t.elem_type != pb::tensor_proto::DataType::Float as i32 {
        let ty = pb::tensor_proto::DataType::try_from(t.elem_type)
            .map(|d| format!("{d:?}"))
            .unwrap_or_else(|_| format!("type {}", t.elem_type));
        return Err(format!(
            "the input '{name}' is {ty}; a policy takes float32"
        ));
    }
    let Some(shape) = &t.shape else {
        return Err(format!(
            "the input '{name}' has no shape; expected [N] or [batch, N]"
        ));
    };
    let dims: Vec<Option<i64>> = shape
        .dim
        .iter()
        .map(|d| match d.value {
            Some(Value::DimValue(v)) => Some(v),
            _ => None,
        })
        .collect();
    let feature = |d: Option<i64>| match d {
        Some(n) if n > 0 => Ok(n as usize),
        Some(n) => Err(format!("the input '{name}' has a feature size of {n}")),
        None => Err(format!(
            "the input '{name}' has a dynamic feature size; a policy input has a fixed size N"
        )),
    };
    match dims[..] {
        [d] => {
            let n = feature(d)?;
            Ok((vec![n], n))
        }
        // A dynamic batch (a name, or nothing) is fixed to 1.
        [None | Some(1), d] => {
            let n = feature(d)?;
            Ok((vec![1, n], n))
        }
        [Some(b), _] => Err(format!(
            "the input '{name}' has a fixed batch of {b}; a policy runs one observation (batch 1 or dynamic)"
        )),
        _ => Err(format!(
            "the input '{name}' has rank {}; expected [N] or [batch, N]",
            dims.len()
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn assert_send<T: Send>() {}

    #[test]
    fn the_policy_is_send() {
        assert_send::<OnnxPolicy>();
    }
}
