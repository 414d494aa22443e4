//! The H1 scenarios of `h1_vs_native.rs`, shared with the rapier driver `rapier_h1.rs` (built by
//! `scripts/bench_mujoco_vs_native.sh`), so that both backends run exactly the same worlds.

use std::time::Instant;

use signbot_core::embodiment::EmbodimentSpec;
use signbot_core::sim::{Command, SimError, World, WorldSpec};

/// The two ways H1 (55 DoF) is kept in a steady regime.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Scenario {
    /// Bolted down by its pelvis, no ground: PD holds the default pose indefinitely (the soft
    /// servos sag a little under gravity and settle), so every step costs the same; no contacts,
    /// so it is the dynamics, the solver and the backend's per-step work alone. Reset every 5 s.
    Fixed,
    /// Floating on the ground (the embodiment's world), reset every 1 s: constant PD targets
    /// cannot keep H1 up for longer (it topples after about a second, see the backend's README),
    /// so each second is the same drop onto the feet and settle, with foot contacts.
    Floating,
}

impl Scenario {
    pub(crate) const ALL: [Self; 2] = [Self::Fixed, Self::Floating];

    pub(crate) fn name(self) -> &'static str {
        match self {
            Self::Fixed => "fixed",
            Self::Floating => "floating",
        }
    }

    pub(crate) fn parse(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|s| s.name() == name)
    }

    /// The world of the scenario.
    pub(crate) fn spec(self, e: &EmbodimentSpec) -> WorldSpec {
        let spec = WorldSpec::for_embodiment(e);
        match self {
            Self::Floating => spec,
            Self::Fixed => {
                let mut spec = spec.without_ground();
                spec.floating_base = false;
                spec.initial_q = e.default_pose().to_vec();
                spec.initial_v = vec![0.0; e.model().dof()];
                spec
            }
        }
    }

    /// Steps between two resets.
    pub(crate) fn reset_every(self, dt: f64) -> usize {
        let seconds = match self {
            Self::Fixed => 5.0,
            Self::Floating => 1.0,
        };
        (seconds / dt).round() as usize
    }
}

/// Puts the world at the spec's initial state and commands PD to the default pose.
pub(crate) fn restart(
    world: &mut dyn World,
    spec: &WorldSpec,
    targets: &[f64],
) -> Result<(), SimError> {
    world.reset(&spec.initial_q, &spec.initial_v)?;
    world.command(Command::Pd {
        targets,
        feedforward: None,
    })
}

/// Runs `steps` steps from the initial state, restarting every `reset_every` steps, and returns
/// the steps per second of the loop (wall clock). `after_step` sees the world after every step.
pub(crate) fn run(
    world: &mut dyn World,
    spec: &WorldSpec,
    targets: &[f64],
    steps: usize,
    reset_every: usize,
    mut after_step: impl FnMut(&dyn World),
) -> Result<f64, SimError> {
    restart(world, spec, targets)?;
    let start = Instant::now();
    for i in 0..steps {
        if i > 0 && i % reset_every == 0 {
            restart(world, spec, targets)?;
        }
        world.step()?;
        after_step(world);
    }
    Ok(steps as f64 / start.elapsed().as_secs_f64())
}

/// The median of `values`.
pub(crate) fn median(values: &[f64]) -> f64 {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}
