//! A Rust plugin that panics in a call is an error in the host, not an abort: the host gets
//! `SimError::Backend` with the panic's text, and the process (and the plugin's other worlds) go
//! on working.
//!
//! The plugin is the workspace member `sdk/plugin/tests/plugins/panicking` (package
//! `signbot-test-plugin-panicking`), built here with `cargo build` in this test's profile; its
//! worlds panic in the call named by the spec option `panic_in`.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use signbot_core::sim::{
    Actuator, Command, DynamicsParams, PhysicsBackend, Pose, SimError, World, WorldSpec,
};
use signbot_plugin::{DynBackend, Plugin};

const PACKAGE: &str = "signbot-test-plugin-panicking";

/// Builds the panicking plugin (debug or release, as this test) and returns its library.
fn library() -> &'static Path {
    static LIBRARY: OnceLock<PathBuf> = OnceLock::new();
    LIBRARY.get_or_init(|| signbot_testing::plugins::build_rust_plugin(PACKAGE))
}

fn backend() -> DynBackend {
    let plugin = Plugin::load(library()).unwrap();
    assert_eq!(plugin.info().name, "panicking");
    plugin.backend().unwrap()
}

/// A one-joint world that panics in `panic_in` (or nowhere, for "").
fn spec(panic_in: &str) -> WorldSpec {
    let mut options = serde_json::Map::new();
    options.insert("panic_in".into(), panic_in.into());
    WorldSpec {
        robot: "one".into(),
        urdf: String::new(),
        floating_base: false,
        dt: 0.01,
        gravity: [0.0, 0.0, -9.81],
        ground: None,
        actuators: vec![Actuator {
            kp: 0.0,
            kd: 0.0,
            torque_limit: 10.0,
        }],
        contact_links: Vec::new(),
        initial_q: vec![0.0],
        initial_v: vec![0.0],
        seed: 0,
        mass_policy: Default::default(),
        mesh_locator: Default::default(),
        options,
        kinematic_joints: Vec::new(),
    }
}

fn assert_panicked(result: Result<(), SimError>, call: &str) {
    match result {
        Err(SimError::Backend { backend, message }) => {
            assert_eq!(backend, "panicking");
            assert!(message.contains("panicked"), "{call}: {message}");
            assert!(
                message.contains(&format!("deliberate panic in {call}")),
                "{call}: {message}"
            );
        }
        other => panic!("{call}: expected a panic reported as a backend error, got {other:?}"),
    }
}

/// The host goes on: a new world of the same plugin steps (τ = 1 for 10 steps: q = ½ t²).
fn assert_other_worlds_work(backend: &DynBackend) {
    let mut world = backend.create_world(&spec("")).unwrap();
    world.command(Command::Torque(&[1.0])).unwrap();
    for _ in 0..10 {
        world.step().unwrap();
    }
    let s = world.state();
    assert!((s.time - 0.1).abs() < 1e-12);
    assert!((s.q[0] - 0.005).abs() < 1e-12, "{:?}", s.q);
    let mut poses = [Pose {
        position: [1.0; 3],
        orientation_xyzw: [1.0; 4],
    }];
    world.link_poses(&mut poses).unwrap();
    assert_eq!(poses[0].orientation_xyzw, [0.0, 0.0, 0.0, 1.0]);
}

/// A world of `backend` that panics in `call`, and `call` made on it.
fn panic_in(call: &str, make_the_call: impl FnOnce(&mut dyn World) -> Result<(), SimError>) {
    let backend = backend();
    let mut world = backend.create_world(&spec(call)).unwrap();
    assert_panicked(make_the_call(world.as_mut()), call);
    assert_other_worlds_work(&backend);
    // The world that panicked can still be dropped (its destroy is guarded too).
    drop(world);
}

#[test]
fn a_panic_in_create_world_is_an_error() {
    let backend = backend();
    assert_panicked(
        backend.create_world(&spec("create_world")).map(drop),
        "create_world",
    );
    assert_other_worlds_work(&backend);
}

#[test]
fn a_panic_in_reset_is_an_error() {
    panic_in("reset", |w| w.reset(&[0.0], &[0.0]));
}

#[test]
fn a_panic_in_command_is_an_error() {
    panic_in("command", |w| w.command(Command::Torque(&[1.0])));
}

#[test]
fn a_panic_in_step_is_an_error() {
    panic_in("step", |w| w.step());
}

#[test]
fn a_panic_in_push_is_an_error() {
    panic_in("push", |w| w.push([0.1, 0.0, 0.0]));
}

#[test]
fn a_panic_in_set_dynamics_is_an_error() {
    panic_in("set_dynamics", |w| {
        w.set_dynamics(&DynamicsParams::nominal(1, 1.0, [0.0, 0.0, -9.81]))
    });
}

#[test]
fn a_panic_in_link_poses_is_an_error() {
    panic_in("link_poses", |w| {
        let mut poses = [Pose {
            position: [0.0; 3],
            orientation_xyzw: [0.0, 0.0, 0.0, 1.0],
        }];
        w.link_poses(&mut poses)
    });
}
