//! The exported policy: the actor's mean network as plain f32 layers, saved as one self-describing
//! safetensors file and run by [`PpoPolicy`] with a plain loop forward pass (no candle, no autodiff
//! at run time; ~0.4 M multiply-adds for SignBot's actor).
//!
//! # File format (`policy.safetensors`)
//! A safetensors file of f32 tensors `frame_encoder.{i}.weight|bias`, `history_merge.weight|bias`
//! (only with history frames) and `mlp.{i}.weight|bias` (weights out × in, row-major, as
//! PyTorch's `nn.Linear`), and metadata `format = signbot-ppo-policy`, `version = 1` and
//! `network` = the JSON of [`PolicySpec`] (sizes, the actor's input slices and each layer's
//! activation).

use std::collections::HashMap;
use std::path::Path;

use serde::{Deserialize, Serialize};
use signbot::control::policy::{check_sizes, Policy};
use signbot::control::ControlError;

use crate::config::ActorInput;
use crate::io::{read_safetensors, take_tensor, write_safetensors, NamedTensor};
use crate::PpoError;

const FORMAT: &str = "signbot-ppo-policy";
const VERSION: &str = "1";

/// A layer's activation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Activation {
    /// ELU with α = 1: x for x > 0, eˣ − 1 otherwise.
    Elu,
    /// None (the output layer).
    Identity,
}

/// One fully connected layer: y = act(W x + b).
#[derive(Debug, Clone, PartialEq)]
pub struct Layer {
    /// Input size.
    pub inputs: usize,
    /// Output size.
    pub outputs: usize,
    /// W, `outputs × inputs`, row-major (as PyTorch's `nn.Linear.weight`; ONNX `Gemm` with
    /// `transB = 1`).
    pub weight: Vec<f32>,
    /// b, `outputs` values.
    pub bias: Vec<f32>,
    /// Applied after the affine map.
    pub activation: Activation,
}

impl Layer {
    fn forward(&self, x: &[f32], y: &mut Vec<f32>) {
        y.clear();
        for (row, b) in self.weight.chunks_exact(self.inputs).zip(&self.bias) {
            let mut s = *b;
            for (w, v) in row.iter().zip(x) {
                s += w * v;
            }
            y.push(match self.activation {
                Activation::Elu if s <= 0.0 => s.exp_m1(),
                _ => s,
            });
        }
    }
}

/// The actor's mean network. The forward pass on an observation `o`:
/// with `H = actor_input.history_frames > 0`, frame `k` (oldest first) is
/// `o[offset + k·P .. offset + (k+1)·P]` (`P = proprio`); each frame goes through
/// `frame_encoder` (shared), the H outputs are concatenated (frame order) and go through
/// `history_merge` giving `z`; the MLP input is `[z, o[offset + H·P .. offset + (H+1)·P + demo]]`.
/// With `H = 0` the MLP input is `o[offset .. offset + P + demo]`. The action mean is `mlp(input)`.
#[derive(Debug, Clone, PartialEq)]
pub struct PolicyWeights {
    /// The observation size the policy takes (the trainer's full observation).
    pub observation_size: usize,
    /// Actions it gives.
    pub action_size: usize,
    /// Where its inputs are in the observation.
    pub actor_input: ActorInput,
    /// Per-frame history encoder (empty without history).
    pub frame_encoder: Vec<Layer>,
    /// The layer merging the concatenated frame features.
    pub history_merge: Option<Layer>,
    /// The actor MLP (last layer: identity).
    pub mlp: Vec<Layer>,
}

/// One layer's description in the policy file's metadata.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct LayerSpec {
    /// Tensor name prefix (`mlp.0`, …).
    pub name: String,
    /// Input size.
    pub inputs: usize,
    /// Output size.
    pub outputs: usize,
    /// Activation.
    pub activation: Activation,
}

/// The network description stored in the policy file (metadata key `network`).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct PolicySpec {
    /// Observation size.
    pub observation_size: usize,
    /// Action size.
    pub action_size: usize,
    /// The actor's input slices.
    pub actor_input: ActorInput,
    /// Per-frame encoder layers.
    pub frame_encoder: Vec<LayerSpec>,
    /// Merge layer.
    pub history_merge: Option<LayerSpec>,
    /// Actor MLP layers.
    pub mlp: Vec<LayerSpec>,
}

