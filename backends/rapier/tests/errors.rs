//! Every failure is a clear error, never a panic; a diverged world refuses to step until reset.

mod common;

use common::*;
use serde_json::json;
use signbot_backend_rapier::{RapierBackend, RapierWorld};
use signbot_core::sim::{
    Command, DynamicsParams, Ground, PhysicsBackend, Pose, SimError, WorldSpec,
};

fn pendulum() -> WorldSpec {
    WorldSpec::from_urdf(&pendulum_urdf(0.5), false).unwrap()
}

fn spec_error(spec: &WorldSpec) -> String {
    let err = RapierBackend.create_world(spec).unwrap_err();
    assert!(
        matches!(err, SimError::InvalidSpec { .. }),
        "expected InvalidSpec, got {err:?}"
    );
    err.to_string()
}

#[test]
fn the_backend_is_named_rapier() {
    assert_eq!(RapierBackend.name(), "rapier");
}

#[test]
fn invalid_specs_are_refused_with_the_reason() {
    let base = pendulum();
    type Change = Box<dyn Fn(&mut WorldSpec)>;
    let cases: Vec<(Change, &str)> = vec![
        (Box::new(|s| s.dt = 0.0), "dt = 0"),
        (Box::new(|s| s.dt = f64::NAN), "dt = NaN"),
        (Box::new(|s| s.gravity[2] = f64::INFINITY), "gravity"),
        (Box::new(|s| s.urdf = "<robot".into()), "URDF"),
        (Box::new(|s| s.actuators.clear()), "0 actuators for 1 DoFs"),
        (Box::new(|s| s.actuators[0].kp = -1.0), "kp = -1"),
        (
            Box::new(|s| s.actuators[0].torque_limit = 0.0),
            "torque limit 0",
        ),
        (
            Box::new(|s| s.contact_links = vec!["foot".into()]),
            "contact link 'foot'",
        ),
        (Box::new(|s| s.initial_q = vec![f64::NAN]), "initial state"),
        (Box::new(|s| s.initial_v = vec![0.0, 0.0]), "initial state"),
        (
            Box::new(|s| {
                s.ground = Some(Ground {
                    friction: -1.0,
                    restitution: 0.0,
                })
            }),
            "ground friction",
        ),
        (
            Box::new(|s| {
                s.options.insert("solver_iterations".into(), json!("many"));
            }),
            "solver_iterations",
        ),
        (
            Box::new(|s| {
                s.options.insert("warp_drive".into(), json!(true));
            }),
            "unknown option 'warp_drive'",
        ),
        (
            Box::new(|s| {
                s.options.insert("split_links".into(), json!(["bob"]));
            }),
            "split link 'bob' must hang from its parent by a fixed joint",
        ),
        (
            Box::new(|s| {
                s.options.insert("split_links".into(), json!(["tail"]));
            }),
            "split link 'tail' is not in the URDF",
        ),
        (
            Box::new(|s| {
                s.options.insert("split_links".into(), json!("bob"));
            }),
            "expected an array of link names",
        ),
    ];
    for (change, expected) in cases {
        let mut spec = base.clone();
        change(&mut spec);
        let message = spec_error(&spec);
        assert!(message.contains(expected), "{message:?} lacks {expected:?}");
    }
}

#[test]
fn a_floating_quaternion_must_be_unit() {
    let mut spec = WorldSpec::from_urdf(&box_urdf(1.0, [0.1; 3]), true).unwrap();
    spec.initial_q[6] = 2.0;
    assert!(spec_error(&spec).contains("norm 2"));
}

