//! The trainer: rollouts from a [`VecEnv`], PPO updates, statistics, checkpoints and curves.

use std::collections::{HashMap, VecDeque};
use std::fmt;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::time::Instant;

use candle_core::{Device, Tensor, Var};
use serde::{Deserialize, Serialize};

use crate::config::{LrSchedule, TrainerConfig};
use crate::io::{read_safetensors, take_tensor, write_atomic, write_safetensors, NamedTensor};
use crate::network::{batch, values, vector, ActorCritic};
use crate::normalizer::{RewardNormalizer, RunningMeanStd};
use crate::policy::PpoPolicy;
use crate::ppo::{
    adapt_learning_rate, entropy, grad_norm, kl, log_prob, surrogate_loss, value_loss, Adam,
};
use crate::rng::Rng;
use crate::{gae, PpoError, VecEnv};

/// One iteration's statistics, given to the callback and kept for the curve.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IterationStats {
    /// The iteration (1-based, counting resumed ones).
    pub iteration: u64,
    /// Env steps so far (all envs).
    pub env_steps: u64,
    /// Mean (raw) reward of the last `episode_window` finished episodes; `None` before any.
    pub mean_episode_reward: Option<f64>,
    /// Mean length \[steps\] of the same episodes.
    pub mean_episode_length: Option<f64>,
    /// Episodes finished during this iteration.
    pub episodes: usize,
    /// Mean raw reward per env step in this rollout.
    pub mean_step_reward: f64,
    /// Mean clipped surrogate loss over the iteration's minibatches.
    pub policy_loss: f64,
    /// Mean value loss.
    pub value_loss: f64,
    /// Mean policy entropy.
    pub entropy: f64,
    /// Mean KL(rollout policy ‖ current) over the minibatches (measured before each step).
    pub kl: f64,
    /// Learning rate after the iteration.
    pub learning_rate: f64,
    /// Mean action std after the iteration.
    pub action_std: f64,
    /// Mean gradient norm before clipping.
    pub grad_norm: f64,
    /// Env steps per second of this iteration (collection + learning).
    pub steps_per_second: f64,
    /// Rollout time \[s\].
    pub collection_seconds: f64,
    /// Update time \[s\].
    pub learning_seconds: f64,
    /// Training time so far \[s\] (summed over resumed runs).
    pub wall_seconds: f64,
}

const CHECKPOINT_FORMAT: &str = "signbot-ppo-checkpoint";
const CHECKPOINT_VERSION: u32 = 1;

/// The checkpoint's JSON half.
#[derive(Debug, Serialize, Deserialize)]
struct CheckpointMeta {
    format: String,
    version: u32,
    config: TrainerConfig,
    num_envs: usize,
    observation_size: usize,
    action_size: usize,
    iteration: u64,
    env_steps: u64,
    wall_seconds: f64,
    learning_rate: f64,
    adam_step: u64,
    rng: Rng,
    reward_stats: Option<RunningMeanStd>,
    episodes: Vec<(f64, f64)>,
    parameters: Vec<String>,
    history: Vec<IterationStats>,
}

/// The rollout buffers, step-major (`index = step · num_envs + env`).
#[derive(Debug, Default)]
struct Rollout {
    obs: Vec<f32>,
    actions: Vec<f32>,
    means: Vec<f32>,
    log_probs: Vec<f32>,
    values: Vec<f32>,
    rewards: Vec<f32>,
    dones: Vec<bool>,
    timeouts: Vec<bool>,
}