impl PolicyWeights {
    fn named(&self) -> Vec<(String, &Layer)> {
        let mut v: Vec<(String, &Layer)> = Vec::new();
        for (i, l) in self.frame_encoder.iter().enumerate() {
            v.push((format!("frame_encoder.{i}"), l));
        }
        if let Some(l) = &self.history_merge {
            v.push(("history_merge".into(), l));
        }
        for (i, l) in self.mlp.iter().enumerate() {
            v.push((format!("mlp.{i}"), l));
        }
        v
    }

    /// The metadata description.
    pub fn spec(&self) -> PolicySpec {
        let spec = |(name, l): &(String, &Layer)| LayerSpec {
            name: name.clone(),
            inputs: l.inputs,
            outputs: l.outputs,
            activation: l.activation,
        };
        let named = self.named();
        let nf = self.frame_encoder.len();
        let nm = usize::from(self.history_merge.is_some());
        PolicySpec {
            observation_size: self.observation_size,
            action_size: self.action_size,
            actor_input: self.actor_input,
            frame_encoder: named[..nf].iter().map(spec).collect(),
            history_merge: named[nf..nf + nm].first().map(spec),
            mlp: named[nf + nm..].iter().map(spec).collect(),
        }
    }

    /// Checks that the layers chain (sizes, slices, activations' array lengths).
    fn check(&self) -> Result<(), String> {
        let a = self.actor_input;
        if a.end() > self.observation_size {
            return Err(format!(
                "the actor reads up to value {} of a {}-value observation",
                a.end(),
                self.observation_size
            ));
        }
        for (name, l) in self.named() {
            if l.weight.len() != l.inputs * l.outputs || l.bias.len() != l.outputs {
                return Err(format!(
                    "layer {name}: weight/bias sizes do not match {}×{}",
                    l.outputs, l.inputs
                ));
            }
        }
        let mut features = 0;
        if a.history_frames > 0 {
            let merge = self
                .history_merge
                .as_ref()
                .ok_or("history frames but no history_merge layer")?;
            let mut n = a.proprio;
            for (i, l) in self.frame_encoder.iter().enumerate() {
                if l.inputs != n {
                    return Err(format!(
                        "frame_encoder.{i} takes {} values, gets {n}",
                        l.inputs
                    ));
                }
                n = l.outputs;
            }
            if self.frame_encoder.is_empty() {
                return Err("history frames but no frame encoder".into());
            }
            if merge.inputs != n * a.history_frames {
                return Err(format!(
                    "history_merge takes {} values, gets {}",
                    merge.inputs,
                    n * a.history_frames
                ));
            }
            features = merge.outputs;
        } else if self.history_merge.is_some() || !self.frame_encoder.is_empty() {
            return Err("encoder layers without history frames".into());
        }
        let mut n = features + a.proprio + a.demo;
        for (i, l) in self.mlp.iter().enumerate() {
            if l.inputs != n {
                return Err(format!("mlp.{i} takes {} values, gets {n}", l.inputs));
            }
            n = l.outputs;
        }
        if self.mlp.is_empty() || n != self.action_size {
            return Err(format!(
                "the MLP gives {n} values, the policy {} actions",
                self.action_size
            ));
        }
        Ok(())
    }
}

/// A trained policy at inference: the Gaussian's mean. Implements [`signbot::control::policy::Policy`].
///
/// Stateless (the history is part of the observation), so `reset` has nothing to clear.
#[derive(Debug, Clone)]
pub struct PpoPolicy {
    weights: PolicyWeights,
    scratch: [Vec<f32>; 3],
}

impl PpoPolicy {
    /// Wraps weights after checking that the layers chain.
    pub fn new(weights: PolicyWeights) -> Result<Self, PpoError> {
        weights.check().map_err(|detail| PpoError::InvalidConfig {
            field: "policy weights".into(),
            value: format!("{:?}", weights.spec()),
            reason: detail,
        })?;
        Ok(Self {
            weights,
            scratch: Default::default(),
        })
    }

    /// The layers (e.g. to export them to ONNX).
    pub fn weights(&self) -> &PolicyWeights {
        &self.weights
    }

