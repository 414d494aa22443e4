//! Trainer throughput at SignBot's sizes (2211 observations, 11 actions, default networks and
//! PPO settings) on a synthetic environment whose step costs next to nothing, so the figures are
//! the trainer's own cost per iteration (rollout inference + 5 × 4 minibatch updates).
//!
//! `cargo run --release -p signbot-ppo --example signbot_sizes -- [envs] [iterations] [critic_inputs]`
//! (`critic_inputs` 763 drops SignBot's 1448 always-zero critic inputs: 3 privileged
//! explicit + 115 privileged latent + 1330 zeroed history).

use std::ops::ControlFlow;

use signbot_ppo::{PpoError, Trainer, TrainerConfig, VecEnv};

/// Observations drift with the actions; reward = −‖a‖²/11; episodes time out after 100 steps.
struct Synthetic {
    n: usize,
    obs: Vec<f32>,
    t: Vec<u32>,
}

const OBS: usize = 2211;
const ACT: usize = 11;

impl VecEnv for Synthetic {
    fn num_envs(&self) -> usize {
        self.n
    }
    fn observation_size(&self) -> usize {
        OBS
    }
    fn action_size(&self) -> usize {
        ACT
    }
    fn reset(&mut self, obs: &mut [f32]) -> Result<(), PpoError> {
        for (i, v) in self.obs.iter_mut().enumerate() {
            // SignBot's layout: the last 1448 values are always zero.
            *v = if i % OBS < 763 {
                ((i * 31 % 97) as f32 / 97.0) - 0.5
            } else {
                0.0
            };
        }
        obs.copy_from_slice(&self.obs);
        self.t.fill(0);
        Ok(())
    }
    fn step(
        &mut self,
        actions: &[f32],
        obs: &mut [f32],
        rewards: &mut [f32],
        dones: &mut [bool],
        timeouts: &mut [bool],
    ) -> Result<(), PpoError> {
        for e in 0..self.n {
            let a = &actions[e * ACT..(e + 1) * ACT];
            let o = &mut self.obs[e * OBS..(e + 1) * OBS];
            for (k, v) in o[..763].iter_mut().enumerate() {
                *v = 0.95 * *v + 0.05 * a[k % ACT].clamp(-1.0, 1.0);
            }
            rewards[e] = -a.iter().map(|x| x * x).sum::<f32>() / ACT as f32;
            self.t[e] += 1;
            timeouts[e] = self.t[e] >= 100;
            dones[e] = timeouts[e];
            if dones[e] {
                self.t[e] = 0;
            }
        }
        obs.copy_from_slice(&self.obs);
        Ok(())
    }
}

fn main() -> Result<(), PpoError> {
    let mut args = std::env::args().skip(1);
    let envs: usize = args.next().and_then(|a| a.parse().ok()).unwrap_or(64);
    let iterations: u64 = args.next().and_then(|a| a.parse().ok()).unwrap_or(3);
    let env = Synthetic {
        n: envs,
        obs: vec![0.0; envs * OBS],
        t: vec![0; envs],
    };
    let mut config = TrainerConfig::default();
    config.network.critic_inputs = args.next().and_then(|a| a.parse().ok());
    let critic = config.network.critic_size(OBS);
    let mut trainer = Trainer::new(config, env)?;
    println!("{envs} envs × 24 steps, SignBot networks (actor 247→512→256→128→11 with the 4×133 history encoder, critic {critic}→512→256→128→1)");
    trainer.train(iterations, |s| {
        println!(
            "iteration {}: rollout {:.3} s, update {:.3} s, {:.0} env steps/s, policy loss {:.4}, value loss {:.4}, KL {:.4}, lr {:.2e}",
            s.iteration, s.collection_seconds, s.learning_seconds, s.steps_per_second, s.policy_loss, s.value_loss, s.kl, s.learning_rate
        );
        ControlFlow::Continue(())
    })?;
    Ok(())
}
