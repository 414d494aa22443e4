//! The environment interface of the trainer, kept outside the training code so that an
//! environment (e.g. [`crate::sim_env::SimVecEnv`]) builds without the `train` feature.

use crate::PpoError;

/// A batch of environments stepped together (simulated robots, a toy task, …).
///
/// Buffers are env-major: env `i`'s observation is `obs[i·observation_size ..][..observation_size]`,
/// its action `actions[i·action_size ..][..action_size]`.
pub trait VecEnv: Send {
    /// Number of environments.
    fn num_envs(&self) -> usize;
    /// Size of one observation (the full observation: the critic's input).
    fn observation_size(&self) -> usize;
    /// Size of one action.
    fn action_size(&self) -> usize;
    /// Resets every env; writes num_envs × observation_size observations.
    fn reset(&mut self, obs: &mut [f32]) -> Result<(), PpoError>;
    /// Applies one action per env (num_envs × action_size), advances one policy step; writes the next
    /// observations (for envs that ended: the first observation of their new episode — envs auto-reset),
    /// rewards, dones (episode ended for any reason) and timeouts (ended by time limit: bootstrap).
    fn step(
        &mut self,
        actions: &[f32],
        obs: &mut [f32],
        rewards: &mut [f32],
        dones: &mut [bool],
        timeouts: &mut [bool],
    ) -> Result<(), PpoError>;
}