    /// Writes the policy file (atomically).
    pub fn save(&self, path: impl AsRef<Path>) -> Result<(), PpoError> {
        let path = path.as_ref();
        let mut tensors = Vec::new();
        for (name, l) in self.weights.named() {
            tensors.push(NamedTensor {
                name: format!("{name}.weight"),
                shape: vec![l.outputs, l.inputs],
                data: &l.weight,
            });
            tensors.push(NamedTensor {
                name: format!("{name}.bias"),
                shape: vec![l.outputs],
                data: &l.bias,
            });
        }
        let spec = serde_json::to_string(&self.weights.spec())
            .map_err(|e| PpoError::format(path, e.to_string()))?;
        let meta = HashMap::from([
            ("format".to_string(), FORMAT.to_string()),
            ("version".to_string(), VERSION.to_string()),
            ("network".to_string(), spec),
        ]);
        write_safetensors(path, &tensors, meta)
    }

    /// Loads a policy file written by [`PpoPolicy::save`] (or the trainer's `Trainer::export_policy`, feature `train`).
    pub fn load(path: impl AsRef<Path>) -> Result<Self, PpoError> {
        let path = path.as_ref();
        let (mut tensors, meta) = read_safetensors(path)?;
        if meta.get("format").map(String::as_str) != Some(FORMAT) {
            return Err(PpoError::format(
                path,
                format!(
                    "metadata 'format' is {:?}, expected '{FORMAT}'",
                    meta.get("format")
                ),
            ));
        }
        if meta.get("version").map(String::as_str) != Some(VERSION) {
            return Err(PpoError::format(
                path,
                format!(
                    "unsupported version {:?} (this build reads {VERSION})",
                    meta.get("version")
                ),
            ));
        }
        let spec: PolicySpec = serde_json::from_str(
            meta.get("network")
                .ok_or_else(|| PpoError::format(path, "metadata 'network' is missing"))?,
        )
        .map_err(|e| PpoError::format(path, format!("metadata 'network': {e}")))?;
        let mut layer = |s: &LayerSpec| -> Result<Layer, PpoError> {
            Ok(Layer {
                inputs: s.inputs,
                outputs: s.outputs,
                weight: take_tensor(
                    path,
                    &mut tensors,
                    &format!("{}.weight", s.name),
                    &[s.outputs, s.inputs],
                )?,
                bias: take_tensor(
                    path,
                    &mut tensors,
                    &format!("{}.bias", s.name),
                    &[s.outputs],
                )?,
                activation: s.activation,
            })
        };
        let weights = PolicyWeights {
            observation_size: spec.observation_size,
            action_size: spec.action_size,
            actor_input: spec.actor_input,
            frame_encoder: spec
                .frame_encoder
                .iter()
                .map(&mut layer)
                .collect::<Result<_, _>>()?,
            history_merge: spec.history_merge.as_ref().map(&mut layer).transpose()?,
            mlp: spec.mlp.iter().map(&mut layer).collect::<Result<_, _>>()?,
        };
        if let Some(extra) = tensors.keys().next() {
            return Err(PpoError::format(
                path,
                format!("unexpected tensor '{extra}'"),
            ));
        }
        weights.check().map_err(|d| PpoError::format(path, d))?;
        Self::new(weights)
    }

    /// The action mean for one observation (sizes checked by the caller).
    fn forward(&mut self, obs: &[f32], action: &mut [f32]) {
        let w = &self.weights;
        let a = w.actor_input;
        let [x, y, feats] = &mut self.scratch;
        x.clear();
        if let Some(merge) = &w.history_merge {
            feats.clear();
            for k in 0..a.history_frames {
                let start = a.offset + k * a.proprio;
                x.clear();
                x.extend_from_slice(&obs[start..start + a.proprio]);
                for l in &w.frame_encoder {
                    l.forward(x, y);
                    std::mem::swap(x, y);
                }
                feats.extend_from_slice(x);
            }
            merge.forward(feats, x);
        }
        let start = a.current_start();
        x.extend_from_slice(&obs[start..start + a.proprio + a.demo]);
        for l in &w.mlp {
            l.forward(x, y);
            std::mem::swap(x, y);
        }
        action.copy_from_slice(x);
    }
}

impl Policy for PpoPolicy {
    fn observation_size(&self) -> usize {
        self.weights.observation_size
    }

    fn action_size(&self) -> usize {
        self.weights.action_size
    }

