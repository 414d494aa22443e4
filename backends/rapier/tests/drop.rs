//! Bodies falling onto the ground: resting height, no bounce without restitution, contact
//! force and IMU at rest.

mod common;

use common::*;
use signbot_backend_rapier::RapierBackend;
use signbot_core::sim::{Ground, PhysicsBackend, World, WorldSpec};

const G: f64 = 9.81;

fn dropped(urdf: &str, z0: f64, restitution: f64) -> Box<dyn World> {
    let mut spec = WorldSpec::from_urdf(urdf, true).unwrap();
    spec.ground = Some(Ground {
        friction: 1.0,
        restitution,
    });
    spec.initial_q[2] = z0;
    spec.contact_links = vec![signbot_core::model::RobotModel::from_urdf_str(
        urdf,
        signbot_core::model::BaseJoint::Floating,
    )
    .unwrap()
    .links()[0]
        .name
        .clone()];
    RapierBackend.create_world(&spec).unwrap()
}

#[test]
fn a_box_falls_and_comes_to_rest_at_its_half_height_without_bouncing() {
    let (m, size) = (2.0, [0.2, 0.3, 0.1]);
    let mut world = dropped(&box_urdf(m, size), 0.5, 0.0);
    let half = size[2] / 2.0;
    let mut touched = None;
    let mut lowest_after_touch = f64::INFINITY;
    let mut max_rise: f64 = 0.0;
    for _ in 0..400 {
        world.step().unwrap();
        let z = world.state().base_position[2];
        if touched.is_none() && z < half + 1e-3 {
            touched = Some(world.state().time);
        }
        if touched.is_some() {
            lowest_after_touch = lowest_after_touch.min(z);
            max_rise = max_rise.max(z - lowest_after_touch);
        }
    }
    let t = touched.expect("the box reaches the ground");
    // Free fall from 0.45 m above contact: t = sqrt(2 h / g) = 0.303 s.
    assert!(
        (t - (2.0f64 * 0.45 / G).sqrt()).abs() < 0.02,
        "touch-down at {t} s"
    );
    assert!(max_rise < 2e-3, "bounced {max_rise} m with restitution 0");
    let s = world.state();
    assert!(
        (s.base_position[2] - half).abs() < 1e-3,
        "rests at z = {} (half height {half})",
        s.base_position[2]
    );
    assert!(s.base_linear_velocity.iter().all(|v| v.abs() < 1e-3));
    let f = s.contact_forces[0];
    assert!(
        (f[2] - m * G).abs() < 0.01 * m * G && f[0].abs() < 0.05 && f[1].abs() < 0.05,
        "contact force {f:?}, weight {} N",
        m * G
    );
    // At rest the IMU reads +g up (specific force) and gravity straight down.
    let a = s.imu.linear_acceleration;
    assert!(
        (a[2] - G).abs() < 0.05 && a[0].abs() < 0.05 && a[1].abs() < 0.05,
        "{a:?}"
    );
    assert!((s.imu.projected_gravity[2] + 1.0).abs() < 1e-6);
}

#[test]
fn restitution_makes_it_bounce() {
    let mut world = dropped(&box_urdf(1.0, [0.2, 0.2, 0.2]), 0.6, 0.8);
    let mut max_up: f64 = 0.0;
    for _ in 0..200 {
        world.step().unwrap();
        max_up = max_up.max(world.state().base_linear_velocity[2]);
    }
    // Impact at ~3.1 m/s: a bounce of restitution 0.8 leaves upward at ~2.5 m/s.
    assert!(max_up > 1.5, "rebound velocity {max_up} m/s");
}

fn shape_urdf(geometry: &str, rpy: &str) -> String {
    format!(
        r#"<robot name="shape"><link name="body">
          <inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
          <collision><origin rpy="{rpy}"/><geometry>{geometry}</geometry></collision></link></robot>"#
    )
}

#[test]
fn primitives_rest_on_the_ground_at_their_extent_along_z() {
    // URDF cylinders and capsules run along their local z axis.
    let cases = [
        (r#"<sphere radius="0.1"/>"#, "0 0 0", 0.1),
        (r#"<cylinder radius="0.1" length="0.4"/>"#, "0 0 0", 0.2),
        (
            r#"<cylinder radius="0.1" length="0.4"/>"#,
            "1.5707963267948966 0 0",
            0.1,
        ),
        (r#"<capsule radius="0.05" length="0.3"/>"#, "0 0 0", 0.2),
        (r#"<box size="0.1 0.2 0.3"/>"#, "0 0 0", 0.15),
    ];
    for (geometry, rpy, height) in cases {
        let mut world = dropped(&shape_urdf(geometry, rpy), height + 0.05, 0.0);
        for _ in 0..300 {
            world.step().unwrap();
        }
        let z = world.state().base_position[2];
        assert!(
            (z - height).abs() < 2e-3,
            "{geometry} rpy {rpy}: rests at {z}, expected {height}"
        );
    }
}