/// The PPO trainer (rsl_rl's `OnPolicyRunner` + `PPO`, paper Table B.2) for a [`VecEnv`].
///
/// Each [`train`](Self::train) call resets the env and starts fresh episodes; every iteration
/// collects `steps_per_env` steps from every env, computes GAE, runs `epochs × minibatches` Adam
/// steps, reports [`IterationStats`] to the callback and writes checkpoints and curves to
/// `log_dir`. Everything random (initial weights, action noise, minibatch order) comes from one
/// RNG seeded by `config.seed` and saved in checkpoints.
///
/// # Errors and divergence
/// A NaN/∞ loss or gradient norm stops training with [`PpoError::NonFiniteLoss`] (naming the
/// iteration); a NaN/∞ observation or reward from the env with [`PpoError::NonFiniteEnvData`].
/// The trainer's parameters may then be part-updated: resume from the last checkpoint.
///
/// # Example
/// ```
/// use std::ops::ControlFlow;
/// use signbot_ppo::{ActorInput, PpoError, Trainer, TrainerConfig, VecEnv};
///
/// /// Keep a 1-D value near 0: obs = [x], action = velocity, reward = −x².
/// struct Drift { x: Vec<f32> }
/// impl VecEnv for Drift {
///     fn num_envs(&self) -> usize { self.x.len() }
///     fn observation_size(&self) -> usize { 1 }
///     fn action_size(&self) -> usize { 1 }
///     fn reset(&mut self, obs: &mut [f32]) -> Result<(), PpoError> {
///         self.x.iter_mut().enumerate().for_each(|(i, x)| *x = i as f32 * 0.1 - 0.3);
///         obs.copy_from_slice(&self.x);
///         Ok(())
///     }
///     fn step(&mut self, a: &[f32], obs: &mut [f32], r: &mut [f32], done: &mut [bool], timeout: &mut [bool]) -> Result<(), PpoError> {
///         for i in 0..self.x.len() {
///             self.x[i] += 0.1 * a[i].clamp(-1.0, 1.0);
///             r[i] = -self.x[i] * self.x[i];
///             done[i] = self.x[i].abs() > 2.0;
///             timeout[i] = false;
///             if done[i] { self.x[i] = 0.0; }
///         }
///         obs.copy_from_slice(&self.x);
///         Ok(())
///     }
/// }
///
/// let mut config = TrainerConfig::default();
/// config.network.actor_input = ActorInput { history_frames: 0, proprio: 1, demo: 0, offset: 0 };
/// config.network.actor_hidden = vec![16];
/// config.network.critic_hidden = vec![16];
/// config.ppo.steps_per_env = 8;
/// let mut trainer = Trainer::new(config, Drift { x: vec![0.0; 8] })?;
/// let mut seen = Vec::new();
/// trainer.train(3, |s| {
///     seen.push(s.iteration);
///     ControlFlow::Continue(())
/// })?;
/// assert_eq!(seen, [1, 2, 3]);
/// assert_eq!(trainer.env_steps(), 3 * 8 * 8);
/// let mut policy = trainer.policy()?; // a `signbot::control::Policy`
/// # Ok::<(), PpoError>(())
/// ```
pub struct Trainer<E: VecEnv> {
    config: TrainerConfig,
    env: E,
    net: ActorCritic,
    adam: Adam,
    learning_rate: f64,
    rng: Rng,
    normalizer: Option<RewardNormalizer>,
    iteration: u64,
    env_steps: u64,
    wall_seconds: f64,
    episodes: VecDeque<(f64, f64)>,
    history: Vec<IterationStats>,
    rollout: Rollout,
}

impl<E: VecEnv> fmt::Debug for Trainer<E> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Trainer")
            .field("num_envs", &self.env.num_envs())
            .field("observation_size", &self.net.observation_size)
            .field("action_size", &self.net.action_size)
            .field("iteration", &self.iteration)
            .field("env_steps", &self.env_steps)
            .field("learning_rate", &self.learning_rate)
            .field("config", &self.config)
            .finish_non_exhaustive()
    }
}

fn check_env<E: VecEnv>(env: &E) -> Result<(usize, usize, usize), PpoError> {
    let (n, o, a) = (env.num_envs(), env.observation_size(), env.action_size());
    for (what, v) in [
        ("env.num_envs", n),
        ("env.observation_size", o),
        ("env.action_size", a),
    ] {
        if v == 0 {
            return Err(PpoError::config(what, v, "must be >= 1"));
        }
    }
    Ok((n, o, a))
}

