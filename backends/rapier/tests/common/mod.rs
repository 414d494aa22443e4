//! Helpers shared by the integration tests (those shared with the MuJoCo backend's tests live in
//! `signbot_testing`).
#![allow(dead_code, unreachable_pub, unused_imports)]

use signbot_core::sim::World;
pub use signbot_testing::{box_urdf, pendulum_urdf, repository_embodiment};

/// Steps `n` times, panicking with the step number on error.
pub fn run(world: &mut dyn World, n: usize) {
    for i in 0..n {
        world.step().unwrap_or_else(|e| panic!("step {i}: {e}"));
    }
}
