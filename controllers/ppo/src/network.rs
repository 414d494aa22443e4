//! The actor-critic on candle tensors (trained by autodiff). Parameters are candle `Var`s
//! initialized from the trainer's seeded RNG the way PyTorch initializes `nn.Linear` (weights and
//! biases ~ U(±1/√fan_in); rsl_rl does not re-initialize), since candle's own initializers draw
//! from an unseeded thread RNG.

use candle_core::{DType, Device, Tensor, Var};

use crate::config::{NetworkConfig, StdParam};
use crate::policy::{Activation, Layer, PolicyWeights};
use crate::rng::Rng;
use crate::PpoError;

/// One fully connected layer y = W x + b (W: out × in), optionally followed by ELU(α = 1).
#[derive(Debug)]
pub(crate) struct Dense {
    pub(crate) name: String,
    pub(crate) weight: Var,
    pub(crate) bias: Var,
    pub(crate) elu: bool,
}

impl Dense {
    fn new(
        name: String,
        inputs: usize,
        outputs: usize,
        elu: bool,
        rng: &mut Rng,
    ) -> Result<Self, PpoError> {
        let bound = 1.0 / (inputs as f64).sqrt();
        let mut draw = |n: usize| -> Vec<f32> {
            (0..n)
                .map(|_| ((2.0 * rng.uniform() - 1.0) * bound) as f32)
                .collect()
        };
        let w = draw(inputs * outputs);
        let b = draw(outputs);
        Ok(Self {
            name,
            weight: Var::from_tensor(&Tensor::from_vec(w, (outputs, inputs), &Device::Cpu)?)?,
            bias: Var::from_tensor(&Tensor::from_vec(b, outputs, &Device::Cpu)?)?,
            elu,
        })
    }

    /// Multiplies the weights and the bias (before training).
    fn scale(&mut self, factor: f32) -> Result<(), PpoError> {
        let factor = f64::from(factor);
        self.weight = Var::from_tensor(&self.weight.as_tensor().affine(factor, 0.0)?)?;
        self.bias = Var::from_tensor(&self.bias.as_tensor().affine(factor, 0.0)?)?;
        Ok(())
    }

    fn forward(&self, x: &Tensor) -> Result<Tensor, PpoError> {
        let y = x
            .matmul(&self.weight.t()?)?
            .broadcast_add(self.bias.as_tensor())?;
        Ok(if self.elu { y.elu(1.0)? } else { y })
    }

    fn shape(&self) -> (usize, usize) {
        let d = self.weight.dims();
        (d[0], d[1])
    }

    fn to_layer(&self) -> Result<Layer, PpoError> {
        let (outputs, inputs) = self.shape();
        Ok(Layer {
            inputs,
            outputs,
            weight: self.weight.flatten_all()?.to_vec1()?,
            bias: self.bias.to_vec1()?,
            activation: if self.elu {
                Activation::Elu
            } else {
                Activation::Identity
            },
        })
    }
}

fn mlp(
    prefix: &str,
    inputs: usize,
    hidden: &[usize],
    outputs: usize,
    rng: &mut Rng,
) -> Result<Vec<Dense>, PpoError> {
    let mut sizes = vec![inputs];
    sizes.extend_from_slice(hidden);
    sizes.push(outputs);
    (0..sizes.len() - 1)
        .map(|i| {
            let last = i == sizes.len() - 2;
            Dense::new(format!("{prefix}.{i}"), sizes[i], sizes[i + 1], !last, rng)
        })
        .collect()
}

fn run(layers: &[Dense], x: &Tensor) -> Result<Tensor, PpoError> {
    let mut y = x.clone();
    for l in layers {
        y = l.forward(&y)?;
    }
    Ok(y)
}

/// SignBot's actor-critic: history-feature encoder + actor MLP → action mean; a learned
/// state-independent std; a critic MLP → value.
#[derive(Debug)]
pub(crate) struct ActorCritic {
    pub(crate) config: NetworkConfig,
    pub(crate) observation_size: usize,
    pub(crate) action_size: usize,
    frame_encoder: Vec<Dense>,
    history_merge: Option<Dense>,
    actor: Vec<Dense>,
    critic: Vec<Dense>,
    std: Var,
}