impl<E: VecEnv> Trainer<E> {
    /// A new trainer with freshly initialized networks (weights from `config.seed`).
    pub fn new(config: TrainerConfig, env: E) -> Result<Self, PpoError> {
        let (n, o, a) = check_env(&env)?;
        config.validate(n, o)?;
        let mut rng = Rng::seed(config.seed);
        let net = ActorCritic::new(&config.network, o, a, &mut rng)?;
        let adam = {
            let params: Vec<&Var> = net.params().into_iter().map(|p| p.1).collect();
            Adam::new(
                &params,
                config.ppo.adam_beta1,
                config.ppo.adam_beta2,
                config.ppo.adam_eps,
            )?
        };
        let normalizer = config
            .ppo
            .reward_normalization
            .map(|c| RewardNormalizer::new(c, RunningMeanStd::default(), n));
        Ok(Self {
            learning_rate: config.ppo.learning_rate,
            episodes: VecDeque::with_capacity(config.episode_window),
            config,
            env,
            net,
            adam,
            rng,
            normalizer,
            iteration: 0,
            env_steps: 0,
            wall_seconds: 0.0,
            history: Vec::new(),
            rollout: Rollout::default(),
        })
    }

    /// The config.
    pub fn config(&self) -> &TrainerConfig {
        &self.config
    }

    /// Iterations done (including those before a resume).
    pub fn iteration(&self) -> u64 {
        self.iteration
    }

    /// Env steps done (all envs).
    pub fn env_steps(&self) -> u64 {
        self.env_steps
    }

    /// The current learning rate.
    pub fn learning_rate(&self) -> f64 {
        self.learning_rate
    }

    /// Every iteration's statistics so far (also those before a resume).
    pub fn history(&self) -> &[IterationStats] {
        &self.history
    }

    /// The environment.
    pub fn env(&self) -> &E {
        &self.env
    }

    /// The environment, mutably.
    pub fn env_mut(&mut self) -> &mut E {
        &mut self.env
    }

    /// Gives the environment back.
    pub fn into_env(self) -> E {
        self.env
    }

    /// Changes where outputs go (`None`: nothing is written), e.g. after a resume.
    pub fn set_log_dir(&mut self, log_dir: Option<PathBuf>) {
        self.config.log_dir = log_dir;
    }

    /// Changes the checkpoint interval (≥ 1).
    pub fn set_checkpoint_interval(&mut self, interval: u64) -> Result<(), PpoError> {
        if interval == 0 {
            return Err(PpoError::config("checkpoint_interval", 0, "must be >= 1"));
        }
        self.config.checkpoint_interval = interval;
        Ok(())
    }

    /// The current action std σ.
    pub fn action_std(&self) -> Result<Vec<f32>, PpoError> {
        values(&self.net.std()?)
    }

    /// The current policy's mean actions for a batch of observations (`k × observation_size`
    /// values in, `k × action_size` out), through the training network.
    pub fn act_mean(&self, obs: &[f32], actions: &mut [f32]) -> Result<(), PpoError> {
        let (o, a) = (self.net.observation_size, self.net.action_size);
        let k = obs.len() / o;
        if obs.len() != k * o || k == 0 {
            return Err(PpoError::Size {
                what: "observations (a multiple of the observation size)".into(),
                expected: o,
                got: obs.len(),
            });
        }
        if actions.len() != k * a {
            return Err(PpoError::Size {
                what: "actions".into(),
                expected: k * a,
                got: actions.len(),
            });
        }
        let t = Tensor::from_slice(obs, (k, o), &Device::Cpu)?;
        actions.copy_from_slice(&values(&self.net.actor_mean(&t)?)?);
        Ok(())
    }

    /// The current values V(s) for a batch of observations.
    pub fn value(&self, obs: &[f32]) -> Result<Vec<f32>, PpoError> {
        let o = self.net.observation_size;
        if obs.is_empty() || !obs.len().is_multiple_of(o) {
            return Err(PpoError::Size {
                what: "observations (a multiple of the observation size)".into(),
                expected: o,
                got: obs.len(),
            });
        }
        let t = Tensor::from_slice(obs, (obs.len() / o, o), &Device::Cpu)?;
        values(&self.net.value(&t)?)
    }

