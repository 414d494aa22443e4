//! # signbot-rl
//!
//! The reinforcement-learning environment of SignBot's lower body (paper §IV-B): an episode that
//! steps a world at physics rate under a [`DecoupledController`](signbot_control::DecoupledController)
//! and scores it ([`episode`]), the reward terms ([`reward`]) and the domain randomization and
//! pushes ([`randomize`]).

#![warn(missing_docs)]

pub mod episode;
pub mod randomize;
pub mod reward;
