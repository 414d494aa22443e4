//! A backend plugin that panics on purpose, for `sdk/plugin/tests/plugin_panics.rs`.
//!
//! Its worlds panic in the call named by the spec option `panic_in` (`create_world`, `reset`,
//! `command`, `step`, `push`, `set_dynamics` or `link_poses`) with the text
//! `deliberate panic in <call>`; every other call works (one unit-mass joint, q̈ = τ).
//! With the environment variable `SIGNBOT_TEST_ABORT_IN=<call>` it aborts the process there
//! instead, as a C library's error handler would (the conformance suite must survive that).

#![warn(missing_docs)]

use signbot_core::sim::{
    Command, DynamicsParams, PhysicsBackend, Pose, RobotState, SimError, World, WorldDims,
    WorldSpec,
};

/// The panicking backend.
#[derive(Debug, Default)]
pub struct PanickingBackend;

impl PhysicsBackend for PanickingBackend {
    fn name(&self) -> &str {
        "panicking"
    }

    fn create_world(&self, spec: &WorldSpec) -> Result<Box<dyn World>, SimError> {
        quiet_panics();
        let panic_in = spec
            .options
            .get("panic_in")
            .and_then(|v| v.as_str())
            .unwrap_or_default()
            .to_owned();
        let world = PanickingWorld {
            panic_in,
            dt: spec.dt,
            tau: 0.0,
            state: RobotState::zeros(1, 1, 1, 0),
        };
        world.maybe_panic("create_world");
        Ok(Box::new(world))
    }
}

/// Prints this plugin's (expected) panics as one line each, without a backtrace. The hook is the
/// plugin's own: a `cdylib` carries its own copy of std, so the host's hook is untouched.
fn quiet_panics() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        std::panic::set_hook(Box::new(|info| {
            eprintln!("signbot-test-plugin-panicking (expected): {info}");
        }));
    });
}

/// One unit-mass joint that panics in the call named by `panic_in`.
#[derive(Debug)]
struct PanickingWorld {
    panic_in: String,
    dt: f64,
    tau: f64,
    state: RobotState,
}

impl PanickingWorld {
    fn maybe_panic(&self, call: &str) {
        if std::env::var("SIGNBOT_TEST_ABORT_IN").is_ok_and(|c| c == call) {
            eprintln!("signbot-test-plugin-panicking: aborting in {call} (SIGNBOT_TEST_ABORT_IN)");
            std::process::abort();
        }
        if self.panic_in == call {
            panic!("deliberate panic in {call}");
        }
    }
}

impl World for PanickingWorld {
    fn dims(&self) -> WorldDims {
        WorldDims {
            nq: 1,
            nv: 1,
            dof: 1,
            contacts: 0,
            links: 1,
        }
    }

    fn reset(&mut self, q: &[f64], v: &[f64]) -> Result<(), SimError> {
        self.maybe_panic("reset");
        self.state = RobotState::zeros(1, 1, 1, 0);
        self.state.q.copy_from_slice(q);
        self.state.v.copy_from_slice(v);
        self.tau = 0.0;
        Ok(())
    }

    fn command(&mut self, command: Command<'_>) -> Result<(), SimError> {
        self.maybe_panic("command");
        self.tau = match command {
            Command::Torque(tau) => tau[0],
            Command::Pd { .. } => {
                return Err(SimError::Unsupported {
                    backend: "panicking".into(),
                    what: "pd commands".into(),
                })
            }
        };
        Ok(())
    }

    fn step(&mut self) -> Result<(), SimError> {
        self.maybe_panic("step");
        let s = &mut self.state;
        s.q[0] += s.v[0] * self.dt + 0.5 * self.tau * self.dt * self.dt;
        s.v[0] += self.tau * self.dt;
        s.tau[0] = self.tau;
        s.time += self.dt;
        Ok(())
    }

    fn state(&self) -> &RobotState {
        &self.state
    }

    fn push(&mut self, _delta: [f64; 3]) -> Result<(), SimError> {
        self.maybe_panic("push");
        Ok(())
    }

    fn set_dynamics(&mut self, _params: &DynamicsParams) -> Result<(), SimError> {
        self.maybe_panic("set_dynamics");
        Ok(())
    }

    fn link_poses(&self, out: &mut [Pose]) -> Result<(), SimError> {
        self.maybe_panic("link_poses");
        for p in out {
            *p = Pose {
                position: [0.0; 3],
                orientation_xyzw: [0.0, 0.0, 0.0, 1.0],
            };
        }
        Ok(())
    }
}

signbot_plugin::export_backend!(
    "panicking",
    env!("CARGO_PKG_VERSION"),
    PanickingBackend::default
);