    /// The current policy (mean network, plain f32) for inference.
    pub fn policy(&self) -> Result<PpoPolicy, PpoError> {
        PpoPolicy::new(self.net.policy_weights()?)
    }

    /// Writes the current policy file (see [`crate::policy`]'s format).
    pub fn export_policy(&self, path: impl AsRef<Path>) -> Result<(), PpoError> {
        self.policy()?.save(path)
    }

    /// Trains `iterations` iterations (fewer if the callback breaks), calling `callback` after
    /// each. Resets the env first. With a `log_dir`: a checkpoint `model_<iteration>` every
    /// `checkpoint_interval` iterations and at the end, `training.csv` and `reward.png` every
    /// `curve_interval` iterations and at the end, and `policy.safetensors` at the end.
    pub fn train<F>(&mut self, iterations: u64, mut callback: F) -> Result<(), PpoError>
    where
        F: FnMut(&IterationStats) -> ControlFlow<()>,
    {
        let (n, o, a) = (
            self.env.num_envs(),
            self.net.observation_size,
            self.net.action_size,
        );
        if (self.env.observation_size(), self.env.action_size()) != (o, a) {
            return Err(PpoError::Size {
                what: "env observation size".into(),
                expected: o,
                got: self.env.observation_size(),
            });
        }
        if let Some(dir) = &self.config.log_dir {
            std::fs::create_dir_all(dir).map_err(|e| PpoError::io(dir, e))?;
        }
        let mut obs = vec![0f32; n * o];
        self.env.reset(&mut obs)?;
        check_finite(&obs, "observation", o, self.iteration + 1)?;
        if let Some(nm) = &mut self.normalizer {
            nm.restart_episodes();
        }
        let mut episode = vec![(0f64, 0f64); n];
        let mut last_saved = None;
        let mut done_any = false;
        for _ in 0..iterations {
            let stats = self.iterate(&mut obs, &mut episode)?;
            done_any = true;
            let it = stats.iteration;
            self.history.push(stats);
            let flow = callback(self.history.last().expect("just pushed"));
            let stop = flow.is_break();
            if let Some(dir) = self.config.log_dir.clone() {
                if it % self.config.checkpoint_interval == 0 {
                    self.save(dir.join(format!("model_{it}")))?;
                    last_saved = Some(it);
                }
                if it % self.config.curve_interval == 0 || last_saved == Some(it) {
                    self.write_curves(&dir)?;
                }
            }
            if stop {
                break;
            }
        }
        if let (Some(dir), true) = (self.config.log_dir.clone(), done_any) {
            if last_saved != Some(self.iteration) {
                self.save(dir.join(format!("model_{}", self.iteration)))?;
            }
            self.write_curves(&dir)?;
            self.export_policy(dir.join("policy.safetensors"))?;
        }
        Ok(())
    }

    fn write_curves(&self, dir: &Path) -> Result<(), PpoError> {
        crate::curve::write_csv(&dir.join("training.csv"), &self.history)?;
        crate::curve::write_reward_plot(&dir.join("reward.png"), &self.history)
    }