    fn act(&mut self, observation: &[f32], action: &mut [f32]) -> Result<(), ControlError> {
        check_sizes(self, observation, action)?;
        if let Some(i) = observation.iter().position(|v| !v.is_finite()) {
            return Err(ControlError::NonFinite {
                what: "PPO policy observation".into(),
                detail: format!("value {i} is {}", observation[i]),
            });
        }
        self.forward(observation, action);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn layer(inputs: usize, outputs: usize, activation: Activation, seed: f32) -> Layer {
        Layer {
            inputs,
            outputs,
            weight: (0..inputs * outputs)
                .map(|i| ((i as f32 + seed) * 0.7).sin() * 0.5)
                .collect(),
            bias: (0..outputs)
                .map(|i| ((i as f32 - seed) * 1.3).cos() * 0.1)
                .collect(),
            activation,
        }
    }

    #[test]
    fn plain_mlp_forward_by_hand_and_file_round_trip() {
        // 2 → 2 (ELU) → 1, inputs o[1..3] of a 4-value observation.
        let w = PolicyWeights {
            observation_size: 4,
            action_size: 1,
            actor_input: ActorInput {
                history_frames: 0,
                proprio: 2,
                demo: 0,
                offset: 1,
            },
            frame_encoder: vec![],
            history_merge: None,
            mlp: vec![
                Layer {
                    inputs: 2,
                    outputs: 2,
                    weight: vec![1.0, 2.0, -1.0, 0.5],
                    bias: vec![0.1, -0.2],
                    activation: Activation::Elu,
                },
                Layer {
                    inputs: 2,
                    outputs: 1,
                    weight: vec![0.3, -0.7],
                    bias: vec![0.05],
                    activation: Activation::Identity,
                },
            ],
        };
        let mut p = PpoPolicy::new(w).unwrap();
        let obs = [9.0, 0.5, -1.0, 9.0];
        // h0 = 0.5 − 2 + 0.1 = −1.4 → e^−1.4 − 1; h1 = −0.5 − 0.5 − 0.2 = −1.2 → e^−1.2 − 1.
        let h0 = (-1.4f32).exp() - 1.0;
        let h1 = (-1.2f32).exp() - 1.0;
        let expect = 0.3 * h0 - 0.7 * h1 + 0.05;
        let mut a = [0.0];
        p.act(&obs, &mut a).unwrap();
        assert!((a[0] - expect).abs() < 1e-6, "{} vs {expect}", a[0]);
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("policy.safetensors");
        p.save(&path).unwrap();
        let mut q = PpoPolicy::load(&path).unwrap();
        assert_eq!(q.weights(), p.weights());
        let mut b = [0.0];
        q.act(&obs, &mut b).unwrap();
        assert_eq!(a, b);
        assert!(q.act(&obs[..3], &mut b).is_err());
        assert!(q.act(&[0.0, f32::NAN, 0.0, 0.0], &mut b).is_err());
    }

    #[test]
    fn history_encoder_forward_matches_the_documented_composition() {
        let a = ActorInput {
            history_frames: 2,
            proprio: 3,
            demo: 1,
            offset: 0,
        };
        let w = PolicyWeights {
            observation_size: 10,
            action_size: 2,
            actor_input: a,
            frame_encoder: vec![
                layer(3, 4, Activation::Elu, 0.0),
                layer(4, 2, Activation::Elu, 1.0),
            ],
            history_merge: Some(layer(4, 3, Activation::Elu, 2.0)),
            mlp: vec![
                layer(7, 5, Activation::Elu, 3.0),
                layer(5, 2, Activation::Identity, 4.0),
            ],
        };
        let obs: Vec<f32> = (0..10).map(|i| (i as f32 * 0.9).sin()).collect();
        let run = |ls: &[&Layer], x: &[f32]| -> Vec<f32> {
            let mut v = x.to_vec();
            for l in ls {
                let mut y = Vec::new();
                l.forward(&v, &mut y);
                v = y;
            }
            v
        };
        let enc: Vec<&Layer> = w.frame_encoder.iter().collect();
        let mut f = run(&enc, &obs[0..3]);
        f.extend(run(&enc, &obs[3..6]));
        let mut x = run(&[w.history_merge.as_ref().unwrap()], &f);
        x.extend_from_slice(&obs[6..10]);
        let expect = run(&w.mlp.iter().collect::<Vec<_>>(), &x);
        let mut p = PpoPolicy::new(w.clone()).unwrap();
        let mut out = [0.0; 2];
        p.act(&obs, &mut out).unwrap();
        assert_eq!(out.to_vec(), expect);
        // A mis-chained network is refused.
        let mut bad = w;
        bad.mlp[0].inputs = 6;
        bad.mlp[0].weight.truncate(30);
        assert!(PpoPolicy::new(bad).is_err());
    }
}