impl ActorCritic {
    /// Builds and initializes the networks (the config must be validated).
    pub(crate) fn new(
        config: &NetworkConfig,
        observation_size: usize,
        action_size: usize,
        rng: &mut Rng,
    ) -> Result<Self, PpoError> {
        let a = config.actor_input;
        let (frame_encoder, history_merge, features) = if a.history_frames > 0 {
            let frame = mlp_all_elu("frame_encoder", a.proprio, &config.frame_encoder, rng)?;
            let width = *config.frame_encoder.last().expect("validated: non-empty");
            let merge = Dense::new(
                "history_merge".into(),
                width * a.history_frames,
                config.history_features,
                true,
                rng,
            )?;
            (frame, Some(merge), config.history_features)
        } else {
            (Vec::new(), None, 0)
        };
        let mut actor = mlp(
            "actor",
            features + a.proprio + a.demo,
            &config.actor_hidden,
            action_size,
            rng,
        )?;
        if config.output_init_scale != 1.0 {
            let head = actor.last_mut().expect("an MLP has an output layer");
            head.scale(config.output_init_scale)?;
        }
        let critic = mlp(
            "critic",
            config.critic_size(observation_size),
            &config.critic_hidden,
            1,
            rng,
        )?;
        let init = match config.std_param {
            StdParam::Direct => config.init_std,
            StdParam::Log => config.init_std.ln(),
        };
        let std = Var::from_tensor(&Tensor::full(init, action_size, &Device::Cpu)?)?;
        Ok(Self {
            config: config.clone(),
            observation_size,
            action_size,
            frame_encoder,
            history_merge,
            actor,
            critic,
            std,
        })
    }

    /// The action mean for a batch of observations (B × observation_size) → B × actions.
    pub(crate) fn actor_mean(&self, obs: &Tensor) -> Result<Tensor, PpoError> {
        let (b, _) = obs.dims2()?;
        let a = self.config.actor_input;
        let current = obs.narrow(1, a.current_start(), a.proprio + a.demo)?;
        let x = match &self.history_merge {
            Some(merge) => {
                let frames = obs
                    .narrow(1, a.offset, a.history_frames * a.proprio)?
                    .contiguous()?
                    .reshape((b * a.history_frames, a.proprio))?;
                let f = run(&self.frame_encoder, &frames)?;
                let width = f.dims()[1];
                let z = merge.forward(&f.reshape((b, a.history_frames * width))?)?;
                Tensor::cat(&[&z, &current], 1)?
            }
            None => current,
        };
        run(&self.actor, &x)
    }

    /// The action std σ (one per action).
    pub(crate) fn std(&self) -> Result<Tensor, PpoError> {
        Ok(match self.config.std_param {
            StdParam::Direct => self.std.as_tensor().clone(),
            StdParam::Log => self.std.exp()?,
        })
    }

    /// The value of a batch of observations (B × observation_size) → B.
    pub(crate) fn value(&self, obs: &Tensor) -> Result<Tensor, PpoError> {
        let k = self.config.critic_size(self.observation_size);
        let x = if k == self.observation_size {
            obs.clone()
        } else {
            obs.narrow(1, 0, k)?
        };
        Ok(run(&self.critic, &x)?.squeeze(1)?)
    }

    /// Every parameter with its checkpoint name, in a fixed order.
    pub(crate) fn params(&self) -> Vec<(String, &Var)> {
        let mut out = Vec::new();
        for l in self
            .frame_encoder
            .iter()
            .chain(&self.history_merge)
            .chain(&self.actor)
            .chain(&self.critic)
        {
            out.push((format!("{}.weight", l.name), &l.weight));
            out.push((format!("{}.bias", l.name), &l.bias));
        }
        let std_name = match self.config.std_param {
            StdParam::Direct => "std",
            StdParam::Log => "log_std",
        };
        out.push((std_name.to_owned(), &self.std));
        out
    }