    /// One rollout + update.
    fn iterate(
        &mut self,
        obs: &mut Vec<f32>,
        episode: &mut [(f64, f64)],
    ) -> Result<IterationStats, PpoError> {
        self.iteration += 1;
        let it = self.iteration;
        let start = Instant::now();
        let (n, o, a) = (
            self.env.num_envs(),
            self.net.observation_size,
            self.net.action_size,
        );
        let steps = self.config.ppo.steps_per_env;
        let gamma = self.config.ppo.gamma;
        let std = values(&self.net.std()?)?;
        if let Some(j) = std.iter().position(|s| !(s.is_finite() && *s > 0.0)) {
            return Err(PpoError::InvalidStd {
                iteration: it,
                action: j,
                value: std[j],
            });
        }
        let log_std_sum: f64 = std.iter().map(|s| (*s as f64).ln()).sum();
        let r = &mut self.rollout;
        r.obs.resize(steps * n * o, 0.0);
        r.actions.resize(steps * n * a, 0.0);
        r.means.resize(steps * n * a, 0.0);
        r.log_probs.resize(steps * n, 0.0);
        r.values.resize(steps * n, 0.0);
        r.rewards.resize(steps * n, 0.0);
        r.dones.resize(steps * n, false);
        r.timeouts.resize(steps * n, false);
        let mut next_obs = vec![0f32; n * o];
        let mut rewards = vec![0f32; n];
        let mut dones = vec![false; n];
        let mut timeouts = vec![false; n];
        let mut reward_sum = 0f64;
        let mut finished = 0usize;
        for t in 0..steps {
            let (so, sa, s1) = (t * n * o, t * n * a, t * n);
            r.obs[so..so + n * o].copy_from_slice(obs);
            let x = Tensor::from_slice(&r.obs[so..so + n * o], (n, o), &Device::Cpu)?;
            let mean = values(&self.net.actor_mean(&x)?.detach())?;
            for e in 0..n {
                let mut lp = 0f64;
                for (j, &s) in std.iter().enumerate() {
                    let eps = self.rng.normal();
                    let i = e * a + j;
                    let act = mean[i] + s * eps as f32;
                    r.actions[sa + i] = act;
                    let z = (act - mean[i]) as f64 / s as f64;
                    lp += -0.5 * z * z;
                }
                r.log_probs[s1 + e] =
                    (lp - log_std_sum - 0.5 * a as f64 * crate::ppo::LN_2PI) as f32;
            }
            r.means[sa..sa + n * a].copy_from_slice(&mean);
            self.env.step(
                &r.actions[sa..sa + n * a],
                &mut next_obs,
                &mut rewards,
                &mut dones,
                &mut timeouts,
            )?;
            check_finite(&next_obs, "observation", o, it)?;
            check_finite(&rewards, "reward", 1, it)?;
            for e in 0..n {
                reward_sum += rewards[e] as f64;
                episode[e].0 += rewards[e] as f64;
                episode[e].1 += 1.0;
                if dones[e] {
                    if self.episodes.len() == self.config.episode_window {
                        self.episodes.pop_front();
                    }
                    self.episodes.push_back(episode[e]);
                    episode[e] = (0.0, 0.0);
                    finished += 1;
                }
            }
            if let Some(nm) = &mut self.normalizer {
                nm.normalize(&mut rewards, &dones, gamma);
            }
            r.rewards[s1..s1 + n].copy_from_slice(&rewards);
            r.dones[s1..s1 + n].copy_from_slice(&dones);
            r.timeouts[s1..s1 + n].copy_from_slice(&timeouts);
            std::mem::swap(obs, &mut next_obs);
        }
        // The critic does not change during the rollout, so V(s_t) of every step and of the last
        // observation come from one batched forward pass after it rather than `steps` small ones
        // on the env step's critical path (issue 22, goal 3: a small batch costs candle's
        // per-op overhead, not arithmetic). Same values as per step, up to the kernel's order of
        // summation.
        let mut critic_input = Vec::with_capacity((steps + 1) * n * o);
        critic_input.extend_from_slice(&r.obs);
        critic_input.extend_from_slice(obs);
        let mut all_values = values(
            &self
                .net
                .value(&batch(critic_input, (steps + 1) * n, o)?)?
                .detach(),
        )?;
        let last_values = all_values.split_off(steps * n);
        r.values.copy_from_slice(&all_values);
        // The timeouts' bootstrap needs V(s_t): after normalization, as per step before.
        gae::bootstrap_timeouts(&mut r.rewards, &r.values, &r.timeouts, gamma);
        let (mut adv, returns) = gae::gae(
            &r.rewards,
            &r.values,
            &r.dones,
            &last_values,
            gamma,
            self.config.ppo.lambda,
        );
        gae::normalize(&mut adv);
        let collection = start.elapsed().as_secs_f64();
        self.env_steps += (steps * n) as u64;

        let learn_start = Instant::now();
        let u = self.update(&adv, &returns, &std)?;
        let learning = learn_start.elapsed().as_secs_f64();
        let total = collection + learning;
        self.wall_seconds += total;
        let (mean_r, mean_l) = if self.episodes.is_empty() {
            (None, None)
        } else {
            let k = self.episodes.len() as f64;
            (
                Some(self.episodes.iter().map(|e| e.0).sum::<f64>() / k),
                Some(self.episodes.iter().map(|e| e.1).sum::<f64>() / k),
            )
        };
        let new_std = values(&self.net.std()?)?;
        Ok(IterationStats {
            iteration: it,
            env_steps: self.env_steps,
            mean_episode_reward: mean_r,
            mean_episode_length: mean_l,
            episodes: finished,
            mean_step_reward: reward_sum / (steps * n) as f64,
            policy_loss: u.policy_loss,
            value_loss: u.value_loss,
            entropy: u.entropy,
            kl: u.kl,
            learning_rate: self.learning_rate,
            action_std: new_std.iter().map(|&s| s as f64).sum::<f64>() / a as f64,
            grad_norm: u.grad_norm,
            steps_per_second: (steps * n) as f64 / total.max(1e-12),
            collection_seconds: collection,
            learning_seconds: learning,
            wall_seconds: self.wall_seconds,
        })
    }

