//! `signbot-ppo`: a PPO trainer with SignBot's settings (paper §IV-B, Table B.2; rsl_rl's `PPO`
//! and `OnPolicyRunner` as forked by ExBody/SignBot), for any [`VecEnv`].
//!
//! * Networks ([`NetworkConfig`], ELU everywhere, no output squashing): the actor encodes each
//!   of the `history_frames` previous proprioception frames with a shared MLP
//!   (133 → 128 → 16), merges the concatenation (4 × 16 → 16) and feeds
//!   `[features, proprio, demo]` (16 + 133 + 98) to an MLP [512, 256, 128] → actions; a
//!   learned state-independent std (init 1.0); the critic is an MLP [512, 256, 128] on the full
//!   observation (or its first k values). [`ActorInput`] places the slices; `history_frames = 0`
//!   gives a plain MLP actor.
//! * PPO ([`PpoConfig`]): 24 steps per env per iteration, 5 epochs × 4 minibatches, clip 0.2,
//!   γ 0.99, λ 0.95, GAE with dones, time-outs bootstrapped (r += γ·V(s)), advantages normalized
//!   over the rollout, clipped value loss (coefficient 1.0), entropy bonus (default 0.01;
//!   SignBot 0.005), Adam 2e-4 with rsl_rl's adaptive-KL schedule (desired 0.01, ×/÷1.5,
//!   [1e-5, 1e-2]), global gradient-norm clip 1.0, optional reward normalization
//!   ([`RewardNormalization`]), one seeded RNG for everything.
//! * Left out on purpose: SignBot's state estimator, privileged encoder and DAgger-style history
//!   adaptation. SignBot's actor reads none of their outputs (SignBot's `actor_critic_mimic.py`:
//!   the estimated slot is always 0 and the latents are ignored), so they cannot change the
//!   trained policy.
//! * Cargo feature `train` (off by default): the trainer and everything it needs (candle, the
//!   curve's plot). Without it the crate is the runtime half — [`PpoPolicy`], the lower-body
//!   files, the simulated environment — which is what running a shipped policy needs (issue 22:
//!   a first build without candle's 40 crates).
//! * `Trainer` (feature `train`): `new`, `train(iterations, callback)` with `IterationStats` per iteration,
//!   checkpoints (`save`/`resume`: safetensors with every parameter and Adam's moments + JSON),
//!   `training.csv` and `reward.png`, all written atomically. Nothing is printed.
//! * [`remote_env`]: rollouts on remote workers (`signbot train --ray`): [`remote_env::RemoteVecEnv`]
//!   is a [`VecEnv`] whose environments are [`sim_env::SimVecEnv`] batches in other processes
//!   or machines (Ray actors), reached over TCP, and [`remote_env::serve_worker`] the worker's
//!   loop; W workers of E environments train bit for bit as one local env of W·E.
//! * [`PpoPolicy`]: the exported mean network in one self-describing safetensors file, run with
//!   a plain f32 forward pass (no autodiff at run time); it implements
//!   [`signbot::control::policy::Policy`], and [`PpoPolicy::weights`] exposes the layers (e.g. for ONNX).
//!
//! # Why candle (and not burn)
//! * Build: candle-core alone (no default features, so no CUDA/Metal/MKL/Accelerate) builds
//!   from clean in ≈ 2.5 min in debug on this 2-core machine (candle-core itself ≈ 19 s of it,
//!   the rest gemm/half/safetensors/tokenizers/rayon); burn with its ndarray backend and autodiff
//!   is several times more crates (burn-core, burn-tensor, burn-autodiff, burn-ndarray, ndarray,
//!   their macros).
//! * API: tensors with reverse-mode autodiff on `Var`s and a `GradStore` we can read, scale
//!   (gradient clipping) and feed to our own Adam, whose moments we checkpoint; burn's
//!   optimizer records and module derive would do the same with more ceremony.
//! * CPU speed: candle's f32 matmul is the `gemm` crate (SIMD, multi-threaded), what a
//!   [2211 → 512 → 256 → 128] MLP on 24 576-row minibatches spends its time in.
//! * candle-nn is not used: its layer initializers draw from an unseeded thread RNG and its
//!   optimizers keep their state private (no checkpoint), so layers, PyTorch-style
//!   initialization and Adam are written here on candle-core (a few dozen lines).

#![warn(missing_docs)]

mod config;
#[cfg(feature = "train")]
mod curve;
mod error;
#[cfg(feature = "train")]
mod gae;
mod io;
pub mod lower_body;
#[cfg(feature = "train")]
mod network;
#[cfg(feature = "train")]
mod normalizer;
pub mod policy;
#[cfg(feature = "train")]
mod ppo;
pub mod remote_env;
#[cfg(feature = "train")]
mod rng;
pub mod sim_env;
#[cfg(feature = "train")]
mod trainer;
mod vec_env;

pub use config::{
    ActorInput, LrSchedule, NetworkConfig, PpoConfig, RewardNormalization, StdParam, TrainerConfig,
};
pub use error::PpoError;
pub use lower_body::{load_lower_body, LowerBodyFile, LOWER_BODY_FILE};
pub use policy::{Activation, Layer, PolicySpec, PolicyWeights, PpoPolicy};
#[cfg(feature = "train")]
pub use trainer::{IterationStats, Trainer};
pub use vec_env::VecEnv;
