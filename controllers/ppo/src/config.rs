//! Configuration: the networks, PPO's hyper-parameters and the trainer's outputs, with SignBot's
//! values (paper §IV-B, Table B.2; networks as SignBot's `actor_critic_mimic.py`) as defaults.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use signbot::control::observation::{ResolvedLayout, Section};

use crate::PpoError;

/// Which observation values the actor reads: `history_frames` frames of `proprio` values starting
/// at `offset` (oldest first), then the current `proprio` frame and `demo` reference values right
/// after them. With `history_frames = 0` the actor is a plain MLP on
/// `observation[offset .. offset + proprio + demo]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct ActorInput {
    /// Previous proprioception frames fed through the history-feature encoder (SignBot 4).
    pub history_frames: usize,
    /// Values per proprioception frame (SignBot's H1: 133).
    pub proprio: usize,
    /// Reference ("demo") values after the current frame (SignBot's H1: 98).
    pub demo: usize,
    /// Index of the first value read (SignBot 0).
    pub offset: usize,
}

impl ActorInput {
    /// The actor input of an observation layout: its first proprio section that its demo section
    /// follows, with the history section just before it (if any) as the history frames.
    pub fn for_layout(layout: &ResolvedLayout) -> Result<Self, PpoError> {
        let (proprio, demo) = (layout.proprio_size(), layout.demo_size());
        let sections = &layout.layout().sections;
        let size = |s: &Section| match s {
            Section::History { frames } => frames * proprio,
            Section::Proprio => proprio,
            Section::Demo => demo,
            Section::Zeros { count, .. } => *count,
        };
        let found = sections
            .windows(2)
            .position(|w| matches!(w, [Section::Proprio, Section::Demo]));
        let Some(i) = found else {
            return Err(PpoError::config(
                "network.actor_input",
                &layout.layout().name,
                "the observation layout has no proprio section followed by its demo section",
            ));
        };
        let (first, history_frames) = match i.checked_sub(1).map(|h| &sections[h]) {
            Some(Section::History { frames }) => (i - 1, *frames),
            _ => (i, 0),
        };
        Ok(Self {
            history_frames,
            proprio,
            demo,
            offset: sections[..first].iter().map(size).sum(),
        })
    }

    /// One past the last observation value the actor reads.
    pub fn end(&self) -> usize {
        self.offset + (self.history_frames + 1) * self.proprio + self.demo
    }

    /// Index of the current proprioception frame.
    pub fn current_start(&self) -> usize {
        self.offset + self.history_frames * self.proprio
    }
}

fn unit_scale() -> f32 {
    1.0
}

/// How the state-independent action std is parameterized.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StdParam {
    /// σ itself is the parameter (rsl_rl / SignBot). Training stops with
    /// [`PpoError::InvalidStd`] if an update makes it non-positive.
    Direct,
    /// log σ is the parameter (σ stays positive).
    Log,
}

/// The actor-critic networks (SignBot's `actor_critic_mimic.py`). ELU after every hidden layer
/// and after every encoder layer; the actor's and critic's output layers are linear (no squashing).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NetworkConfig {
    /// Where the actor's inputs are in the observation.
    pub actor_input: ActorInput,
    /// Per-frame history encoder layer sizes, shared by all frames (SignBot [128, 16]).
    pub frame_encoder: Vec<usize>,
    /// Output size of the layer merging the concatenated frame features (SignBot 16).
    pub history_features: usize,
    /// Actor MLP hidden sizes (SignBot [512, 256, 128]).
    pub actor_hidden: Vec<usize>,
    /// Critic MLP hidden sizes (SignBot [512, 256, 128]).
    pub critic_hidden: Vec<usize>,
    /// The critic reads `observation[0..k]`; `None` = the full observation (SignBot).
    pub critic_inputs: Option<usize>,
    /// Initial action std (SignBot 1.0).
    pub init_std: f32,
    /// Scale of the actor output layer's initial weights and biases (1.0: PyTorch's
    /// U(±1/√fan_in), as rsl_rl). A residual policy (actions added to a model-based base) uses a
    /// small value so it starts as its base, not as the base plus a random offset.
    #[serde(default = "unit_scale")]
    pub output_init_scale: f32,
    /// The std's parameterization (SignBot: direct).
    pub std_param: StdParam,
}