    /// `epochs × minibatches` PPO steps on the rollout.
    fn update(
        &mut self,
        adv: &[f32],
        returns: &[f32],
        old_std: &[f32],
    ) -> Result<UpdateStats, PpoError> {
        let it = self.iteration;
        let p = self.config.ppo.clone();
        let (o, a) = (self.net.observation_size, self.net.action_size);
        let total = self.rollout.values.len();
        let mb = total / p.minibatches;
        let mut perm: Vec<usize> = (0..total).collect();
        let params: Vec<&Var> = self.net.params().into_iter().map(|x| x.1).collect();
        let mut acc = UpdateStats::default();
        let mut count = 0usize;
        let r = &self.rollout;
        // rsl_rl: a fresh permutation per epoch, `minibatches` slices of total / minibatches
        // samples (a remainder, if any, sits out that epoch).
        for _ in 0..p.epochs {
            self.rng.shuffle(&mut perm);
            for k in 0..p.minibatches {
                let idx = &perm[k * mb..(k + 1) * mb];
                let rows = |v: &[f32], w: usize| -> Vec<f32> {
                    let mut out = Vec::with_capacity(mb * w);
                    for &i in idx {
                        out.extend_from_slice(&v[i * w..(i + 1) * w]);
                    }
                    out
                };
                let (obs_b, act_b, mean_b) =
                    (rows(&r.obs, o), rows(&r.actions, a), rows(&r.means, a));
                let pick = |v: &[f32]| -> Vec<f32> { idx.iter().map(|&i| v[i]).collect() };
                let x = batch(obs_b, mb, o)?;
                let mean = self.net.actor_mean(&x)?;
                let std = self.net.std()?;
                let kl_value = kl(&mean_b, old_std, &values(&mean)?, &values(&std)?);
                if matches!(p.schedule, LrSchedule::Adaptive { .. }) {
                    self.learning_rate =
                        adapt_learning_rate(self.learning_rate, kl_value, &p.schedule);
                }
                let lp = log_prob(&mean, &std, &batch(act_b, mb, a)?)?;
                let ent = entropy(&std)?;
                let sur = surrogate_loss(
                    &lp,
                    &vector(pick(&r.log_probs))?,
                    &vector(pick(adv))?,
                    p.clip,
                )?;
                let v = self.net.value(&x)?;
                let vl = value_loss(
                    &v,
                    &vector(pick(&r.values))?,
                    &vector(pick(returns))?,
                    p.clip,
                    p.clipped_value_loss,
                )?;
                let loss = ((&sur + (&vl * p.value_coef)?)? - (&ent * p.entropy_coef)?)?;
                let terms = [
                    ("policy loss", &sur),
                    ("value loss", &vl),
                    ("entropy", &ent),
                    ("loss", &loss),
                ];
                let mut got = [0f64; 4];
                for (g, (name, t)) in got.iter_mut().zip(terms) {
                    *g = t.to_scalar::<f32>()? as f64;
                    if !g.is_finite() {
                        return Err(PpoError::NonFiniteLoss {
                            iteration: it,
                            term: name.into(),
                            value: *g,
                        });
                    }
                }
                let grads = loss.backward()?;
                let (norm, scale) = grad_norm(&grads, &params, p.max_grad_norm)?;
                if !norm.is_finite() {
                    return Err(PpoError::NonFiniteLoss {
                        iteration: it,
                        term: "gradient norm".into(),
                        value: norm,
                    });
                }
                self.adam.step(&params, &grads, self.learning_rate, scale)?;
                acc.policy_loss += got[0];
                acc.value_loss += got[1];
                acc.entropy += got[2];
                acc.kl += kl_value;
                acc.grad_norm += norm;
                count += 1;
            }
        }
        let c = count as f64;
        Ok(UpdateStats {
            policy_loss: acc.policy_loss / c,
            value_loss: acc.value_loss / c,
            entropy: acc.entropy / c,
            kl: acc.kl / c,
            grad_norm: acc.grad_norm / c,
        })
    }