    /// A plain-f32 copy of the mean network (for [`crate::PpoPolicy`]).
    pub(crate) fn policy_weights(&self) -> Result<PolicyWeights, PpoError> {
        Ok(PolicyWeights {
            observation_size: self.observation_size,
            action_size: self.action_size,
            actor_input: self.config.actor_input,
            frame_encoder: self
                .frame_encoder
                .iter()
                .map(Dense::to_layer)
                .collect::<Result<_, _>>()?,
            history_merge: self
                .history_merge
                .as_ref()
                .map(Dense::to_layer)
                .transpose()?,
            mlp: self
                .actor
                .iter()
                .map(Dense::to_layer)
                .collect::<Result<_, _>>()?,
        })
    }
}

fn mlp_all_elu(
    prefix: &str,
    inputs: usize,
    sizes: &[usize],
    rng: &mut Rng,
) -> Result<Vec<Dense>, PpoError> {
    let mut n = inputs;
    sizes
        .iter()
        .enumerate()
        .map(|(i, &m)| {
            let l = Dense::new(format!("{prefix}.{i}"), n, m, true, rng);
            n = m;
            l
        })
        .collect()
}

/// A batch tensor from row-major values.
pub(crate) fn batch(data: Vec<f32>, rows: usize, cols: usize) -> Result<Tensor, PpoError> {
    Ok(Tensor::from_vec(data, (rows, cols), &Device::Cpu)?)
}

/// A vector tensor.
pub(crate) fn vector(data: Vec<f32>) -> Result<Tensor, PpoError> {
    let n = data.len();
    Ok(Tensor::from_vec(data, n, &Device::Cpu)?)
}

