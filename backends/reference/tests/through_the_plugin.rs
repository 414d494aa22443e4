//! The reference backend loaded from its shared library behaves exactly as when linked statically.

use std::path::PathBuf;

use signbot_core::sim::reference::ReferenceBackend;
use signbot_core::sim::{Command, PhysicsBackend, SimError, WorldSpec};
use signbot_plugin::{Plugin, PluginKind};

const ARM: &str = r#"<robot name="arm">
  <link name="base"><inertial><mass value="3"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="upper"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="50" velocity="10"/></joint>
  <link name="upper"><inertial><origin xyz="0 0 -0.15"/><mass value="1.2"/>
    <inertia ixx="0.01" iyy="0.01" izz="0.002" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="elbow" type="revolute"><parent link="upper"/><child link="fore"/><origin xyz="0 0 -0.3"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="30" velocity="10"/></joint>
  <link name="fore"><inertial><origin xyz="0 0 -0.12"/><mass value="0.8"/>
    <inertia ixx="0.005" iyy="0.005" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial></link>
</robot>"#;

/// The plugin library, built into this test's target directory (cargo builds a test's own
/// dependencies, not its package's cdylib).
fn library() -> PathBuf {
    let mut cmd = std::process::Command::new(env!("CARGO"));
    cmd.args(["build", "--quiet", "-p", "signbot-backend-reference"]);
    if !cfg!(debug_assertions) {
        cmd.arg("--release");
    }
    assert!(
        cmd.status().expect("cargo runs").success(),
        "building the plugin failed"
    );
    let exe = std::env::current_exe().unwrap();
    let dir = exe.parent().unwrap().parent().unwrap();
    let name = format!(
        "{}signbot_backend_reference.{}",
        std::env::consts::DLL_PREFIX,
        std::env::consts::DLL_EXTENSION
    );
    dir.join(name)
}

fn spec() -> WorldSpec {
    let mut spec = WorldSpec::from_urdf(ARM, true).unwrap();
    spec.initial_q[2] = 1.0;
    spec.initial_q[7] = 0.4;
    for a in &mut spec.actuators {
        a.kp = 40.0;
        a.kd = 2.0;
    }
    // Regression: an unlimited actuator (∞) must cross the ABI's JSON spec (JSON has no ∞).
    spec.actuators[1].torque_limit = f64::INFINITY;
    spec
}

#[test]
fn descriptor_names_the_reference_backend() {
    let plugin = Plugin::load(library()).unwrap();
    let info = plugin.info();
    assert_eq!(info.name, "reference");
    assert_eq!(info.kind, PluginKind::Backend);
    assert_eq!(info.version, env!("CARGO_PKG_VERSION"));
    assert_eq!((info.abi_major, info.abi_minor), (1, 0));
}

#[test]
fn dynamic_and_static_worlds_agree_bit_for_bit() {
    let plugin = Plugin::load(library()).unwrap();
    let dynamic = plugin.backend().unwrap();
    assert_eq!(dynamic.name(), "reference");
    let mut worlds = [
        ReferenceBackend.create_world(&spec()).unwrap(),
        dynamic.create_world(&spec()).unwrap(),
    ];
    for w in &mut worlds {
        w.command(Command::Pd {
            targets: &[0.2, -0.5],
            feedforward: Some(&[0.1, 0.0]),
        })
        .unwrap();
        w.push([0.1, 0.0, 0.0]).unwrap();
    }
    for step in 0..300 {
        for w in &mut worlds {
            w.step().unwrap();
        }
        assert_eq!(worlds[0].state(), worlds[1].state(), "step {step}");
    }
    let links = worlds[0].dims().links;
    let mut poses = [
        vec![
            signbot_core::sim::Pose {
                position: [0.0; 3],
                orientation_xyzw: [0.0; 4]
            };
            links
        ],
        vec![
            signbot_core::sim::Pose {
                position: [0.0; 3],
                orientation_xyzw: [0.0; 4]
            };
            links
        ],
    ];
    worlds[0].link_poses(&mut poses[0]).unwrap();
    worlds[1].link_poses(&mut poses[1]).unwrap();
    assert_eq!(poses[0], poses[1]);
}

#[test]
fn errors_cross_with_their_kind() {
    let plugin = Plugin::load(library()).unwrap();
    let backend = plugin.backend().unwrap();
    let mut with_ground = spec();
    with_ground.ground = Some(Default::default());
    match backend.create_world(&with_ground) {
        Err(SimError::Unsupported { backend, what }) => {
            assert_eq!(backend, "reference");
            assert!(what.contains("ground"), "{what}");
        }
        other => panic!("{other:?}"),
    }
    let mut world = backend.create_world(&spec()).unwrap();
    // Checked on the host side already, and by the plugin when the host is bypassed.
    assert!(matches!(
        world.command(Command::Torque(&[f64::NAN, 0.0])),
        Err(SimError::InvalidInput { .. })
    ));
    let q = world.state().q.clone();
    let mut bad = q.clone();
    bad[3] = 2.0; // not a unit quaternion
    match world.reset(&bad, &vec![0.0; world.dims().nv]) {
        Err(SimError::InvalidInput { what, detail }) => {
            assert_eq!(what, "reset q");
            assert!(detail.contains("norm"), "{detail}");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_world_keeps_its_library_loaded() {
    let world = {
        let plugin = Plugin::load(library()).unwrap();
        let backend = plugin.backend().unwrap();
        backend.create_world(&spec()).unwrap()
        // `plugin` and `backend` are dropped here.
    };
    let mut world = world;
    world.step().unwrap();
    assert!(world.state().time > 0.0);
}

#[test]
fn asking_a_backend_for_embodiments_is_a_kind_error() {
    let plugin = Plugin::load(library()).unwrap();
    let err = plugin.embodiments().unwrap_err();
    assert!(
        err.to_string()
            .contains("is of kind backend, not embodiment"),
        "{err}"
    );
}