impl Default for NetworkConfig {
    fn default() -> Self {
        Self {
            // SignBot's actor on its H1 observation, [4 × 133 history | 133 proprio | 98 demo | …];
            // `ActorInput::for_layout` gives another layout's.
            actor_input: ActorInput {
                history_frames: 4,
                proprio: 133,
                demo: 98,
                offset: 0,
            },
            frame_encoder: vec![128, 16],
            history_features: 16,
            actor_hidden: vec![512, 256, 128],
            critic_hidden: vec![512, 256, 128],
            critic_inputs: None,
            init_std: 1.0,
            output_init_scale: 1.0,
            std_param: StdParam::Direct,
        }
    }
}

/// The learning-rate schedule.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum LrSchedule {
    /// A constant learning rate.
    Fixed,
    /// rsl_rl's adaptive schedule: before each minibatch step, with the minibatch's mean KL
    /// between the rollout policy and the current one: KL > 2·desired → lr ← max(min, lr/factor);
    /// 0 < KL < desired/2 → lr ← min(max, lr·factor).
    Adaptive {
        /// Target KL (SignBot 0.01).
        desired_kl: f64,
        /// Multiplier (1.5).
        factor: f64,
        /// Lower bound (1e-5).
        min_lr: f64,
        /// Upper bound (1e-2).
        max_lr: f64,
    },
}

impl LrSchedule {
    /// rsl_rl's adaptive schedule with desired KL 0.01, ×/÷1.5, bounds [1e-5, 1e-2].
    pub fn signbot() -> Self {
        Self::Adaptive {
            desired_kl: 0.01,
            factor: 1.5,
            min_lr: 1e-5,
            max_lr: 1e-2,
        }
    }
}

/// Reward normalization by a running std of the discounted return (gym's `NormalizeReward`,
/// SB3's `VecNormalize`): per env G ← γ·G + r (reset to 0 when the episode ends); a running
/// variance of G over all envs and steps; the learner sees r / √(var + ε), clipped to ±clip.
/// The mean is not subtracted, so the sign of rewards is kept. Only the learner's rewards (and so
/// the value function's scale) are affected: episode rewards in the stats are raw. SignBot does
/// not normalize rewards; set `PpoConfig::reward_normalization` to `None` to match it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RewardNormalization {
    /// Clip of the normalized reward (10).
    pub clip: f32,
    /// ε in √(var + ε) (1e-8).
    pub epsilon: f64,
}

impl Default for RewardNormalization {
    fn default() -> Self {
        Self {
            clip: 10.0,
            epsilon: 1e-8,
        }
    }
}

/// PPO's hyper-parameters (paper Table B.2, rsl_rl's `PPO`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PpoConfig {
    /// Steps per env per iteration (24).
    pub steps_per_env: usize,
    /// Passes over the rollout per iteration (5).
    pub epochs: usize,
    /// Minibatches per pass (4).
    pub minibatches: usize,
    /// Clip ε of the ratio and of the value change (0.2).
    pub clip: f64,
    /// Discount γ (0.99).
    pub gamma: f64,
    /// GAE λ (0.95).
    pub lambda: f64,
    /// Value loss coefficient (1.0).
    pub value_coef: f64,
    /// Clipped value loss (true).
    pub clipped_value_loss: bool,
    /// Entropy coefficient. Default 0.01 (the value, also legged_gym's); SignBot and
    /// ExBody use 0.005.
    pub entropy_coef: f64,
    /// Initial learning rate of Adam (2e-4).
    pub learning_rate: f64,
    /// Learning-rate schedule (adaptive, desired KL 0.01).
    pub schedule: LrSchedule,
    /// Global gradient-norm clip (1.0).
    pub max_grad_norm: f64,
    /// Reward normalization (default on; `None` = SignBot).
    pub reward_normalization: Option<RewardNormalization>,
    /// Adam β₁ (0.9).
    pub adam_beta1: f64,
    /// Adam β₂ (0.999).
    pub adam_beta2: f64,
    /// Adam ε (1e-8).
    pub adam_eps: f64,
}

impl Default for PpoConfig {
    fn default() -> Self {
        Self {
            steps_per_env: 24,
            epochs: 5,
            minibatches: 4,
            clip: 0.2,
            gamma: 0.99,
            lambda: 0.95,
            value_coef: 1.0,
            clipped_value_loss: true,
            entropy_coef: 0.01,
            learning_rate: 2e-4,
            schedule: LrSchedule::signbot(),
            max_grad_norm: 1.0,
            reward_normalization: Some(RewardNormalization::default()),
            adam_beta1: 0.9,
            adam_beta2: 0.999,
            adam_eps: 1e-8,
        }
    }
}