/// Reads a tensor's values as f32.
pub(crate) fn values(t: &Tensor) -> Result<Vec<f32>, PpoError> {
    Ok(t.to_dtype(DType::F32)?.flatten_all()?.to_vec1()?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::ActorInput;

    fn small() -> NetworkConfig {
        NetworkConfig {
            actor_input: ActorInput {
                history_frames: 3,
                proprio: 4,
                demo: 2,
                offset: 1,
            },
            frame_encoder: vec![8, 5],
            history_features: 6,
            actor_hidden: vec![16, 8],
            critic_hidden: vec![12],
            critic_inputs: Some(10),
            init_std: 1.0,
            output_init_scale: 1.0,
            std_param: StdParam::Direct,
        }
    }

    #[test]
    fn output_init_scale_shrinks_only_the_initial_action_mean() {
        // Same seed, same draws: a residual policy's head starts 100 times smaller, the rest equal.
        let full = ActorCritic::new(&small(), 20, 3, &mut Rng::seed(4)).unwrap();
        let residual_config = NetworkConfig {
            output_init_scale: 0.01,
            ..small()
        };
        let residual = ActorCritic::new(&residual_config, 20, 3, &mut Rng::seed(4)).unwrap();
        let obs = batch((0..20).map(|i| (i as f32 * 0.4).sin()).collect(), 1, 20).unwrap();
        let a = values(&full.actor_mean(&obs).unwrap()).unwrap();
        let b = values(&residual.actor_mean(&obs).unwrap()).unwrap();
        for (x, y) in a.iter().zip(&b) {
            assert!((0.01 * x - y).abs() < 1e-6, "{x} vs {y}");
        }
        assert!(a.iter().any(|x| x.abs() > 1e-3));
        assert_eq!(
            values(&full.value(&obs).unwrap()).unwrap(),
            values(&residual.value(&obs).unwrap()).unwrap()
        );
        let mut zero = small();
        zero.output_init_scale = 0.0;
        assert!(zero.validate(20).is_err());
    }

    #[test]
    fn shapes_and_parameter_layout() {
        let cfg = small();
        cfg.validate(20).unwrap();
        let net = ActorCritic::new(&cfg, 20, 3, &mut Rng::seed(1)).unwrap();
        let names: Vec<String> = net.params().iter().map(|p| p.0.clone()).collect();
        assert_eq!(
            names,
            [
                "frame_encoder.0.weight",
                "frame_encoder.0.bias",
                "frame_encoder.1.weight",
                "frame_encoder.1.bias",
                "history_merge.weight",
                "history_merge.bias",
                "actor.0.weight",
                "actor.0.bias",
                "actor.1.weight",
                "actor.1.bias",
                "actor.2.weight",
                "actor.2.bias",
                "critic.0.weight",
                "critic.0.bias",
                "critic.1.weight",
                "critic.1.bias",
                "std"
            ]
        );
        // Encoder 4→8→5 per frame, 3·5 → 6; actor (6 + 4 + 2) → 16 → 8 → 3; critic 10 → 12 → 1.
        let dims: Vec<Vec<usize>> = net.params().iter().map(|p| p.1.dims().to_vec()).collect();
        assert_eq!(dims[0], [8, 4]);
        assert_eq!(dims[4], [6, 15]);
        assert_eq!(dims[6], [16, 12]);
        assert_eq!(dims[12], [12, 10]);
        let obs = batch((0..40).map(|i| (i as f32 * 0.37).sin()).collect(), 2, 20).unwrap();
        assert_eq!(net.actor_mean(&obs).unwrap().dims(), [2, 3]);
        assert_eq!(net.value(&obs).unwrap().dims(), [2]);
        // Initialization bounds 1/√fan_in.
        let w = values(net.params()[6].1.as_tensor()).unwrap();
        let bound = 1.0 / 12f32.sqrt();
        assert!(w.iter().all(|x| x.abs() <= bound) && w.iter().any(|x| x.abs() > 0.5 * bound));
    }

    #[test]
    fn critic_ignores_values_past_its_inputs_and_actor_ignores_outside_its_slice() {
        let net = ActorCritic::new(&small(), 20, 3, &mut Rng::seed(2)).unwrap();
        let base: Vec<f32> = (0..20).map(|i| (i as f32 * 0.21).cos()).collect();
        let mut changed = base.clone();
        changed[0] += 5.0; // before the actor's offset, inside the critic's inputs
        changed[19] += 5.0; // past both the actor's slice (ends at 1 + 16 + 2 = 19) and the critic's
        let a = batch(base.clone(), 1, 20).unwrap();
        let b = batch(changed, 1, 20).unwrap();
        assert_eq!(
            values(&net.actor_mean(&a).unwrap()).unwrap(),
            values(&net.actor_mean(&b).unwrap()).unwrap()
        );
        assert_ne!(
            values(&net.value(&a).unwrap()).unwrap(),
            values(&net.value(&b).unwrap()).unwrap()
        );
        let mut hist = base;
        hist[3] += 1.0; // a history value
        let c = batch(hist, 1, 20).unwrap();
        assert_ne!(
            values(&net.actor_mean(&a).unwrap()).unwrap(),
            values(&net.actor_mean(&c).unwrap()).unwrap()
        );
    }

    #[test]
    fn elu_gradient_matches_finite_differences() {
        // d/dx of sum(elu(W x + b)) through candle's backprop against central differences.
        let mut rng = Rng::seed(3);
        let l = Dense::new("l".into(), 3, 2, true, &mut rng).unwrap();
        let x = vector(vec![0.3, -1.2, 0.8])
            .unwrap()
            .reshape((1, 3))
            .unwrap();
        let x = Var::from_tensor(&x).unwrap();
        let y = l.forward(x.as_tensor()).unwrap().sum_all().unwrap();
        let g = y.backward().unwrap();
        let gx = values(g.get(x.as_tensor()).unwrap()).unwrap();
        let f = |v: Vec<f32>| -> f64 {
            let t = batch(v, 1, 3).unwrap();
            l.forward(&t)
                .unwrap()
                .sum_all()
                .unwrap()
                .to_scalar::<f32>()
                .unwrap() as f64
        };
        let x0 = [0.3f32, -1.2, 0.8];
        for i in 0..3 {
            let h = 1e-3f32;
            let mut p = x0.to_vec();
            p[i] += h;
            let mut m = x0.to_vec();
            m[i] -= h;
            let fd = (f(p) - f(m)) / (2.0 * h as f64);
            assert!((fd - gx[i] as f64).abs() < 1e-3, "{i}: {fd} vs {}", gx[i]);
        }
    }
}