    /// Writes a checkpoint: `<path>.safetensors` (every parameter and Adam's two moments, f32) and
    /// `<path>.json` (config, iteration, learning rate, Adam's step, RNG state, reward statistics,
    /// episode window and the curve so far), each atomically. `path`'s extension is replaced.
    pub fn save(&self, path: impl AsRef<Path>) -> Result<(), PpoError> {
        let (tensors_path, json_path) = checkpoint_paths(path.as_ref());
        let params = self.net.params();
        let mut data: Vec<(String, Vec<usize>, Vec<f32>)> = Vec::with_capacity(params.len() * 3);
        for ((name, var), (m, v)) in params.iter().zip(&self.adam.moments) {
            data.push((name.clone(), var.dims().to_vec(), values(var.as_tensor())?));
            data.push((format!("adam.m.{name}"), var.dims().to_vec(), values(m)?));
            data.push((format!("adam.v.{name}"), var.dims().to_vec(), values(v)?));
        }
        let named: Vec<NamedTensor<'_>> = data
            .iter()
            .map(|(n, s, d)| NamedTensor {
                name: n.clone(),
                shape: s.clone(),
                data: d,
            })
            .collect();
        let meta = HashMap::from([("format".to_string(), CHECKPOINT_FORMAT.to_string())]);
        write_safetensors(&tensors_path, &named, meta)?;
        let json = CheckpointMeta {
            format: CHECKPOINT_FORMAT.into(),
            version: CHECKPOINT_VERSION,
            config: self.config.clone(),
            num_envs: self.env.num_envs(),
            observation_size: self.net.observation_size,
            action_size: self.net.action_size,
            iteration: self.iteration,
            env_steps: self.env_steps,
            wall_seconds: self.wall_seconds,
            learning_rate: self.learning_rate,
            adam_step: self.adam.step,
            rng: self.rng.clone(),
            reward_stats: self.normalizer.as_ref().map(|n| n.stats.clone()),
            episodes: self.episodes.iter().copied().collect(),
            parameters: params.iter().map(|p| p.0.clone()).collect(),
            history: self.history.clone(),
        };
        let text = serde_json::to_vec_pretty(&json)
            .map_err(|e| PpoError::format(&json_path, e.to_string()))?;
        write_atomic(&json_path, &text)
    }