/// Everything the trainer needs besides the environment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainerConfig {
    /// The networks.
    pub network: NetworkConfig,
    /// PPO.
    pub ppo: PpoConfig,
    /// Seed of every random draw (initial weights, actions, minibatches).
    pub seed: u64,
    /// Where checkpoints, `training.csv`, `reward.png` and `policy.safetensors` go; `None` writes
    /// nothing.
    pub log_dir: Option<PathBuf>,
    /// A checkpoint every this many iterations (SignBot 500), and one at the end of `train`.
    pub checkpoint_interval: u64,
    /// The CSV and the plot are rewritten every this many iterations (and at checkpoints).
    pub curve_interval: u64,
    /// Mean episode reward/length are over the last this many finished episodes (rsl_rl 100).
    pub episode_window: usize,
}

impl Default for TrainerConfig {
    fn default() -> Self {
        Self {
            network: NetworkConfig::default(),
            ppo: PpoConfig::default(),
            seed: 1,
            log_dir: None,
            checkpoint_interval: 500,
            curve_interval: 10,
            episode_window: 100,
        }
    }
}

fn positive(field: &str, v: f64) -> Result<(), PpoError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(PpoError::config(field, v, "must be finite and > 0"))
    }
}

fn non_negative(field: &str, v: f64) -> Result<(), PpoError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(PpoError::config(field, v, "must be finite and >= 0"))
    }
}

fn unit(field: &str, v: f64, closed: bool) -> Result<(), PpoError> {
    let ok = v.is_finite() && v >= 0.0 && if closed { v <= 1.0 } else { v < 1.0 };
    if ok {
        Ok(())
    } else {
        let r = if closed {
            "must be in [0, 1]"
        } else {
            "must be in [0, 1)"
        };
        Err(PpoError::config(field, v, r))
    }
}

fn count(field: &str, v: usize) -> Result<(), PpoError> {
    if v > 0 {
        Ok(())
    } else {
        Err(PpoError::config(field, v, "must be >= 1"))
    }
}

fn layers(field: &str, v: &[usize]) -> Result<(), PpoError> {
    if let Some(i) = v.iter().position(|&n| n == 0) {
        return Err(PpoError::config(
            &format!("{field}[{i}]"),
            0,
            "must be >= 1",
        ));
    }
    Ok(())
}

impl NetworkConfig {
    /// Checks the sizes against an observation of `observation_size` values.
    pub fn validate(&self, observation_size: usize) -> Result<(), PpoError> {
        let a = &self.actor_input;
        count("network.actor_input.proprio + demo", a.proprio + a.demo)?;
        if a.history_frames > 0 {
            count("network.actor_input.proprio", a.proprio)?;
            count("network.frame_encoder (layers)", self.frame_encoder.len())?;
            layers("network.frame_encoder", &self.frame_encoder)?;
            count("network.history_features", self.history_features)?;
        }
        if a.end() > observation_size {
            return Err(PpoError::config(
                "network.actor_input",
                format!("{a:?}"),
                &format!(
                    "reads values up to {}, the observation has {observation_size}",
                    a.end()
                ),
            ));
        }
        layers("network.actor_hidden", &self.actor_hidden)?;
        layers("network.critic_hidden", &self.critic_hidden)?;
        if let Some(k) = self.critic_inputs {
            if k == 0 || k > observation_size {
                return Err(PpoError::config(
                    "network.critic_inputs",
                    k,
                    &format!("must be in 1..={observation_size} (the observation size)"),
                ));
            }
        }
        positive("network.init_std", self.init_std as f64)?;
        positive("network.output_init_scale", self.output_init_scale as f64)
    }

    /// Number of values the critic reads.
    pub fn critic_size(&self, observation_size: usize) -> usize {
        self.critic_inputs.unwrap_or(observation_size)
    }
}