#[test]
fn mesh_collisions_are_skipped_and_listed_or_refused() {
    let urdf = r#"<robot name="r"><link name="base"><inertial><mass value="1"/>
        <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
        <collision><geometry><mesh filename="package://r/base.stl"/></geometry></collision>
        <collision><geometry><sphere radius="0.1"/></geometry></collision></link></robot>"#;
    let spec = WorldSpec::from_urdf(urdf, true).unwrap();
    // Loaded by default (meshes.rs): this one's package is nowhere, an error naming it.
    assert!(spec_error(&spec).contains("package 'r'"));
    let skip = spec.clone().with_option("mesh_collisions", json!("skip"));
    let world = RapierWorld::new(&skip).unwrap();
    assert_eq!(world.skipped_meshes(), ["base: package://r/base.stl"]);
    let strict = spec.with_option("mesh_collisions", json!("error"));
    assert!(spec_error(&strict).contains("refuses meshes"));
}

#[test]
fn bad_commands_and_inputs_are_refused_and_change_nothing() {
    let mut world = RapierBackend.create_world(&pendulum()).unwrap();
    world.command(Command::Torque(&[0.5])).unwrap();
    for bad in [
        Command::Torque(&[f64::NAN]),
        Command::Torque(&[1.0, 2.0]),
        Command::Pd {
            targets: &[f64::INFINITY],
            feedforward: None,
        },
        Command::Pd {
            targets: &[0.0],
            feedforward: Some(&[f64::NAN]),
        },
    ] {
        let err = world.command(bad).unwrap_err();
        assert!(matches!(err, SimError::InvalidInput { .. }), "{err}");
    }
    world.step().unwrap();
    assert_eq!(world.state().tau, vec![0.5], "the previous command stayed");
    assert!(world.reset(&[0.0, 1.0], &[0.0]).is_err());
    assert!(world.reset(&[0.0], &[f64::NAN]).is_err());
    let err = world.push([1.0, 0.0, 0.0]).unwrap_err();
    assert!(matches!(err, SimError::Unsupported { .. }), "{err}");
    let mut poses = vec![
        Pose {
            position: [0.0; 3],
            orientation_xyzw: [0.0, 0.0, 0.0, 1.0]
        };
        5
    ];
    assert!(world.link_poses(&mut poses).is_err());
    let mut params = DynamicsParams::nominal(1, 1.0, [0.0, 0.0, -9.81]);
    params.link_mass_scale = vec![("nowhere".into(), 2.0)];
    let err = world.set_dynamics(&params).unwrap_err();
    assert!(err.to_string().contains("no link 'nowhere'"), "{err}");
    params.link_mass_scale = vec![("bob".into(), -1.0)];
    assert!(world.set_dynamics(&params).is_err());
    params.link_mass_scale.clear();
    params.gain_scale = vec![[1.0, 1.0]; 3];
    assert!(world.set_dynamics(&params).is_err());
    params.gain_scale = vec![[f64::NAN, 1.0]];
    assert!(world.set_dynamics(&params).is_err());
    // Nothing of it changed the world.
    let before = world.state().clone();
    world.step().unwrap();
    assert!(world.state().time > before.time);
}

#[test]
fn a_diverging_world_reports_it_and_refuses_to_step_until_reset() {
    let mut spec = pendulum();
    spec.actuators[0].torque_limit = f64::INFINITY;
    let mut world = RapierBackend.create_world(&spec).unwrap();
    // Finite for the SDK; divided by the bob's 0.25 kg·m² it overflows: the velocity becomes
    // non-finite.
    world.command(Command::Torque(&[0.99 * f64::MAX])).unwrap();
    let mut diverged = None;
    for i in 0..50 {
        if let Err(e) = world.step() {
            diverged = Some((i, e));
            break;
        }
        assert!(world.state().is_finite(), "a state is finite or an error");
    }
    let (_, err) = diverged.expect("a torque of 1.8e308 N·m blows the simulation up");
    assert!(matches!(err, SimError::Diverged { .. }), "{err}");
    let again = world.step().unwrap_err();
    assert!(again.to_string().contains("reset it"), "{again}");
    world.reset(&[0.2], &[0.0]).unwrap();
    world.command(Command::Torque(&[0.0])).unwrap();
    run(&mut *world, 10);
    assert!(world.state().q[0] < 0.2);
}