    /// Resumes from a checkpoint written by [`save`](Self::save) (`path` with or without its
    /// extension), with the saved config, on `env` (which must have the saved sizes). The next
    /// [`train`](Self::train) resets `env` and continues the iteration count, the RNG stream, the
    /// learning rate, Adam's moments, the reward statistics and the curve.
    pub fn resume(path: impl AsRef<Path>, env: E) -> Result<Self, PpoError> {
        let (tensors_path, json_path) = checkpoint_paths(path.as_ref());
        let text = std::fs::read(&json_path).map_err(|e| PpoError::io(&json_path, e))?;
        let meta: CheckpointMeta = serde_json::from_slice(&text)
            .map_err(|e| PpoError::format(&json_path, format!("not a checkpoint: {e}")))?;
        if meta.format != CHECKPOINT_FORMAT || meta.version != CHECKPOINT_VERSION {
            return Err(PpoError::format(&json_path, format!("format {} version {}, expected {CHECKPOINT_FORMAT} version {CHECKPOINT_VERSION}", meta.format, meta.version)));
        }
        let (_, o, a) = check_env(&env)?;
        for (what, expected, got) in [
            ("observation size", meta.observation_size, o),
            ("action size", meta.action_size, a),
        ] {
            if expected != got {
                return Err(PpoError::Size {
                    what: format!("env {what} (checkpoint {})", json_path.display()),
                    expected,
                    got,
                });
            }
        }
        let mut t = Trainer::new(meta.config.clone(), env)?;
        let (mut tensors, tmeta) = read_safetensors(&tensors_path)?;
        if tmeta.get("format").map(String::as_str) != Some(CHECKPOINT_FORMAT) {
            return Err(PpoError::format(
                &tensors_path,
                "not a signbot-ppo checkpoint (metadata 'format')",
            ));
        }
        let names: Vec<String> = t.net.params().iter().map(|p| p.0.clone()).collect();
        if names != meta.parameters {
            return Err(PpoError::format(
                &json_path,
                format!(
                    "parameters {:?} do not match the network's {:?}",
                    meta.parameters, names
                ),
            ));
        }
        for (i, (name, var)) in t.net.params().into_iter().enumerate() {
            let dims = var.dims().to_vec();
            let load = |tensors: &mut HashMap<_, _>, key: &str| -> Result<Tensor, PpoError> {
                Ok(Tensor::from_vec(
                    take_tensor(&tensors_path, tensors, key, &dims)?,
                    dims.as_slice(),
                    &Device::Cpu,
                )?)
            };
            var.set(&load(&mut tensors, &name)?)?;
            t.adam.moments[i] = (
                load(&mut tensors, &format!("adam.m.{name}"))?,
                load(&mut tensors, &format!("adam.v.{name}"))?,
            );
        }
        if let Some(extra) = tensors.keys().next() {
            return Err(PpoError::format(
                &tensors_path,
                format!("unexpected tensor '{extra}'"),
            ));
        }
        t.adam.step = meta.adam_step;
        t.learning_rate = meta.learning_rate;
        t.rng = meta.rng;
        t.iteration = meta.iteration;
        t.env_steps = meta.env_steps;
        t.wall_seconds = meta.wall_seconds;
        t.episodes = meta.episodes.into_iter().collect();
        t.history = meta.history;
        if let (Some(nm), Some(stats)) = (&mut t.normalizer, meta.reward_stats) {
            nm.stats = stats;
        }
        Ok(t)
    }
}

#[derive(Debug, Default)]
struct UpdateStats {
    policy_loss: f64,
    value_loss: f64,
    entropy: f64,
    kl: f64,
    grad_norm: f64,
}

fn checkpoint_paths(path: &Path) -> (PathBuf, PathBuf) {
    (
        path.with_extension("safetensors"),
        path.with_extension("json"),
    )
}

fn check_finite(v: &[f32], what: &str, per_env: usize, iteration: u64) -> Result<(), PpoError> {
    match v.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(i) => Err(PpoError::NonFiniteEnvData {
            iteration,
            what: if per_env > 1 {
                format!("{what} {}", i % per_env)
            } else {
                what.to_owned()
            },
            env: i / per_env,
            value: v[i],
        }),
    }
}