impl PpoConfig {
    /// Checks every value's range.
    pub fn validate(&self) -> Result<(), PpoError> {
        count("ppo.steps_per_env", self.steps_per_env)?;
        count("ppo.epochs", self.epochs)?;
        count("ppo.minibatches", self.minibatches)?;
        positive("ppo.clip", self.clip)?;
        unit("ppo.gamma", self.gamma, true)?;
        unit("ppo.lambda", self.lambda, true)?;
        non_negative("ppo.value_coef", self.value_coef)?;
        non_negative("ppo.entropy_coef", self.entropy_coef)?;
        positive("ppo.learning_rate", self.learning_rate)?;
        if let LrSchedule::Adaptive {
            desired_kl,
            factor,
            min_lr,
            max_lr,
        } = self.schedule
        {
            positive("ppo.schedule.desired_kl", desired_kl)?;
            positive("ppo.schedule.min_lr", min_lr)?;
            positive("ppo.schedule.max_lr", max_lr)?;
            if !(factor.is_finite() && factor > 1.0) {
                return Err(PpoError::config(
                    "ppo.schedule.factor",
                    factor,
                    "must be > 1",
                ));
            }
            if min_lr > max_lr {
                return Err(PpoError::config(
                    "ppo.schedule.min_lr",
                    min_lr,
                    &format!("must be <= max_lr ({max_lr})"),
                ));
            }
        }
        positive("ppo.max_grad_norm", self.max_grad_norm)?;
        if let Some(n) = &self.reward_normalization {
            positive("ppo.reward_normalization.clip", n.clip as f64)?;
            positive("ppo.reward_normalization.epsilon", n.epsilon)?;
        }
        unit("ppo.adam_beta1", self.adam_beta1, false)?;
        unit("ppo.adam_beta2", self.adam_beta2, false)?;
        positive("ppo.adam_eps", self.adam_eps)
    }
}

impl TrainerConfig {
    /// Checks the whole config for an environment of `num_envs` envs and `observation_size`
    /// observations (the rollout must fill every minibatch).
    pub fn validate(&self, num_envs: usize, observation_size: usize) -> Result<(), PpoError> {
        self.network.validate(observation_size)?;
        self.ppo.validate()?;
        count("checkpoint_interval", self.checkpoint_interval as usize)?;
        count("curve_interval", self.curve_interval as usize)?;
        count("episode_window", self.episode_window)?;
        let batch = num_envs * self.ppo.steps_per_env;
        if batch < self.ppo.minibatches {
            return Err(PpoError::config(
                "ppo.minibatches",
                self.ppo.minibatches,
                &format!(
                    "exceeds the rollout size ({num_envs} envs × {} steps)",
                    self.ppo.steps_per_env
                ),
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_actor_input_of_the_h1_layout_is_the_default_one() {
        use signbot::control::observation::ObservationLayout;
        let spec = signbot::embodiment::EmbodimentSpec::from_manifest_file(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../embodiments/h1/h1.toml"
        ))
        .unwrap();
        let mut layout = ObservationLayout::for_embodiment(&spec).unwrap();
        let resolved = layout.resolve(spec.model()).unwrap();
        assert_eq!(
            ActorInput::for_layout(&resolved).unwrap(),
            NetworkConfig::default().actor_input
        );
        // Without a history and after a zero slot.
        layout.sections = vec![
            Section::Zeros {
                count: 5,
                label: "pad".into(),
            },
            Section::Proprio,
            Section::Demo,
        ];
        let a = ActorInput::for_layout(&layout.resolve(spec.model()).unwrap()).unwrap();
        assert_eq!((a.history_frames, a.offset, a.end()), (0, 5, 5 + 133 + 98));
        layout.sections = vec![Section::Demo, Section::Proprio];
        let e = ActorInput::for_layout(&layout.resolve(spec.model()).unwrap())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("network.actor_input") && e.contains("signbot_h1"),
            "{e}"
        );
    }

    #[test]
    fn signbot_defaults_are_valid_and_errors_name_the_field() {
        let c = TrainerConfig::default();
        c.validate(4096, 2211).unwrap();
        assert_eq!(c.network.actor_input.end(), 763);
        let mut bad = c.clone();
        bad.ppo.gamma = 1.5;
        let e = bad.validate(4, 2211).unwrap_err().to_string();
        assert!(e.contains("ppo.gamma") && e.contains("1.5"), "{e}");
        let mut bad = c.clone();
        bad.network.actor_hidden = vec![512, 0];
        let e = bad.validate(4, 2211).unwrap_err().to_string();
        assert!(e.contains("network.actor_hidden[1]"), "{e}");
        let e = c.validate(4, 700).unwrap_err().to_string();
        assert!(
            e.contains("network.actor_input") && e.contains("763"),
            "{e}"
        );
        let mut bad = c.clone();
        bad.ppo.learning_rate = f64::NAN;
        assert!(bad
            .validate(4, 2211)
            .unwrap_err()
            .to_string()
            .contains("ppo.learning_rate"));
        let mut bad = c.clone();
        bad.ppo.minibatches = 1000;
        let e = bad.validate(4, 2211).unwrap_err().to_string();
        assert!(e.contains("ppo.minibatches"), "{e}");
        let mut bad = c;
        bad.network.critic_inputs = Some(3000);
        assert!(bad
            .validate(4, 2211)
            .unwrap_err()
            .to_string()
            .contains("critic_inputs"));
    }
}
